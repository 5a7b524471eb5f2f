"""Probe: does the simulated arm's measured tool speed exceed the commanded one when the
commanded tool velocity changes direction (as in the IBVS <-> impedance flip-flop)?

  python results/reliability_2026-12-13/speed_probe.py
Commands 0.15 m/s at the tool (damped least squares on MuJoCo's site Jacobian, joints scaled to
0.5 rad/s) through the simulated driver, in a random direction that changes every 1 s, 0.1 s or
0.02 s, and measures the tool speed over 50 ms windows.
"""

import mujoco
import numpy as np

from online_behavior_selection.simulation.driver_rules import DriverRules
from online_behavior_selection.simulation.world import World
from online_behavior_selection.simulation.world_params import DEFAULT_WORLD_FILE, load_world_params

p = load_world_params(DEFAULT_WORLD_FILE)
w = World(p, "drawer", seed=2)
m, d = w.model, w.data
site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool_site")
rng = np.random.default_rng(0)
for switch_every in (1.0, 0.1, 0.02):
    w.reset()
    rules = DriverRules(7, 1.5, 0.5, w.arm_q())
    pos = []
    direction = None
    t0 = w.time
    for _ in range(1500):  # 3 s
        t = w.time
        if direction is None or (t - t0) % switch_every < 0.002:
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jacp, jacr, site)
        J = np.vstack([jacp, jacr])[:, w.arm_dof]
        twist = np.concatenate([0.15 * direction, np.zeros(3)])
        qd = J.T @ np.linalg.solve(J @ J.T + 0.02**2 * np.eye(6), twist)
        qd *= min(1.0, 0.5 / np.max(np.abs(qd)))
        rules.joint_velocity(t, w.arm_q(), qd.tolist())
        q_ref, qd_ref, free = rules.reference(t, w.arm_q(), 0.002)
        w.set_arm_reference(q_ref, qd_ref, free)
        w.step()
        pos.append(w.tool_pose_in_base()[0].copy())
    pos = np.array(pos)
    speed = np.linalg.norm(pos[25:] - pos[:-25], axis=1) / 0.05
    print(
        f"direction change every {switch_every:5.2f} s: commanded 0.150 m/s, "
        f"measured max {speed[50:].max():.3f}, median {np.median(speed[50:]):.3f}"
    )
