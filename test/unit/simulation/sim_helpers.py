"""Shared set-ups for the simulation tests (no ROS)."""

import mujoco
import numpy as np

from online_behavior_selection.simulation.kinematics import solve_tool_pose


def frame(z_axis, x_hint):
    """Rotation matrix with the given z axis and x as close to x_hint as possible."""
    z = np.asarray(z_axis, float)
    z /= np.linalg.norm(z)
    x = np.asarray(x_hint, float) - (np.asarray(x_hint, float) @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def place_arm(world, position, rotation, starts):
    """Solve IK from several starts, put the arm there at rest and servo it there."""
    for start in starts:
        q = solve_tool_pose(world, position, rotation, q_start=start)
        if q is not None:
            world.data.qpos[world.arm_qpos] = q
            world.data.qvel[:] = 0.0
            world.set_arm_reference(q, np.zeros(7))
            mujoco.mj_forward(world.model, world.data)
            return q
    raise AssertionError(f"no IK solution for {position}")


def set_hand_curl(world, inflation):
    """Start the hand at rest at this inflation (finger joints already curled, valves there)."""
    m, d = world.model, world.data
    for j in range(m.njnt):
        if m.joint(j).name.startswith("hand/finger"):
            d.qpos[m.jnt_qposadr[j]] = inflation * world.params.hand.curl_at_full_inflation
    world.inflation = inflation
    world.set_inflation(inflation)
