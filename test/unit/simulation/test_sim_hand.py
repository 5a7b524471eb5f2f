"""The soft hand holds a ball through contact and friction only (no welds or equalities):
inflated it carries the ball while the arm lifts, deflated the ball falls out."""

import mujoco
import numpy as np
from sim_helpers import frame, place_arm, set_hand_curl

from online_behavior_selection.common.world_description import Drawer
from online_behavior_selection.simulation import ground_truth
from online_behavior_selection.simulation.kinematics import solve_tool_pose
from online_behavior_selection.simulation.scenario import ScenarioRunner, load_scenario
from online_behavior_selection.simulation.world import World

DOWN_STARTS = [[0.5, 0.3, 0.0, 2.2, 0.0, 0.6, 0.0], [0.0, 0.14, 0.0, 2.5, 0.0, -0.27, 0.0]]
IN_AIR = np.array([0.55, 0.30, 0.70])  # beside the cabinet, nothing below for 0.7 m
BALL_IN_CUP = np.array([0.045, 0.0, -0.02])  # tool frame: beside the palm, over the curled fingers


def hand_with_ball(params, curl):
    world = World(params, "drawer", seed=0)
    assert world.model.neq == 0  # nothing attaches the ball to the hand
    R = frame([0, 0, -1], [1, 0, 0])  # tool z down, fingers curl toward +x
    place_arm(world, IN_AIR, R, DOWN_STARTS)
    m, d = world.model, world.data
    set_hand_curl(world, curl)
    ball = world.ball_bodies[0]
    adr = m.jnt_qposadr[m.body_jntadr[ball]]
    d.qpos[adr : adr + 3] = world.tool_position_world() + world.tool_axes_world() @ BALL_IN_CUP
    d.qpos[adr + 3 : adr + 7] = [1, 0, 0, 0]
    mujoco.mj_forward(m, d)
    return world, R


def ball_offset(world):
    return np.linalg.norm(world.ball_positions()[0] - world.tool_position_world())


def test_inflated_hand_holds_and_carries_the_ball(params):
    world, R = hand_with_ball(params, 0.6)
    world.set_inflation(0.8)
    for _ in range(1000):
        world.step()
    assert ground_truth.ball_grasped(world, ground_truth.ContactSummary(world), 0)
    # lift the arm 12 cm through the joint servo, over 1 s
    q0 = world.arm_q()
    lifted = [
        solve_tool_pose(world, IN_AIR + [0, 0, 0.12], R, q_start=s) for s in [q0, *DOWN_STARTS]
    ]
    q1 = next(q for q in lifted if q is not None)
    for k in range(1, 501):
        world.set_arm_reference(q0 + (q1 - q0) * k / 500, (q1 - q0) / 1.0)
        world.step()
    for _ in range(500):
        world.step()
    assert world.tool_position_world()[2] > IN_AIR[2] + 0.11
    assert ball_offset(world) < 0.07
    assert ground_truth.ball_grasped(world, ground_truth.ContactSummary(world), 0)


def test_deflated_hand_drops_the_ball(params):
    world, _ = hand_with_ball(params, 0.6)
    world.set_inflation(0.8)
    for _ in range(500):
        world.step()
    assert ball_offset(world) < 0.07
    world.set_inflation(0.0)
    for _ in range(1500):
        world.step()
    assert ball_offset(world) > 0.2
    assert not ground_truth.ball_grasped(world, ground_truth.ContactSummary(world), 0)


HORIZONTAL_STARTS = [
    [0.0, 1.04, 0.0, 1.17, 0.0, -0.64, 0.0],
    [0.0, 0.72, 0.0, 2.21, 0.0, -1.36, 0.0],
]
PRE_CURL = 0.35  # DESIGN.md §6: pre-curled so the fingertips point down


def scripted_handle_pull(world, steps=6000, runner=None):
    """The DESIGN.md §6 recipe, scripted on what the robot senses (tared FT) plus the servo:
    approach the plate, slide down it compliantly, stop when the bar pushes the fingers up,
    inflate fully, pull straight back. Returns (final stage, phases seen, opening per 10 ms)."""
    m, d = world.model, world.data
    axis = world.drawer_axis_world()  # out of the cabinet, toward the robot
    front = d.xpos[world.drawer_body].copy()
    R = frame(-axis, [0, 0, -1])  # tool z into the plate, tool x down
    above_bar = np.array([0.0, 0.0, Drawer.HANDLE_Z + 0.12])
    target = front + axis * 0.07 + above_bar
    q = place_arm(world, target, R, HORIZONTAL_STARTS)
    set_hand_curl(world, PRE_CURL)
    mujoco.mj_forward(m, d)
    for _ in range(200):
        world.step()
    tare = np.concatenate(world.ft_load())
    stage, since = "approach", 0
    phases, openings = [], []
    for k in range(steps):
        contacts = ground_truth.ContactSummary(world) if runner or k % 50 == 0 else None
        if k % 50 == 0:
            now = ground_truth.phase(world, contacts)
            if not phases or phases[-1] != now:
                phases.append(now)
        if k % 5 == 0:  # 100 Hz controller
            openings.append(world.drawer_opening())
            load = np.concatenate(world.ft_load()) - tare
            up = (d.site_xmat[world.ft_site].reshape(3, 3) @ load[:3])[2]
            if stage == "approach":
                target = target - axis * 0.0005
                if load[2] < -3.0:  # touching the plate
                    stage = "slide"
            elif stage == "slide":  # keep 2.5 N on the plate, go down 2.5 cm/s
                target = target + axis * 0.00005 * (-load[2] - 2.5) - [0, 0, 0.00025]
                if up > 7.0:  # the bar pushes the hooked fingers up
                    stage, since = "inflate", k
            elif stage == "inflate":
                world.set_inflation(1.0)
                if k - since > 1000:
                    stage = "pull"
            else:
                target = target + axis * 0.0004
            q_new = solve_tool_pose(world, target, R, q_start=q, iterations=30, tol=1e-5)
            q_new = q if q_new is None else q_new
            world.set_arm_reference(q_new, (q_new - q) / 0.01)
            q = q_new
        external = runner.step(world.time, contacts).external if runner else ()
        world.step(external)
    return stage, phases, np.array(openings)


def test_hand_grasps_the_handle_and_pulls_the_drawer_open(params):
    world = World(params, "drawer", seed=2)
    assert world.model.neq == 0
    stage, phases, _ = scripted_handle_pull(world)
    contacts = ground_truth.ContactSummary(world)
    assert stage == "pull"
    assert world.drawer_opening() > 0.25
    assert ground_truth.finger_links_touching(world, contacts, world.handle_geoms) >= 4
    assert ground_truth.phase(world, contacts) == "drawer_open"
    # the true phase went through the task's states in order (contact may flicker in between)
    order = ["pregrasp", "front_plate_contact", "handle_grasped", "drawer_open"]
    firsts = [phases.index(state) for state in order]
    assert firsts == sorted(firsts), phases


def test_scenario_holds_the_drawer_shut_at_the_first_pull(params, tmp_path):
    path = tmp_path / "hold.yaml"
    path.write_text(
        "task: drawer\nevents:\n  - when: {first_pull: true}\n"
        "    do: {hold_drawer: {duration: 1.5, max_force: 100.0}}\n"
    )
    world = World(params, "drawer", seed=2)
    runner = ScenarioRunner(load_scenario(path), world, log=lambda _m: None)
    _, _, openings = scripted_handle_pull(world, steps=6000, runner=runner)
    assert len(runner.fired_log) == 1
    assert runner.pull_count == 1  # one continuous pull, however the contact chatters
    fired = runner.fired_log[0][0]
    # while held (1.5 s from the first pull) the drawer stays shut; afterwards it opens
    held = openings[int((fired - 0.4) / 0.01) : int((fired - 0.4 + 1.4) / 0.01)]
    assert held.max() < 0.01
    assert openings[-1] > 0.1
