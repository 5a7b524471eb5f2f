#!/usr/bin/env python3
"""Probes of the simulated arm that set two configuration values (no ROS; prints figures).

  tools/sim_tracking_probe.py             velocity tracking of the simulated driver: commanded
                                          joint velocities reversing every 0.1 s (what a shaking
                                          servo law asks for), peak actual / commanded per joint
                                          for kd scaled 1x, 2x, 4x, 8x (config/sim/world.yaml kd)
  tools/sim_tracking_probe.py --tool-load mass and centre of mass of what the wrist FT sensor
                                          carries, from its readings at rest in nine poses and
                                          inflations (config/supervisor.yaml tool_mass, tool_com)

Run with the package's interpreter: `source tools/env.sh` first.
"""

import argparse

import numpy as np

from online_behavior_selection.common.world_description import load_world_params
from online_behavior_selection.simulation.world import World

GRAVITY = 9.81
DT = 0.002


def _params(kd_scale=1.0):
    p = load_world_params()
    p.robot.start_jitter = 0.0
    p.robot.kd = [k * kd_scale for k in p.robot.kd]
    return p


def tracking(kd_scale, seconds=0.8, reversal_period=0.1):
    """(peak |actual| / |commanded| for J1, J3, J5, J7; std of |F| at the wrist in N)."""
    w = World(_params(kd_scale), "drawer", seed=1)
    w.set_inflation(0.35)
    for _ in range(200):  # settle
        w.step()
    q = w.arm_q().copy()
    command = np.array([0.25, 0.0, -0.25, 0.0, 0.5, 0.0, -0.3])
    actual, force = [], []
    steps_per_half = int(round(reversal_period / 2 / DT))
    for i in range(int(seconds / DT)):
        c = command if (i // steps_per_half) % 2 == 0 else -command
        q = q + c * DT  # the driver integrates velocity commands into its position reference
        w.set_arm_reference(q, c)
        w.step()
        actual.append(w.arm_qd())
        force.append(np.linalg.norm(w.ft_load()[0]))
    joints = [0, 2, 4, 6]
    peak = np.abs(np.array(actual)[:, joints]).max(axis=0) / np.abs(command[joints])
    return peak, float(np.std(force[steps_per_half * 2 :]))


def tool_load():
    """(mass kg, centre of mass in the sensor frame m) from readings at rest."""
    p = _params()
    rows, torques, masses = [], [], []
    for task, inflation in (("drawer", 0.35), ("balls", 0.21), ("drawer", 0.0)):
        w = World(p, task, seed=1)
        w.set_inflation(inflation)
        for tilt in (None, 0.6, -0.6):
            if tilt is not None:
                q = w.arm_q().copy()
                q[5] += tilt
                q[6] += tilt
                w.set_arm_reference(q, np.zeros(7))
            for _ in range(1500):  # 3 s: arm and fingers at rest
                w.step()
            f, t = w.ft_load()
            masses.append(np.linalg.norm(f) / GRAVITY)
            # t = c x f = -[f]_x c
            rows.append(-np.array([[0, -f[2], f[1]], [f[2], 0, -f[0]], [-f[1], f[0], 0]]))
            torques.append(t)
    com = np.linalg.lstsq(np.vstack(rows), np.concatenate(torques), rcond=None)[0]
    return float(np.mean(masses)), com, float(np.ptp(masses))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tool-load", action="store_true", help="measure the sensor's load instead")
    a = ap.parse_args()
    if a.tool_load:
        mass, com, spread = tool_load()
        print(f"tool_mass: {mass:.3f}   # kg (spread over poses {spread:.4f})")
        print(f"tool_com: [{com[0]:.3f}, {com[1]:.3f}, {com[2]:.3f}]   # m, sensor frame")
        return
    print("kd scale | peak actual/commanded J1 J3 J5 J7 | wrist |F| std (N)")
    for scale in (1.0, 2.0, 4.0, 8.0):
        # relative to the configured kd: run before and after editing world.yaml
        peak, fstd = tracking(scale)
        print(f"{scale:8.0f}x | {' '.join(f'{x:4.2f}' for x in peak)} | {fstd:.2f}")


if __name__ == "__main__":
    main()
