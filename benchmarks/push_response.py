#!/usr/bin/env python3
"""How fast a scripted human push moves the simulated tool while the driver holds (no ROS).

  benchmarks/push_response.py [--force 0 30 10] [--duration 0.6] [--damping 0 1 3]

The drawer task's start pose (seed 1), the simulated driver holding its joint position (no
controller at all), and the push of config/scenarios/drawer_light.yaml on the hand
(hand/palm_link, world N). Prints the peak tool-origin speed as the safety monitor measures it
(SafetyMonitor fed the tool positions; config/safety.yaml) and the largest displacement, also
with passive joint damping added (multiples of the driver's kd, config/sim/world.yaml): how much
of the monitor's tool_speed count under a push no controller could have prevented.
Run with the package's interpreter (`source tools/env.sh`).
"""

import argparse
import pathlib

import mujoco
import numpy as np

from online_behavior_selection.safety.envelope import (
    SafetyMonitor,
    joint_limits_from_urdf,
    load_envelope,
)
from online_behavior_selection.simulation.driver_rules import DriverRules
from online_behavior_selection.simulation.world import ARM_JOINT_NAMES, PALM_BODY, World
from online_behavior_selection.simulation.world_params import (
    ARM_JOINTS,
    DEFAULT_URDF_FILE,
    load_world_params,
)

SAFETY_FILE = pathlib.Path(__file__).resolve().parents[1] / "config" / "safety.yaml"
SETTLE_S = 0.5
TOTAL_S = 3.0


def peak_push_response(force, duration, extra_damping, envelope):
    params = load_world_params()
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
    start = None
    shift = 0.0
    for _ in range(int(TOTAL_S / dt)):
        t = world.time
        q_ref, qd_ref, free = rules.reference(t, world.arm_q(), dt)
        world.set_arm_reference(q_ref, qd_ref, free)
        pushing = SETTLE_S <= t < SETTLE_S + duration
        world.step([(palm, np.asarray(force, float), np.zeros(3))] if pushing else [])
        position = world.tool_pose_in_base()[0]
        start = position.copy() if start is None else start
        shift = max(shift, float(np.linalg.norm(position - start)))
        monitor.on_tool_position(world.time, position)
    return monitor.peak["tool_speed"], shift


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--force", type=float, nargs=3, default=[0.0, 30.0, 10.0])
    ap.add_argument("--duration", type=float, default=0.6)
    ap.add_argument("--damping", type=float, nargs="+", default=[0.0, 1.0, 3.0])
    a = ap.parse_args()
    envelope = load_envelope(SAFETY_FILE)
    print(
        f"push {a.force} N on {PALM_BODY} for {a.duration} s, driver holding; "
        f"monitor limit {envelope.max_tool_speed} m/s over {envelope.tool_speed_window} s"
    )
    for extra in a.damping:
        speed, shift = peak_push_response(a.force, a.duration, extra, envelope)
        print(
            f"  passive joint damping +{extra:g} x kd: peak tool speed {speed:.3f} m/s, "
            f"largest displacement {shift:.3f} m"
        )


if __name__ == "__main__":
    main()
