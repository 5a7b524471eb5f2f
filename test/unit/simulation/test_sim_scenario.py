"""Scenario files: validation errors name file, key and value; events fire and act."""

import pathlib

import numpy as np
import pytest

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.simulation import ground_truth
from online_behavior_selection.simulation.scenario import (
    BallCollector,
    GraspCounter,
    ScenarioRunner,
    load_scenario,
)
from online_behavior_selection.simulation.world import World

SCENARIOS = pathlib.Path(__file__).resolve().parents[3] / "config" / "scenarios"


@pytest.mark.parametrize(
    "name", ["none", "drawer_light", "drawer_strong", "balls_light", "balls_strong"]
)
def test_shipped_scenarios_load(name):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    assert scenario["task"] in ("any", "drawer", "balls")


EVENT = "task: drawer\nevents:\n  - when: {when}\n    do: {do}\n"
BAD = [
    (EVENT.format(when="{time: 1}", do="{shove: {}}"), "shove", "{}"),
    (EVENT.format(when="{whenever: 1}", do="{occlude_camera: {duration: 1}}"), "whenever", "1"),
    (
        EVENT.format(when="{time: 1}", do="{push_ee: {force: [1, 2], duration: 1}}"),
        "force",
        "[1, 2]",
    ),
    (EVENT.format(when="{time: -3}", do="{occlude_camera: {duration: 1}}"), "time", "-3"),
    (
        EVENT.format(when="{time: 1}", do="{silence_topic: {topic: tf, duration: 1}}"),
        "topic",
        "'tf'",
    ),
    (
        EVENT.format(when="{time: 1}", do="{occlude_camera: {duration: 1, colour: 2}}"),
        "colour",
        "2",
    ),
    ("task: kitchen\nevents: []\n", "task", "'kitchen'"),
    ("task: drawer\nevents: []\nextra: 1\n", "extra", "1"),
]


@pytest.mark.parametrize("text, key, value", BAD)
def test_bad_scenarios_are_refused_naming_file_key_and_value(tmp_path, text, key, value):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_scenario(path)
    message = str(err.value)
    assert str(path) in message and key in message and value in message
    assert "\n" not in message


def test_push_fires_when_the_tool_comes_near_the_drawer(params, tmp_path):
    path = tmp_path / "push.yaml"
    path.write_text(
        "task: drawer\nevents:\n  - when: {time: 0.1}\n"
        "    do: {push_ee: {force: [0, 30, 0], duration: 0.3}}\n"
    )
    world = World(params, "drawer", seed=0)
    runner = ScenarioRunner(load_scenario(path), world, log=lambda _m: None)
    y0 = world.tool_position_world()[1]
    for _ in range(200):
        fx = runner.step(world.time, ground_truth.ContactSummary(world))
        world.step(fx.external)
    assert runner.fired_log and runner.fired_log[0][2] == "push_ee"
    assert world.tool_position_world()[1] - y0 > 0.003  # the compliant wrist gives way
    for _ in range(400):
        fx = runner.step(world.time, ground_truth.ContactSummary(world))
        assert not fx.external  # the push is over
        world.step(fx.external)


def test_hold_drawer_keeps_it_shut_against_a_pull(params, tmp_path):
    path = tmp_path / "hold.yaml"
    path.write_text(
        "task: drawer\nevents:\n  - when: {time: 0.0}\n    do: {hold_drawer: {duration: 1.0}}\n"
    )
    world = World(params, "drawer", seed=0)
    runner = ScenarioRunner(load_scenario(path), world, log=lambda _m: None)
    pull = (world.drawer_body, 40.0 * world.drawer_axis_world(), np.zeros(3))
    for _ in range(400):
        fx = runner.step(world.time, ground_truth.ContactSummary(world))
        world.step([*fx.external, pull])
    assert world.drawer_opening() < 0.01
    for _ in range(500):
        fx = runner.step(world.time, ground_truth.ContactSummary(world))
        world.step([*fx.external, pull])
    assert world.drawer_opening() > 0.1  # released after 1 s


def test_scenario_for_the_other_task_is_refused(params):
    world = World(params, "balls", seed=0)
    with pytest.raises(ConfigError, match="task"):
        ScenarioRunner(load_scenario(SCENARIOS / "drawer_light.yaml"), world)


def test_grasp_counter_counts_held_grasps_not_contact_flicker():
    dt = 0.002
    c = GraspCounter(hold_s=0.2, regrasp_gap_s=0.5)
    t = 0.0
    # a closing hand: ball 1 held and lost every few steps for 0.3 s, never 0.2 s at a time
    for k in range(150):
        c.update(t, {1} if k % 20 < 15 else set())
        t += dt
    assert c.count == 0
    for _ in range(150):  # then held 0.3 s: one grasp
        c.update(t, {1})
        t += dt
    assert c.count == 1
    for k in range(100):  # short releases (< 0.5 s) and re-holds: the same grasp
        c.update(t, {1} if k % 50 < 40 else set())
        t += dt
    assert c.count == 1
    for _ in range(300):  # released 0.6 s, then held again 0.3 s: a second grasp
        c.update(t, set())
        t += dt
    for _ in range(150):
        c.update(t, {1})
        t += dt
    assert c.count == 2
    for _ in range(150):  # another ball held while the first is: a third
        c.update(t, {1, 2})
        t += dt
    assert c.count == 3


def test_ball_collector_takes_a_ball_once_it_has_stayed_out_for_the_delay():
    dt = 0.002
    c = BallCollector(delay_s=1.0)
    t = 0.0
    taken = []
    for k in range(400):  # ball 2 out for 0.6 s, then dropped back in: not taken
        taken += c.update(t, [2] if k < 300 else [])
        t += dt
    assert taken == []
    for _ in range(500):  # out again, seen from 0 to 0.998 s
        taken += c.update(t, [2])
        t += dt
    assert taken == []
    taken += c.update(t, [2])  # 1.0 s out
    assert taken == [2]
    for _ in range(1000):  # out (put aside) for good, and ball 0 out for 2 s: each taken once
        taken += c.update(t, [0, 2])
        t += dt
    assert taken == [2, 0]
    assert c.taken == [2, 0]


def test_a_ball_set_aside_is_out_of_the_drawer_at_rest_and_out_of_the_camera_view(params):
    world = World(params, "balls", seed=3)
    camera_x = world.tool_position_world()[0]
    world.set_ball_aside(1)
    for _ in range(250):
        world.step()
    assert ground_truth.balls_removed(world) == [1]
    ball = world.ball_positions()[1]
    assert ball[0] < camera_x - 0.5  # behind the robot; the camera looks toward +x
    assert abs(ball[2] - params.balls.radius) < 0.005  # on the floor
    m, d = world.model, world.data
    vadr = m.jnt_dofadr[m.body_jntadr[world.ball_bodies[1]]]
    assert np.linalg.norm(d.qvel[vadr : vadr + 6]) < 1e-3


def test_a_ball_set_aside_goes_behind_the_base_wherever_the_base_stands(params):
    params.robot.base_xyz = [0.5, 1.0, 0.6]
    params.robot.base_yaw = np.pi / 2  # facing world +y
    world = World(params, "balls", seed=3)
    world.set_ball_aside(0)
    offset = world.ball_positions()[0][:2] - params.robot.base_xyz[:2]
    assert offset @ [0.0, 1.0] == pytest.approx(-0.8)  # behind, along the base's heading


def test_the_experimenter_takes_are_told_apart_from_the_disturbances():
    take = BallCollector.take_text(42.34, 2)
    assert "ball 2" in take and BallCollector.is_take(take)
    assert not BallCollector.is_take("push_ee: 25 N on the hand for 1.0 s")
