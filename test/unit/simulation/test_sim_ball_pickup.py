"""Picking a tennis ball up from the drawer floor, through contact and friction only.

Scripted like the task's controllers (config/tasks/ball_grasping.yaml) on what the robot senses
(tared FT, joint servo references): slightly pre-curled fingertips go down behind the ball, slide
toward the front plate pushing the ball against it, squeeze, inflate, and lift while keeping a
5 N push on the plate. The curling fingertips slide under the ball and roll it up the slippery
plate into the hand, which carries it out above the rim. Where the hand goes down comes from the
ball's true position here (the episode servos on the ball detector instead).
"""

import pathlib

import mujoco
import numpy as np
import yaml
from sim_helpers import frame, set_hand_curl

from online_behavior_selection.common.world_description import Drawer
from online_behavior_selection.simulation import ground_truth
from online_behavior_selection.simulation.kinematics import solve_tool_pose
from online_behavior_selection.simulation.world import World

DOWN_STARTS = [
    [0.0, 0.14, 0.0, 2.5, 0.0, -0.27, 0.0],
    [0.0, 1.0, 0.0, 1.3, 0.0, 0.8, 0.0],
    [0.0, 0.4, 0.0, 2.0, 0.0, 0.7, 0.0],
]
PRE_CURL = 0.21  # inflation: fingertips 63 mm ahead of and 87 mm below the tool origin
GRASP_INFLATION = 0.7  # 60 degrees per joint: the fingers close around the ball, not past it
BEHIND_BALL = 0.13  # m, tool origin behind the ball centre (away from the plate)
FORCE_GAIN = 0.004  # m/s per N, the impedance controller's force servo
PUSH_DOWN = 2.0  # N on the drawer floor while sliding toward the plate
AT_PLATE = 6.0  # N of -Fx: the ball (or the fingers) pressed against the plate
PUSH_PLATE = 8.0  # N of -Fx kept while lifting (5 N: the hand backs off as the fingers close)
LIFT_TO = 0.30  # m above the drawer floor
# center_on_contact (the task's slide and squeeze): the controller's own parameters
CONTACT_CENTRING = yaml.safe_load(
    (pathlib.Path(__file__).resolve().parents[3] / "config/controller.yaml").read_text()
)["impedance"]


def contact_centring_speed(wrench):
    """Tool-y speed of center_on_contact for a tared wrench (ImpedanceController, tool frame)."""
    c = CONTACT_CENTRING
    if -wrench[0] < c["contact_center_min_force"]:
        return 0.0
    tz = wrench[5]
    band = c["contact_center_deadband"]
    tz = 0.0 if abs(tz) <= band else tz - np.copysign(band, tz)
    cap = c["contact_center_max_speed"]
    return float(np.clip(c["contact_center_gain"] * tz, -cap, cap))


def ball_nearest_the_plate(world):
    return int(np.argmax([world.drawer_front_distance(b) for b in world.ball_positions()]))


def place_ball(world, index, distance):
    """Move ball `index` along the drawer axis to `distance` (m) from the plate's inner face."""
    m, d = world.model, world.data
    position = world.ball_positions()[index]
    now = -world.drawer_front_distance(position) - Drawer.PLATE_THICKNESS
    joint = m.body_jntadr[world.ball_bodies[index]]
    qadr = m.jnt_qposadr[joint]
    d.qpos[qadr : qadr + 3] = position - world.drawer_axis_world() * (distance - now)
    mujoco.mj_forward(m, d)


def lone_ball_world(params, seed, distance):
    """The seed's ball-task world with ball 0 `distance` (m) from the plate, the others aside."""
    world = World(params, "balls", seed=seed)
    for other in range(1, params.balls.count):
        world.set_ball_aside(other)
    place_ball(world, 0, distance)
    return world


def picked_up(world, ball, stage, height):
    """The pick-up lifted `ball` out above the rim and the hand still holds it."""
    rim = Drawer.WALL_TOP_Z - Drawer.FLOOR_Z
    out = ball in ground_truth.balls_removed(world)
    held = ground_truth.ball_grasped(world, ground_truth.ContactSummary(world), ball)
    return stage == "lifted" and out and held and height > rim + world.params.balls.radius


def scripted_ball_pickup(world, ball, lateral_offset=0.0, center_on_contact=False):
    """Returns (stage reached, ball centre height above the drawer floor at the end).
    lateral_offset (m): the approach is moved this far sideways of the ball, along the plate
    (tools/ball_pickup_reach.py --lateral). center_on_contact: the hand slides sideways by
    the torque of the ball pressed on the plate while squeezing and before it rises, as the
    task's controllers do."""
    params = world.params
    m, d = world.model, world.data
    toward_plate = world.drawer_axis_world()
    toward_plate[2] = 0.0
    toward_plate /= np.linalg.norm(toward_plate)
    R = frame([0, 0, -1], toward_plate)  # tool z down, palm side (tool x) toward the plate
    centre = world.ball_positions()[ball]
    floor = centre[2] - params.balls.radius
    sideways = np.cross([0.0, 0.0, 1.0], toward_plate)
    target = (
        centre
        - toward_plate * BEHIND_BALL
        + sideways * lateral_offset
        + [0, 0, 0.2 - params.balls.radius]
    )
    q = next(
        (
            q
            for q in (solve_tool_pose(world, target, R, q_start=s) for s in DOWN_STARTS)
            if q is not None
        ),
        None,
    )
    assert q is not None, f"no IK solution above ball {ball}"
    d.qpos[world.arm_qpos] = q
    d.qvel[:] = 0.0
    world.set_arm_reference(q, np.zeros(7))
    set_hand_curl(world, PRE_CURL)
    mujoco.mj_forward(m, d)
    for _ in range(100):
        world.step()
    tare = np.concatenate(world.ft_load())
    stage, since, dt = "descend", 0.0, 0.01
    for k in range(int(20.0 / m.opt.timestep)):
        if k % 5 == 0:  # 100 Hz controller on the tared wrench (sensor axes = tool axes)
            t = k * m.opt.timestep
            wrench = np.concatenate(world.ft_load()) - tare
            force = wrench[:3]
            v = np.zeros(3)  # tool frame
            if stage == "descend":
                v[2] = 0.05
                if force[2] < -4.0:
                    stage = "push"
            elif stage in ("push", "squeeze"):
                v[0] = 0.03
                v[2] = FORCE_GAIN * (force[2] + PUSH_DOWN)
                if stage == "push" and force[0] < -AT_PLATE:
                    stage, since = "squeeze", t
                elif stage == "squeeze" and t - since > 1.0:
                    stage, since = "lift", t
            elif stage == "lift":
                world.set_inflation(GRASP_INFLATION)
                v[0] = FORCE_GAIN * (force[0] + PUSH_PLATE)
                v[2] = -0.03 if t - since > 1.0 else 0.0  # rise once the fingers have closed
                if world.tool_position_world()[2] - floor > LIFT_TO:
                    stage = "lifted"
            else:
                break
            before_rise = stage in ("push", "squeeze") or (stage == "lift" and t - since <= 1.0)
            if center_on_contact and before_rise:
                v[1] = contact_centring_speed(wrench)
            target = target + R @ v * dt
            q_new = solve_tool_pose(world, target, R, q_start=q, iterations=30, tol=1e-5)
            q_new = q if q_new is None else q_new
            world.set_arm_reference(q_new, (q_new - q) / dt)
            q = q_new
        world.step()
    for _ in range(250):  # hold still for 0.5 s: the ball must stay in the hand
        world.step()
    return stage, world.ball_positions()[ball][2] - floor


def test_hand_picks_balls_up_from_the_drawer_floor(params):
    lifted = []
    for seed in range(1, 11):
        world = World(params, "balls", seed=seed)
        assert world.model.neq == 0  # nothing attaches the ball to the hand
        ball = ball_nearest_the_plate(world)
        lifted.append(picked_up(world, ball, *scripted_ball_pickup(world, ball)))
    assert sum(lifted) >= 8, lifted


def test_centring_on_the_pressed_ball_takes_balls_2_cm_off_the_hands_axis(params):
    """A ball reaching the plate 2 cm off the hand's axis squirts out sideways as the fingers
    close, unless the hand first slides onto it by the ball's torque (center_on_contact)."""

    def picked(seed, lateral, centring):
        world = lone_ball_world(params, seed, 0.05)
        return picked_up(world, 0, *scripted_ball_pickup(world, 0, lateral, centring))

    trials = [(seed, lateral) for seed in range(1, 5) for lateral in (0.02, -0.02)]
    centred = [picked(seed, lateral, True) for seed, lateral in trials]
    assert sum(centred) >= 6, centred
    uncentred = [picked(seed, lateral, False) for seed, lateral in trials]
    assert sum(uncentred) <= 2, uncentred
