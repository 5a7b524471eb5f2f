"""cfg/Controller.cfg (the controller's live parameters) against the parameters' declaration,
cfg/controller_parameters.yaml: the .cfg has exactly the declared live parameters, in the
declared order, each with the declared default and the declared range's minimum, and the page's
"Live parameters" section lists exactly them with those defaults and ranges. The .cfg runs with
dynamic_reconfigure's real ParameterGenerator, only generate() is replaced (nothing is written).
"""

from __future__ import annotations

import importlib.util
import pathlib
import re
import runpy
import sys

import pytest

pg = pytest.importorskip("dynamic_reconfigure.parameter_generator_catkin")

REPO = pathlib.Path(__file__).resolve().parents[2]
CFG = REPO / "cfg" / "Controller.cfg"
PAGE = REPO / "doc" / "nodes" / "controller.md"
_spec = importlib.util.spec_from_file_location(
    "controller_parameters", REPO / "tools" / "controller_parameters.py"
)
cp = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = cp  # its dataclasses look their module up
_spec.loader.exec_module(cp)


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


def declared_live() -> list[tuple[str, object, float]]:
    """(name, the start-up parameter, default) of every declared live parameter, in the order
    the .cfg must have: its groups' (live_groups), within a group the declaration's."""
    out = []
    params = cp.parameters()
    for group in cp.live_groups():
        for p in params:
            if p.live and p.live["group"] == group:
                defaults = p.default if p.size else [p.default]
                out += [(name, p, d) for name, d in zip(p.live_names(), defaults, strict=True)]
    return out


PARAMETERS = cfg_parameters()
LIVE = declared_live()


def test_cfg_has_the_operator_knobs():
    names = {p["name"] for p in PARAMETERS}
    for name in ("max_joint_velocity", "max_linear_speed", "max_angular_speed"):
        assert name in names
    assert all(p["type"] == "double" for p in PARAMETERS)


def test_cfg_has_exactly_the_declared_live_parameters_in_order():
    assert [p["name"] for p in PARAMETERS] == [name for name, _, _ in LIVE]
    assert len(PARAMETERS) == 29


@pytest.mark.parametrize("param", PARAMETERS, ids=lambda p: p["name"])
def test_default_and_range_are_the_declared_ones(param):
    name, declared, default = next(entry for entry in LIVE if entry[0] == param["name"])
    assert param["default"] == default, f"{name}: declared default {default}"
    assert declared.low is not None and declared.low.key is None, f"{name}: no numeric minimum"
    assert param["min"] == declared.low.value, name
    # The server clamps at min; the callback refuses the bound itself where it is exclusive.
    assert declared.high is None, name
    assert param["max"] == "std::numeric_limits<double>::infinity()", name
    assert param["description"] == declared.live["description"].format(
        element=name.rsplit("_", 1)[-1]
    )


def _live_section() -> str:
    text = PAGE.read_text()
    assert "\n## Live parameters (dynamic_reconfigure)\n" in text
    return text.split("\n## Live parameters (dynamic_reconfigure)\n", 1)[1].split("\n## ", 1)[0]


def test_the_page_lists_exactly_the_live_parameters():
    listed = re.findall(r"^- `(\w+)` \(", _live_section(), re.M)
    assert listed == [p["name"] for p in PARAMETERS]


@pytest.mark.parametrize("entry", LIVE, ids=lambda e: e[0])
def test_the_page_gives_the_declared_default_and_range(entry):
    name, declared, default = entry
    m = re.search(rf"^- `{name}` \((.*?)\) — ", _live_section(), re.M)
    assert m, name
    paren = m.group(1)
    page_default = re.search(r"default `([^`]+)`", paren).group(1)
    assert float(page_default) == default, f"{name}: page default {page_default}"
    assert f", {cp.range_text(declared).removeprefix('each ')}" in paren, (
        f"{name}: page ({paren}), declared range {declared.range}"
    )
