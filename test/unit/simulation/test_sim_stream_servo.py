"""What a /wam/jnt_vel_cmd stream drives (config/sim/world.yaml robot.stream_servo): the position
servo on the integrated reference (the default) or libbarrett's velocity loop, the real driver's.
The robot is driven through DriverRules, as wam_sim drives it."""

import numpy as np
import pytest

from online_behavior_selection.common.world_description import ARM_JOINTS
from online_behavior_selection.simulation.driver_rules import DriverRules
from online_behavior_selection.simulation.world import World

PUSH = np.array([0.0, 30.0, 10.0])  # N on the palm, config/scenarios/drawer_light.yaml
PUSH_S = 0.6


def streamed(params, servo, velocity, seconds, push_until=0.0):
    """Stream `velocity` for `seconds` (after its ignored first message).

    Returns the tool positions and joint velocities per step, the world and the driver rules."""
    params.robot.stream_servo = servo
    world = World(params, "drawer", seed=1)
    rules = DriverRules(
        ARM_JOINTS, params.robot.velocity_limit, params.robot.joint_move_speed, world.arm_q()
    )
    dt = world.model.opt.timestep
    rules.joint_velocity(0.0, world.arm_q(), [0.0] * ARM_JOINTS)
    tool, qd = [], []
    for _ in range(int(seconds / dt)):
        t = world.time
        rules.joint_velocity(t, world.arm_q(), list(velocity))
        world.set_arm_reference(*rules.reference(t, world.arm_q(), dt), rules.streaming)
        push = [(world.palm_body, PUSH, np.zeros(3))] if t < push_until else []
        world.step(push)
        tool.append(world.tool_pose_in_base()[0])
        qd.append(world.arm_qd())
    return np.array(tool), np.array(qd), world, rules


@pytest.mark.parametrize("servo", ["position", "velocity_loop"])
def test_a_stream_of_zeros_holds_the_arm_still(params, servo):
    tool, _, _, _ = streamed(params, servo, np.zeros(ARM_JOINTS), 2.0)
    assert np.max(np.linalg.norm(tool - tool[0], axis=1)) < 0.005


@pytest.mark.parametrize("servo", ["position", "velocity_loop"])
def test_a_streamed_joint_velocity_is_tracked(params, servo):
    velocity = np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    _, qd, world, _ = streamed(params, servo, velocity, 1.5)
    settled = qd[-round(0.5 / world.model.opt.timestep) :]  # the last 0.5 s
    assert abs(settled[:, 0].mean() - 0.2) < 0.02
    assert np.max(np.abs(settled[:, 1:].mean(axis=0))) < 0.02


def test_the_position_servo_pulls_a_pushed_arm_back(params):
    tool, _, _, _ = streamed(params, "position", np.zeros(ARM_JOINTS), 3.0, push_until=PUSH_S)
    assert np.max(np.linalg.norm(tool - tool[0], axis=1)) > 0.02  # the push moved it
    assert np.linalg.norm(tool[-1] - tool[0]) < 0.005  # and the reference pulled it back


def test_the_velocity_loop_gives_way_to_a_push_and_stays(params):
    # No position term: the pushed arm moves on and is not pulled back (libbarrett's jvController1
    # has ki = 0 on the WAM 7-DOF); what brings it back is the controller's next commands.
    tool, qd, world, _ = streamed(params, "velocity_loop", np.zeros(ARM_JOINTS), 3.0, PUSH_S)
    per_second = round(1.0 / world.model.opt.timestep)  # samples are one per physics step
    moved = np.linalg.norm(tool - tool[0], axis=1)
    assert moved[-1] > 0.1
    assert abs(moved[-1] - moved[2 * per_second]) < 0.01  # still for the last second
    assert np.max(np.abs(qd[-per_second // 5 :])) < 0.02  # and at rest for the last 0.2 s


def test_the_velocity_loop_hands_back_to_the_hold_when_the_stream_stops(params):
    _, _, world, rules = streamed(params, "velocity_loop", np.zeros(ARM_JOINTS), 0.5)
    dt = world.model.opt.timestep
    for _ in range(int(1.0 / dt)):  # no more commands: after 0.3 s the driver holds
        t = world.time
        world.set_arm_reference(*rules.reference(t, world.arm_q(), dt), rules.streaming)
        world.step()
    assert not rules.streaming
    held = world.tool_pose_in_base()[0]
    start = world.time
    moved = 0.0
    for _ in range(int(2.5 / dt)):  # held on the position servo again: a push springs back
        t = world.time
        world.set_arm_reference(*rules.reference(t, world.arm_q(), dt), rules.streaming)
        world.step([(world.palm_body, PUSH, np.zeros(3))] if t - start < PUSH_S else [])
        moved = max(moved, float(np.linalg.norm(world.tool_pose_in_base()[0] - held)))
    assert moved > 0.02
    assert np.linalg.norm(world.tool_pose_in_base()[0] - held) < 0.005
