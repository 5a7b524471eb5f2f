"""The simulator's requests to the fault injector: every process fault of the shipped fault
scenarios survives the round trip, and the injector refuses what is not a process fault."""

import pathlib

import pytest

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.simulation.scenario import (
    PROCESS_FAULTS,
    fault_request,
    load_scenario,
    parse_fault_request,
)

FAULTS = pathlib.Path(__file__).resolve().parents[3] / "config" / "scenarios" / "faults"


def test_each_shipped_process_fault_round_trips():
    seen = set()
    for path in sorted(FAULTS.glob("*.yaml")):
        for event in load_scenario(path)["events"]:
            action = event["action"]
            if action["type"] in PROCESS_FAULTS:
                assert parse_fault_request(fault_request(action), "test") == action
                seen.add(action["type"])
    assert seen == set(PROCESS_FAULTS)


def test_a_request_typed_as_the_scenario_file_writes_it():
    text = "{unload_nodelet: {manager: /nodelet_manager, nodelet: /controller}}"
    assert parse_fault_request(text, "test") == {
        "type": "unload_nodelet",
        "manager": "/nodelet_manager",
        "nodelet": "/controller",
    }


@pytest.mark.parametrize(
    "text, names",
    [
        # the simulator's own faults are not the injector's
        ("{silence_topic: {topic: fts, duration: 0.5}}", "'silence_topic'"),
        ("{kill_node: {node: supervisor}}", "'supervisor'"),  # not an absolute name
        ("{kill_node: {node: /a, signal: 9}}", "kill_node.signal"),
        ("{kill_node: {node: /a}, unload_nodelet: {}}", "one action"),
        ("kill_node", "one action"),
        ("{kill_node: [", "not valid YAML"),
    ],
)
def test_refused_requests_name_the_problem(text, names):
    with pytest.raises(ConfigError, match="^/fault_injector/inject: ") as error:
        parse_fault_request(text, "/fault_injector/inject")
    assert names in str(error.value)
