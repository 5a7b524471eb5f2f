"""cfg/Controller.cfg (the controller's live parameters) against the start-up parameters: every
live parameter mirrors a start-up key that doc/nodes/controller.md lists, its default is that
page's default (the built-in one; test_node_pages checks the page against the C++ initializers)
and config/controller.yaml ships the value the page gives for it, its range is the page's, and
the page's "Live parameters" section lists exactly the .cfg's parameters. The .cfg runs with
dynamic_reconfigure's real ParameterGenerator, only generate() is replaced (nothing is written).
"""

from __future__ import annotations

import math
import pathlib
import re
import runpy
import sys

import pytest
import yaml

pg = pytest.importorskip("dynamic_reconfigure.parameter_generator_catkin")

REPO = pathlib.Path(__file__).resolve().parents[2]
CFG = REPO / "cfg" / "Controller.cfg"
PAGE = REPO / "doc" / "nodes" / "controller.md"
AXES = ("x", "y", "z", "rx", "ry", "rz")
SECTIONS = ("impedance", "ball_servo", "ibvs")


def cfg_parameters() -> list[dict]:
    captured = {}

    def generate(self, pkgname, nodename, name):
        captured.update(gen=self, args=(pkgname, nodename, name))
        return 0

    argv = sys.argv
    original = pg.ParameterGenerator.generate
    sys.argv = [str(CFG), "unused", "unused", "unused", "unused"]  # the generator's own paths
    pg.ParameterGenerator.generate = generate
    try:
        with pytest.raises(SystemExit) as exited:
            runpy.run_path(str(CFG), run_name="__main__")
    finally:
        sys.argv = argv
        pg.ParameterGenerator.generate = original
    assert exited.value.code == 0
    assert captured["args"] == ("online_behavior_selection", "controller", "Controller")
    return captured["gen"].group.get_parameters()


def startup_key(name: str) -> tuple[str, int | None]:
    """The start-up parameter a live one mirrors, and the list index for a vector entry."""
    m = re.fullmatch(r"impedance_default_stiffness_(\w+)", name)
    if m:
        return "impedance/default_stiffness", AXES.index(m.group(1))
    for section in SECTIONS:
        if name.startswith(section + "_"):
            return f"{section}/{name[len(section) + 1 :]}", None
    return name, None


def page_parameter(key: str) -> str:
    """The parenthesis of the page's `~key` entry under Parameters."""
    text = PAGE.read_text().split("\n## Parameters\n", 1)[1].split("\n## ", 1)[0]
    m = re.search(rf"^- `~{re.escape(key)}` \((.*?)\) — ", text, re.M)
    assert m, f"doc/nodes/controller.md does not list ~{key} under Parameters"
    return m.group(1)


def value(text: str, index: int | None) -> float:
    values = [float(x) for x in re.findall(r"-?[\d.]+(?:e-?\d+)?|-?inf", text)]
    return values[index] if index is not None else values[0]


def yaml_value(key: str, index: int | None) -> float:
    node = yaml.safe_load((REPO / "config" / "controller.yaml").read_text())
    for part in key.split("/"):
        node = node[part]
    return float(node[index] if index is not None else node)


PARAMETERS = cfg_parameters()


def test_cfg_has_the_operator_knobs():
    names = {p["name"] for p in PARAMETERS}
    for name in ("max_joint_velocity", "max_linear_speed", "max_angular_speed"):
        assert name in names
    assert all(p["type"] == "double" for p in PARAMETERS)


@pytest.mark.parametrize("param", PARAMETERS, ids=lambda p: p["name"])
def test_default_and_range_are_the_start_up_ones(param):
    key, index = startup_key(param["name"])
    entry = page_parameter(key)
    default = re.search(r"default `([^`]+)`", entry).group(1)
    assert param["default"] == value(default, index), f"{param['name']}: page default {default}"
    shipped = re.search(r"controller\.yaml: `([^`]+)`", entry)
    expected = value(shipped.group(1), index) if shipped else param["default"]
    assert yaml_value(key, index) == expected, f"config/controller.yaml {key}"
    # The page gives "> 0" or "≥ 0"; the server clamps at min, the callback refuses 0 for "> 0".
    assert re.search(r"(?:> 0|≥ 0)", entry), f"{key}: range on the page is not > 0 or ≥ 0"
    assert param["min"] == 0.0, param["name"]
    assert param["max"] == "std::numeric_limits<double>::infinity()", param["name"]
    assert not math.isnan(param["default"])


def test_the_page_lists_exactly_the_live_parameters():
    text = PAGE.read_text()
    assert "\n## Live parameters (dynamic_reconfigure)\n" in text
    section = text.split("\n## Live parameters (dynamic_reconfigure)\n", 1)[1].split("\n## ", 1)[0]
    listed = re.findall(r"^- `(\w+)` \(", section, re.M)
    assert listed == [p["name"] for p in PARAMETERS]


# --- config/controller.yaml against the page's declared defaults and ranges -------------------
def _shipped() -> dict:
    """{key: value} of config/controller.yaml, nested sections joined with '/'."""
    out = {}

    def walk(node, prefix):
        for k, v in node.items():
            if isinstance(v, dict):
                walk(v, f"{prefix}{k}/")
            else:
                out[prefix + k] = v

    walk(yaml.safe_load((REPO / "config" / "controller.yaml").read_text()), "")
    return out


SHIPPED = _shipped()
CHECKED: set = set()  # keys whose range was checked
# "range (a, b]", "> a", "≥ a" (a or b a number or another parameter), after the default
RANGE = re.compile(r"(?:range ([(\[])([^,]+), ([^)\]]+)([)\]])|(each )?(>|≥) ([\w./-]+))")


def _bound(text: str) -> float:
    text = text.strip()
    try:
        return float(text)
    except ValueError:  # another parameter's shipped value (rate, min_features, ...)
        return float(SHIPPED[next(k for k in SHIPPED if k.split("/")[-1] == text)])


def test_every_shipped_value_is_a_listed_parameter():
    text = PAGE.read_text().split("\n## Parameters\n", 1)[1].split("\n## ", 1)[0]
    listed = set(re.findall(r"^- `~([^`]+)` \(", text, re.M))
    assert set(SHIPPED) <= listed, sorted(set(SHIPPED) - listed)


@pytest.mark.parametrize("key", sorted(SHIPPED))
def test_shipped_value_is_the_page_default_and_within_its_range(key):
    entry = page_parameter(key)
    shipped = re.search(r"controller\.yaml: `([^`]+)`", entry)
    default = re.search(r"default `([^`]*)`", entry).group(1)
    expected = yaml.safe_load(shipped.group(1) if shipped else default)
    value = SHIPPED[key]
    if default == '""':
        expected = ""
    assert value == expected or (
        isinstance(value, list) and [float(x) for x in value] == [float(x) for x in expected]
    ), f"config/controller.yaml {key} = {value!r}, page {expected!r}"
    # what follows the default (and the shipped value): the range, if the page declares one
    tail = entry.split(shipped.group(0) if shipped else f"default `{default}`", 1)[1]
    for m in RANGE.finditer(tail):
        CHECKED.add(key)
        values = value if isinstance(value, list) else [value]
        for v in values:
            if m.group(1):
                lo, hi = _bound(m.group(2)), _bound(m.group(3))
                assert v > lo if m.group(1) == "(" else v >= lo, f"{key} = {v}: {m.group(0)}"
                assert v < hi if m.group(4) == ")" else v <= hi, f"{key} = {v}: {m.group(0)}"
            else:
                lo = _bound(m.group(7))
                assert v > lo if m.group(6) == ">" else v >= lo, f"{key} = {v}: {m.group(0)}"


def test_the_ranges_were_read():
    """Run after the ranges test (file order): most shipped values have a range on the page."""
    assert len(CHECKED) > 60, sorted(set(SHIPPED) - CHECKED)
