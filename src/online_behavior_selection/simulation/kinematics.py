"""Numerical inverse kinematics on the simulation model, for scripted tests and start poses.

Damped least squares on MuJoCo's site Jacobian of wam/tool; works on a scratch MjData so the
running simulation is never touched. The controllers use KDL on the URDF, not this.
"""

import mujoco
import numpy as np


def tool_jacobian(world, data, q):
    """6x7 Jacobian [linear; angular] of wam/tool at joint angles q, base = world frame, on a
    scratch MjData `data` of world.model (analysis of recorded joint states)."""
    m = world.model
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool_site")
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    data.qpos[world.arm_qpos] = q
    mujoco.mj_kinematics(m, data)
    mujoco.mj_comPos(m, data)
    mujoco.mj_jacSite(m, data, jacp, jacr, site)
    return np.vstack([jacp[:, world.arm_dof], jacr[:, world.arm_dof]])


def solve_tool_pose(world, position, rotation, q_start=None, iterations=300, tol=1e-4):
    """Joint angles putting wam/tool at (world position[3], world rotation 3x3), or None."""
    m = world.model
    d = mujoco.MjData(m)
    d.qpos[:] = world.data.qpos
    q = world.arm_q() if q_start is None else np.array(q_start, float)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool_site")
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    lo, hi = world.arm_range[:, 0], world.arm_range[:, 1]
    for _ in range(iterations):
        d.qpos[world.arm_qpos] = q
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        R = d.site_xmat[site].reshape(3, 3)
        e_pos = np.asarray(position) - d.site_xpos[site]
        e_rot = 0.5 * sum(np.cross(R[:, i], np.asarray(rotation)[:, i]) for i in range(3))
        err = np.concatenate([e_pos, e_rot])
        if np.linalg.norm(err) < tol:
            return q
        mujoco.mj_jacSite(m, d, jacp, jacr, site)
        J = np.vstack([jacp, jacr])[:, world.arm_dof]
        dq = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), err)
        q = np.clip(q + np.clip(dq, -0.2, 0.2), lo, hi)
    return None
