"""One checker and one error type for the YAML files: ConfigError names file and key, one line."""

import pytest

from online_behavior_selection.common.config_check import Checker, ConfigError, load_yaml
from online_behavior_selection.safety.envelope import load_envelope
from online_behavior_selection.vision.ball_detector import BallDetectorParams


def test_a_nested_key_is_named_with_its_section_and_the_value():
    root = Checker("world.yaml", {"drawer": {"handle_radius": -1, "typo": 3}})
    s = root.section("drawer")
    with pytest.raises(ConfigError) as err:
        s.number("handle_radius", 0.0, 0.1)
    assert str(err.value) == "world.yaml: key 'drawer.handle_radius' = -1: must be in [0.0, 0.1]"
    with pytest.raises(ConfigError, match=r"^world.yaml: key 'drawer.typo' = 3: unknown key$"):
        s.finish()
    with pytest.raises(ConfigError, match=r"^world.yaml: key 'camera' is missing$"):
        root.section("camera")


@pytest.mark.parametrize(
    ("text", "why"),
    [
        ("a: [1, 2", "not valid YAML"),
        ("- 1\n- 2\n", "top level must be a mapping, got list"),
    ],
)
def test_an_unreadable_file_is_named(tmp_path, text, why):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=why) as err:
        load_yaml(path)
    assert str(err.value).startswith(f"{path}: ") and "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="cannot read"):
        load_yaml(tmp_path / "absent.yaml")


def test_the_robot_side_and_vision_files_raise_the_same_type(tmp_path):
    path = tmp_path / "safety.yaml"
    path.write_text("max_joint_velocity: 1.0\n")
    with pytest.raises(ConfigError, match=r"safety.yaml: key 'workspace' is missing"):
        load_envelope(path)
    with pytest.raises(ConfigError, match=r"^ball.yaml: min_fill=2\.0"):
        BallDetectorParams.from_dict({"min_fill": 2.0}, "ball.yaml")
