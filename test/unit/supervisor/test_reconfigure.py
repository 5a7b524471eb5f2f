"""Live reconfiguration of the supervisor: cfg/Supervisor.cfg agrees with the start-up
parameters, a change is validated as at start-up, and the cores take it without a reset."""

import pathlib
import runpy
import sys
import types
from unittest import mock

import numpy as np
import pytest
import yaml

from online_behavior_selection.supervisor.hmm import HmmFilter, transition_matrix
from online_behavior_selection.supervisor.params import (
    RECONFIGURABLE,
    ParameterError,
    read_parameters,
    reconfigured,
)
from online_behavior_selection.supervisor.selectors import LinearSelector, ReactiveSelector

REPO = pathlib.Path(__file__).resolve().parents[3]


def cfg_parameters():
    """name -> (type, default, min, max) as cfg/Supervisor.cfg hands them to the generator
    (the script run with a recording stand-in for dynamic_reconfigure's generator)."""
    added = {}

    class Group:
        def add(self, name, kind, _level, description, default, lo=None, hi=None, **_kw):
            assert "'" not in description and '"' not in description, name  # generator refuses
            added[name] = (kind, default, lo, hi)

    class Generator:
        def add_group(self, _name):
            return Group()

        def const(self, *args):
            return args

        def enum(self, options, _description):
            return options

        def generate(self, *_args):
            return 0

    fake = types.ModuleType("dynamic_reconfigure.parameter_generator_catkin")
    fake.ParameterGenerator = Generator
    with mock.patch.dict(sys.modules, {"dynamic_reconfigure.parameter_generator_catkin": fake}):
        with pytest.raises(SystemExit):
            runpy.run_path(str(REPO / "cfg" / "Supervisor.cfg"), run_name="__main__")
    return added


def defaults():
    return read_parameters(lambda _key, default: default)


def test_cfg_declares_exactly_the_reconfigurable_parameters():
    assert sorted(cfg_parameters()) == sorted(RECONFIGURABLE)


def test_cfg_defaults_are_the_start_up_defaults():
    d = defaults()
    for name, (_kind, default, _lo, _hi) in cfg_parameters().items():
        assert getattr(d, name) == default, name


def test_cfg_ranges_are_the_start_up_ranges():
    """At each cfg bound the start-up check accepts; just beyond it, it refuses (so the
    server's clamping to the cfg range never hides a value start-up would refuse)."""
    for name, (kind, _default, lo, hi) in cfg_parameters().items():
        if kind == "str":
            continue
        step = 1 if kind == "int" else 1e-6 * max(1.0, abs(hi))
        for inside, outside in ((lo, lo - step), (hi, hi + step)):
            assert (
                getattr(
                    read_parameters(lambda k, dflt, n=name, v=inside: v if k == n else dflt), name
                )
                == inside
            )
            with pytest.raises(ParameterError, match=name):
                read_parameters(lambda k, dflt, n=name, v=outside: v if k == n else dflt)


def test_shipped_yaml_values_are_within_the_cfg_ranges():
    shipped = yaml.safe_load((REPO / "config" / "supervisor.yaml").read_text())
    for name, (kind, _default, lo, hi) in cfg_parameters().items():
        assert name in shipped, f"config/supervisor.yaml lacks {name}"
        if kind != "str":
            assert lo <= shipped[name] <= hi, name


def test_reconfigured_applies_changes_and_keeps_the_rest():
    d = defaults()
    new = reconfigured(d, {"reactive_margin": 0.2, "command_rate": 20.0, "tool_mass": 9.0}, 5)
    assert (new.reactive_margin, new.command_rate) == (0.2, 20.0)
    assert new.tool_mass == d.tool_mass  # not reconfigurable: ignored
    assert new.task_file == d.task_file


@pytest.mark.parametrize(
    "changes, name",
    [
        ({"self_probability": 0.1}, "self_probability"),  # below 1/K for five states
        ({"autonomy": "supervised"}, "autonomy"),
        ({"linear_confirmations": 2.5}, "linear_confirmations"),
        ({"wrench_timeout": float("nan")}, "wrench_timeout"),
    ],
)
def test_a_bad_change_is_refused_naming_the_parameter(changes, name):
    with pytest.raises(ParameterError, match=f"/supervisor/{name}"):
        reconfigured(defaults(), changes, 5, "/supervisor/")


def test_self_probability_at_one_over_k_is_accepted():
    assert reconfigured(defaults(), {"self_probability": 0.2}, 5).self_probability == 0.2


def test_filter_keeps_its_belief_when_its_transition_model_changes():
    f = HmmFilter(transition_matrix(3, 0.95))
    f.step([0.0, -5.0, -5.0])
    before = f.belief
    f.set_transition(transition_matrix(3, 0.5))
    assert np.allclose(f.belief, before)
    f.predict()  # the new A: most of the mass moves
    assert f.belief[0] < 0.6 < before[0]


def test_reactive_selector_keeps_its_state_when_the_hysteresis_changes():
    s = ReactiveSelector(3)
    assert s.select(np.array([0.1, 0.8, 0.1]), None, None, 0.0) == 1
    s.configure(margin=0.5, min_dwell=0.0)
    assert s.select(np.array([0.1, 0.3, 0.6]), None, None, 1.0) == 1  # 0.6 < 0.3 + 0.5
    assert s.select(np.array([0.0, 0.1, 0.9]), None, None, 2.0) == 2


def test_linear_selector_keeps_its_node_and_restarts_the_window_on_a_new_size():
    s = LinearSelector(3, window=0.0)
    assert s.select(None, [-5.0, 0.0, -5.0], [np.nan] * 3, 0.0) == 1
    s.configure(confirmations=1, window=0.1)
    assert s.select(None, [-5.0, -5.0, 0.0], [np.nan] * 3, 0.01) == 1  # window opens
    assert s.select(None, [-5.0, -5.0, 0.0], [np.nan] * 3, 0.11) == 2  # and closes
