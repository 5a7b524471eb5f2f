"""World parameter files: a bad value stops the simulator with one line naming file, key, value;
the same seed gives the same episode, different seeds different layouts."""

import pathlib

import numpy as np
import pytest
import yaml

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.common.world_description import DEFAULT_WORLD_FILE, load_world_params
from online_behavior_selection.simulation.model_builder import WorldLayout
from online_behavior_selection.simulation.world import World


def write_variant(tmp_path, section, key, value):
    data = yaml.safe_load(pathlib.Path(DEFAULT_WORLD_FILE).read_text())
    if value is None:
        del data[section][key]
    else:
        data[section][key] = value
    path = tmp_path / "world.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    "section, key, value, shown",
    [
        ("physics", "timestep", 0.5, "0.5"),
        ("physics", "timestep", "fast", "'fast'"),
        ("robot", "kp", [1.0, 2.0], "[1.0, 2.0]"),
        ("robot", "stream_servo", "torque", "'torque'"),
        ("hand", "finger_count", 2.5, "2.5"),
        ("camera", "width", 0, "0"),
        ("balls", "colour", "green", "'green'"),
        ("drawer", "travel", None, "missing"),
    ],
)
def test_bad_world_values_are_refused(tmp_path, section, key, value, shown):
    path = write_variant(tmp_path, section, key, value)
    with pytest.raises(ConfigError) as err:
        load_world_params(path)
    message = str(err.value)
    assert str(path) in message and f"{section}.{key}" in message and shown in message
    assert "\n" not in message


def test_unreadable_world_file_is_named(tmp_path):
    with pytest.raises(ConfigError, match="nothing.yaml"):
        load_world_params(tmp_path / "nothing.yaml")


def test_same_seed_same_episode_other_seed_other_layout():
    params = load_world_params()
    a, b, c = (WorldLayout(params, "balls", s) for s in (3, 3, 4))
    assert np.array_equal(a.arm_q, b.arm_q) and np.array_equal(a.balls_xy, b.balls_xy)
    assert not np.array_equal(a.arm_q, c.arm_q)
    assert not np.allclose(a.balls_xy, c.balls_xy)
    worlds = [World(params, "drawer", seed=7) for _ in range(2)]
    push = [(worlds[0].palm_body, np.array([0.0, 20.0, 0.0]), np.zeros(3))]
    for _ in range(300):
        for w in worlds:
            w.step([(w.palm_body, push[0][1], push[0][2])])
    assert np.array_equal(worlds[0].data.qpos, worlds[1].data.qpos)


def test_seeded_ranges_are_respected():
    params = load_world_params()
    for seed in range(20):
        layout = WorldLayout(params, "drawer", seed)
        nominal = np.array(params.robot.start_drawer)
        assert np.all(np.abs(layout.arm_q - nominal) <= params.robot.start_jitter)
        front = np.array(params.cabinet.front_xyz_drawer[:2])
        assert np.all(np.abs(layout.cabinet_xy - front) <= params.cabinet.jitter_xy)
        assert abs(layout.cabinet_yaw - params.cabinet.yaw) <= params.cabinet.jitter_yaw


def test_each_task_places_its_balls_within_its_own_distance_of_the_plate():
    # Drawer frame: the plate's inner face at x = -PLATE_THICKNESS, the drawer's inside at x < it.
    from online_behavior_selection.common.world_description import Drawer

    params = load_world_params()
    b = params.balls
    assert b.max_distance_from_plate < b.drawer_task_max_distance_from_plate
    for task, reach in (
        ("balls", b.max_distance_from_plate),
        ("drawer", b.drawer_task_max_distance_from_plate),
    ):
        farthest = max(
            -Drawer.PLATE_THICKNESS - xy[0]
            for seed in range(30)
            for xy in WorldLayout(params, task, seed).balls_xy
        )
        assert reach - 0.02 < farthest <= reach + 1e-9, (task, farthest)


def test_a_velocity_loop_filter_too_fast_for_the_timestep_is_refused(tmp_path):
    data = yaml.safe_load(pathlib.Path(DEFAULT_WORLD_FILE).read_text())
    data["robot"]["velocity_loop"]["velocity_filter_omega"] = 400.0  # x 2 ms > 0.5
    path = tmp_path / "world.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=r"'robot\.velocity_loop\.velocity_filter_omega' = 400"):
        load_world_params(path)
