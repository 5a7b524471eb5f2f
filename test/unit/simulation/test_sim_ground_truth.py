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


def test_pull_tracker_ignores_contact_spikes_and_counts_sustained_pulls():
    dt = 0.002
    tracker = ground_truth.PullTracker()
    t = 0.0
    # 2 ms spikes of 2.3 N every 40 ms for 0.5 s (fingertips sliding over the bar): no pull
    for k in range(250):
        tracker.update(t, dt, 2.3 if k % 20 == 0 else 0.0)
        t += dt
    assert tracker.count == 0
    # a 1.6 N pull (the drawer's slide friction) for 1 s, chattering 30 % of the steps: one pull
    for k in range(500):
        tracker.update(t, dt, 0.0 if k % 10 < 3 else 2.3)
        t += dt
    assert tracker.count == 1 and tracker.pulling
    # released for 1 s, then pulled again: a second pull
    for _ in range(500):
        tracker.update(t, dt, 0.0)
        t += dt
    assert not tracker.pulling
    for _ in range(200):
        tracker.update(t, dt, 3.0)
        t += dt
    assert tracker.count == 2
