"""World physics: drawer, FT sensor sign and magnitude, gravity-compensated joint servo."""

import mujoco
import numpy as np
from sim_helpers import frame, place_arm

from online_behavior_selection.common.world_description import Drawer
from online_behavior_selection.simulation.kinematics import solve_tool_pose
from online_behavior_selection.simulation.world import World

HORIZONTAL_STARTS = [
    [0.0, 1.37, 0.0, 1.30, 0.0, -1.10, 0.0],
    [0.0, 1.0, 0.0, 1.8, 0.0, -1.2, 0.0],
]


def test_drawer_opens_under_pull_and_stops_at_limit(params):
    world = World(params, "drawer", seed=1)
    axis = world.drawer_axis_world()
    pull = [(world.drawer_body, 30.0 * axis, np.zeros(3))]
    for _ in range(1500):
        world.step(pull)
    assert abs(world.drawer_opening() - params.drawer.travel) < 0.005
    assert abs(world.drawer_velocity()) < 0.01


def test_drawer_friction_holds_against_a_weak_pull(params):
    world = World(params, "drawer", seed=1)
    weak = [
        (
            world.drawer_body,
            0.6 * params.drawer.slide_friction * world.drawer_axis_world(),
            np.zeros(3),
        )
    ]
    for _ in range(500):
        world.step(weak)
    assert world.drawer_opening() < 0.002


def test_servo_holds_still_with_gravity_compensation(params):
    world = World(params, "drawer", seed=2)
    q0 = world.arm_q()
    for _ in range(1000):
        world.step()
    assert np.max(np.abs(world.arm_q() - q0)) < 2e-3


def test_ft_reads_hand_weight_in_free_air(params):
    world = World(params, "drawer", seed=2)
    for _ in range(500):
        world.step()
    force, _ = world.ft_load()
    m = world.model
    ft_body = m.site_bodyid[world.ft_site]
    weight = m.body_subtreemass[ft_body] * 9.81
    # the load hangs down: world -z expressed in the sensor frame
    R = world.data.site_xmat[world.ft_site].reshape(3, 3)
    expected = R.T @ np.array([0.0, 0.0, -weight])
    assert np.allclose(force, expected, atol=0.15)


def test_pressing_the_plate_reads_the_contact_force_on_the_ft_sensor(params):
    world = World(params, "drawer", seed=3)
    axis = world.drawer_axis_world()  # out of the cabinet, toward the robot
    front = world.data.xpos[world.drawer_body]
    tip = params.hand.link_count * params.hand.link_length + params.hand.link_radius
    R = frame(-axis, [0, 0, -1])  # tool z into the plate, tool x down
    target = front + axis * (tip + 0.01) + np.array([0.0, 0.0, 0.34])
    q = place_arm(world, target, R, HORIZONTAL_STARTS)
    for _ in range(300):
        world.step()
    tare, tare_t = world.ft_load()
    # drive the servo 13 mm further in (3 mm past touching): the fingertips press on the plate
    q_in = solve_tool_pose(world, target - axis * 0.013, R, q_start=q)
    world.set_arm_reference(q_in, np.zeros(7))
    for _ in range(1000):
        world.step()
    force, _ = world.ft_load()
    measured = force - tare
    contact, n = world.force_between(world.hand_geoms, world.drawer_geoms)
    assert n > 0
    Rs = world.data.site_xmat[world.ft_site].reshape(3, 3)
    pressed = Rs.T @ contact  # what the hand exerts on the plate, in the sensor frame
    assert pressed[2] > 3.0  # pushing forward along tool z
    assert measured[2] < -3.0  # ATI convention: pushing forward reads Fz < 0
    assert np.linalg.norm(measured + pressed) < 0.1 * np.linalg.norm(pressed)


def test_drawer_geometry_is_inside_the_slot(params):
    world = World(params, "drawer", seed=0)
    mujoco.mj_forward(world.model, world.data)
    assert Drawer.HANDLE_Z > Drawer.FLOOR_Z
    assert world.ball_positions().shape == (params.balls.count, 3)
    assert all(world.ball_in_drawer(i) for i in range(params.balls.count))


def _roll_after_a_nudge(params, seconds):
    """Ball 0 of the ball task's seed-1 world, alone, rolled toward the cabinet at 0.1 m/s:
    (distance travelled, speed) after `seconds`."""
    world = World(params, "balls", seed=1)
    m, d = world.model, world.data
    for i in range(1, params.balls.count):
        world.set_ball_aside(i)
    for _ in range(200):  # settle on the floor
        world.step()
    start = world.ball_positions()[0].copy()
    dof = m.jnt_dofadr[m.body_jntadr[world.ball_bodies[0]]]
    v = -0.1 * world.drawer_axis_world()
    d.qvel[dof : dof + 3] = v
    d.qvel[dof + 3 : dof + 6] = np.cross([0.0, 0.0, 1.0], v) / params.balls.radius  # rolling
    for _ in range(int(seconds / m.opt.timestep)):
        world.step()
    travelled = np.linalg.norm((world.ball_positions()[0] - start)[:2])
    return travelled, np.linalg.norm(d.qvel[dof : dof + 3])


def test_a_nudged_ball_rolls_to_a_stop(params):
    # Rolling friction: without it (contact dimension 4) the ball rolls on at a steady speed
    # until a wall stops it, and balls the hand nudged ended up inside the cabinet.
    travelled, speed = _roll_after_a_nudge(params, 2.0)
    assert travelled < 0.12 and speed < 0.005, (travelled, speed)
    params.balls.rolling_friction = 0.0
    travelled, speed = _roll_after_a_nudge(params, 2.0)
    assert travelled > 0.15 and speed > 0.05, (travelled, speed)
