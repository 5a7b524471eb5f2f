"""Ground-truth rules: true phase from contacts and poses, balls removed from the drawer."""

import mujoco
import numpy as np

from online_behavior_selection.simulation import ground_truth
from online_behavior_selection.simulation.world import World


def test_start_poses_are_free_space_and_a_view(params):
    drawer = World(params, "drawer", seed=0)
    assert ground_truth.phase(drawer, ground_truth.ContactSummary(drawer)) == "free_space"
    balls = World(params, "balls", seed=0)
    assert ground_truth.phase(balls, ground_truth.ContactSummary(balls)) in (
        "view_front",
        "view_high",
    )


def test_a_ball_lifted_out_of_the_drawer_counts_as_removed(params):
    world = World(params, "balls", seed=0)
    assert ground_truth.balls_removed(world) == []
    m, d = world.model, world.data
    ball = world.ball_bodies[1]
    adr = m.jnt_qposadr[m.body_jntadr[ball]]
    d.qpos[adr : adr + 3] = d.xpos[world.drawer_body] + np.array([0.0, 0.0, 0.9])
    mujoco.mj_forward(m, d)
    assert ground_truth.balls_removed(world) == [1]
