"""The arm's kinematics for the analyses: the URDF as the simulator's MuJoCo model builds it."""

from __future__ import annotations

import mujoco

from ...common.world_description import load_world_params
from ...simulation.kinematics import tool_jacobian
from ...simulation.world import World


class ArmModel:
    """The tool Jacobian at any joint vector, on a scratch copy of the world's data."""

    def __init__(self, world_task: str):
        self.world = World(load_world_params(), world_task, seed=0)
        self._scratch = mujoco.MjData(self.world.model)

    def tool_jacobian(self, q):
        """6x7 [linear; angular] Jacobian of the tool site (base frame) at joints q."""
        return tool_jacobian(self.world, self._scratch, q)
