"""The controller's parameter declaration (cfg/controller_parameters.yaml) against what is derived
from it or must agree with it: the Parameters section of doc/nodes/controller.md is the one
generated from it, config/controller.yaml ships declared keys of their declared type, within
their declared range, with the built-in default unless the declaration gives the shipped value.
The C++ side (the generated header: defaults, reading, range checks) is tested by the gtests;
cfg/Controller.cfg by test_controller_cfg.py.
"""

from __future__ import annotations

import importlib.util
import math
import pathlib
import sys

import pytest
import yaml

REPO = pathlib.Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location(
    "controller_parameters", REPO / "tools" / "controller_parameters.py"
)
cp = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = cp  # its dataclasses look their module up
_spec.loader.exec_module(cp)

PARAMS = {p.key: p for p in cp.parameters()}
READ = {k: p for k, p in PARAMS.items() if p.read}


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


def test_the_page_lists_the_declaration():
    page = cp.PAGE.read_text()
    assert cp.write_page(cp.page_section()) == page, (
        "doc/nodes/controller.md, Parameters: not the declaration's; "
        "run tools/controller_parameters.py page --write"
    )


def test_the_declaration_has_every_kind_of_entry():
    assert len(READ) > 80
    assert {p.type for p in READ.values()} == {
        "bool",
        "int",
        "double",
        "string",
        "double[]",
        "double[3]",
        "double[6]",
    }
    assert {p.struct for p in READ.values()} == {"node", "core"}


@pytest.mark.parametrize("key", sorted(READ))
def test_defaults_are_within_their_ranges(key):
    p = READ[key]
    if p.note == "off" and p.size:  # the workspace box's infinite corners: off
        return
    assert cp.within(p, p.default, lambda k: READ[k].default), f"{key} = {p.default!r}"


def test_every_shipped_value_is_declared():
    assert set(SHIPPED) <= set(READ), sorted(set(SHIPPED) - set(READ))


@pytest.mark.parametrize("key", sorted(SHIPPED))
def test_shipped_value_is_the_declared_one_of_its_type_and_within_its_range(key):
    p, value = READ[key], SHIPPED[key]
    assert cp._of_type(value, p.type), f"config/controller.yaml {key} = {value!r}: not {p.type}"
    expected = p.shipped_value()
    same = value == expected and type(value) is type(expected)
    if isinstance(value, list):
        same = [float(x) for x in value] == [float(x) for x in expected]
    elif isinstance(value, float | int) and not isinstance(value, bool):
        same = float(value) == float(expected) and (p.type != "int" or isinstance(value, int))
    assert same, f"config/controller.yaml {key} = {value!r}, declared {expected!r}" + (
        "" if p.shipped is not None else " (the default: give `shipped:` if it differs)"
    )
    assert cp.within(p, value, lambda k: SHIPPED.get(k, READ[k].default)), (
        f"config/controller.yaml {key} = {value!r}: outside {p.range}"
    )


def test_a_declared_shipped_value_is_shipped():
    for key, p in READ.items():
        if p.shipped is not None:
            assert key in SHIPPED, f"{key}: declared shipped {p.shipped!r}, not in the file"


@pytest.mark.parametrize(
    ("range_", "inside", "outside"),
    [
        ("> 0", [1e-9, 5.0], [0.0, -1.0, math.inf, math.nan]),
        (">= 0", [0.0, 2.0], [-1e-9, math.nan]),
        ("(0, 1]", [0.5, 1.0], [0.0, 1.5]),
        ("[0, 60]", [0.0, 60.0], [-1.0, 61.0]),
        ("< 3", [2.0], [3.0]),
    ],
)
def test_ranges_parse_and_hold(range_, inside, outside):
    low, high = cp.parse_range(range_)
    p = cp.Param("x", "double", "", "core", 0.0, range_, low, high)
    for v in inside:
        assert cp.within(p, v), (range_, v)
    for v in outside:
        assert not cp.within(p, v), (range_, v)


def test_a_bad_declaration_is_refused(tmp_path):
    good = yaml.safe_load(cp.DECLARATION.read_text())
    cases = {
        "unknown field": ("rate", {"defualt": 1.0}),
        "default of the wrong type": ("rate", {"default": "fast"}),
        "bad range": ("rate", {"range": "0..2000"}),
        "bound of another struct": ("rate", {"range": ">= ibvs/min_features"}),
    }
    for why, (key, change) in cases.items():
        data = yaml.safe_load(yaml.safe_dump(good))
        entry = next(p for g in data["groups"] for p in g["parameters"] if p["key"] == key)
        entry.update(change)
        path = tmp_path / "declaration.yaml"
        path.write_text(yaml.safe_dump(data))
        with pytest.raises(ValueError):
            cp.load(path)
        assert why
