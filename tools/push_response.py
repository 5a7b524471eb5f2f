#!/usr/bin/env python3
"""How fast a scripted human push moves the simulated tool on a still arm (no ROS).

  tools/push_response.py [--force 0 30 10] [--duration 0.6] [--damping 0 1 3]
                              [--servo position velocity_loop]

The drawer task's start pose (seed 1), the simulated driver streaming zero joint velocities (a
controller that wants the arm still; no controller at all), and the push of
config/scenarios/drawer_light.yaml on the hand (hand/palm_link, world N). Prints the peak
tool-origin speed as the safety monitor measures it (SafetyMonitor fed the tool positions;
config/safety.yaml), the largest displacement and the displacement left at 3 s, for
each stream servo of config/sim/world.yaml (robot.stream_servo: the position servo on the
integrated reference, or libbarrett's velocity loop), also with passive joint damping added
(multiples of the driver's kd): how much of the monitor's tool_speed count under a push no
controller could have prevented. On the position servo a zero stream is the driver's hold.
Run with the package's interpreter (`source tools/env.sh`).
"""

import argparse
import pathlib

import mujoco
import numpy as np

from online_behavior_selection.common.world_description import (
    ARM_JOINTS,
    DEFAULT_URDF_FILE,
    load_world_params,
)
from online_behavior_selection.safety.envelope import (
    SafetyMonitor,
    joint_limits_from_urdf,
    load_envelope,
)
from online_behavior_selection.simulation.driver_rules import DriverRules
from online_behavior_selection.simulation.world import ARM_JOINT_NAMES, PALM_BODY, World

SAFETY_FILE = pathlib.Path(__file__).resolve().parents[1] / "config" / "safety.yaml"
SETTLE_S = 0.5
TOTAL_S = 3.0


def peak_push_response(force, duration, extra_damping, envelope, servo):
    params = load_world_params()
    params.robot.stream_servo = servo
    world = World(params, "drawer", seed=1)
    model = world.model
    model.dof_damping[world.arm_dof] += extra_damping * np.array(params.robot.kd)
    palm = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, PALM_BODY)
    world.reset()
    limits = joint_limits_from_urdf(pathlib.Path(DEFAULT_URDF_FILE).read_text(), ARM_JOINT_NAMES)
    monitor = SafetyMonitor(envelope, limits)
    dt = model.opt.timestep
    rules = DriverRules(
        ARM_JOINTS, params.robot.velocity_limit, params.robot.joint_move_speed, world.arm_q()
    )
    rules.joint_velocity(0.0, world.arm_q(), [0.0] * ARM_JOINTS)  # the stream's first message
    start = None
    shift = 0.0
    for _ in range(int(TOTAL_S / dt)):
        t = world.time
        rules.joint_velocity(t, world.arm_q(), [0.0] * ARM_JOINTS)
        q_ref, qd_ref, free = rules.reference(t, world.arm_q(), dt)
        world.set_arm_reference(q_ref, qd_ref, free, rules.streaming)
        pushing = SETTLE_S <= t < SETTLE_S + duration
        world.step([(palm, np.asarray(force, float), np.zeros(3))] if pushing else [])
        position = world.tool_pose_in_base()[0]
        start = position.copy() if start is None else start
        shift = max(shift, float(np.linalg.norm(position - start)))
        monitor.on_tool_position(world.time, position)
    return monitor.peak["tool_speed"], shift, float(np.linalg.norm(position - start))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--force", type=float, nargs=3, default=[0.0, 30.0, 10.0])
    ap.add_argument("--duration", type=float, default=0.6)
    ap.add_argument("--damping", type=float, nargs="+", default=[0.0, 1.0, 3.0])
    ap.add_argument(
        "--servo",
        nargs="+",
        choices=["position", "velocity_loop"],
        default=["position", "velocity_loop"],
    )
    a = ap.parse_args()
    envelope = load_envelope(SAFETY_FILE)
    print(
        f"push {a.force} N on {PALM_BODY} for {a.duration} s, zero velocity streamed; "
        f"monitor limit {envelope.max_tool_speed} m/s over {envelope.tool_speed_window} s"
    )
    for servo in a.servo:
        for extra in a.damping:
            speed, shift, end = peak_push_response(a.force, a.duration, extra, envelope, servo)
            print(
                f"  {servo}, passive joint damping +{extra:g} x kd: peak tool speed "
                f"{speed:.3f} m/s, largest displacement {shift:.3f} m, at {TOTAL_S:g} s {end:.3f} m"
            )


if __name__ == "__main__":
    main()
