"""Configuration errors, one test per class: every node refuses to start with one line
naming the file or parameter, the key and the value.

Inventory (the loaders' own tests cover the variants of each class; these start the real
nodes against a private master and read what they print):
  task file          test/unit/supervisor/test_task_spec.py::test_refuses    + supervisor node here
  scenario file      test/unit/simulation/test_sim_scenario.py               + wam_sim here
  world (sim) file   test/unit/simulation/test_sim_params.py                 + wam_sim here
  simulator params   (wam_sim ~lockstep_timeout etc.)                         wam_sim here
  vision model file  test/unit/vision/test_vision_classifier.py              + supervisor here
  supervisor params  test/unit/supervisor/test_core.py                       + supervisor here
  controller params  test/unit/cpp/test_safety_switching.cpp (Params.*)      + controller_node here
  safety envelope    test/unit/test_safety_envelope.py                       + safety_monitor here
"""

import os
import pathlib
import shutil
import subprocess
import sys
import time

import pytest
import yaml

from online_behavior_selection.private_master import start_master

ROOT = pathlib.Path(__file__).resolve().parents[2]
URDF = ROOT / "urdf" / "wam7_softhand.urdf"

pytestmark = pytest.mark.skipif(shutil.which("rosmaster") is None, reason="needs ROS (env.sh)")


@pytest.fixture(scope="module")
def master():
    import rosgraph

    proc, env = start_master()
    try:
        # nodes that read the robot description get the shipped one (the master may take a
        # moment to come up on a loaded machine)
        deadline = time.monotonic() + 60.0
        while True:
            try:
                rosgraph.Master("/test_config_errors", env["ROS_MASTER_URI"]).setParam(
                    "/robot_description", URDF.read_text()
                )
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        yield env
    finally:
        proc.terminate()
        proc.wait(10)


def _python_node(module):
    return [sys.executable, "-c", f"from {module} import main; main()"]


def refuses(env, cmd, *must_contain):
    """Run a node expected to refuse; return the single output line naming the problem."""
    run = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode != 0, f"{cmd} started although configured wrongly:\n{run.stdout}"
    lines = [
        line
        for line in (run.stdout + run.stderr).splitlines()
        if all(s in line for s in must_contain)
    ]
    assert len(lines) == 1, (
        f"expected one line with {must_contain}, got:\n{run.stdout}\n{run.stderr}"
    )
    print(lines[0])  # shown with pytest -s
    return lines[0]


def test_supervisor_parameter(master):
    refuses(
        master,
        _python_node("online_behavior_selection.supervisor.node")
        + ["__name:=supervisor", "_wrench_timeout:=-1.0"],
        "/supervisor/wrench_timeout",
        "-1.0",
    )


def test_task_file(master, tmp_path):
    task = yaml.safe_load((ROOT / "config" / "tasks" / "drawer_opening.yaml").read_text())
    task["initial_state"] = "sometimes"
    path = tmp_path / "bad_task.yaml"
    path.write_text(yaml.safe_dump(task))
    refuses(
        master,
        _python_node("online_behavior_selection.supervisor.node")
        + ["__name:=supervisor_task", f"_task:={path}"],  # own name: own private params
        str(path),
        "sometimes",
    )


def test_vision_model_file(master, tmp_path):
    model = tmp_path / "garbage.pkl"
    model.write_bytes(b"this is not a vision model")
    refuses(
        master,
        _python_node("online_behavior_selection.supervisor.node")
        + ["__name:=supervisor_model", f"_vision_model:={model}"],
        str(model),
    )


def test_scenario_file(master, tmp_path):
    path = tmp_path / "bad_scenario.yaml"
    path.write_text("task: any\nevents:\n  - when: {time: 1.0}\n    do: {kill_node: {node: x}}\n")
    refuses(
        master,
        _python_node("online_behavior_selection.simulation.node")
        + ["__name:=wam_sim", f"_scenario:={path}"],
        str(path),
        "'x'",
    )


def test_world_file(master, tmp_path):
    world = yaml.safe_load((ROOT / "config" / "sim" / "world.yaml").read_text())
    section = next(k for k, v in world.items() if isinstance(v, dict))
    key = next(iter(world[section]))
    world[section][key] = "wobbly"
    path = tmp_path / "bad_world.yaml"
    path.write_text(yaml.safe_dump(world))
    refuses(
        master,
        _python_node("online_behavior_selection.simulation.node")
        + ["__name:=wam_sim_world", f"_world_file:={path}"],
        str(path),
        "wobbly",
    )


@pytest.mark.parametrize(
    "node_name, assignment, must_contain",
    [
        ("controller", "_rate:=-5", ["/controller/rate", "-5"]),
        (
            "controller_box",
            "_workspace/max:=[1.0, 2.0]",
            ["/controller_box/workspace/max", "must be a list of 3 numbers"],
        ),
        # A relative name never equals the detector's resolved name on its acks: every
        # lockstep frame would wait out detection_wait_timeout instead of starting.
        (
            "controller_detector",
            "_lockstep_detections_from:=ball_detector",
            ["/controller_detector/lockstep_detections_from", "= ball_detector"],
        ),
    ],
)
def test_controller_parameter(master, node_name, assignment, must_contain):
    cmd = [shutil.which("rosrun"), "online_behavior_selection", "controller_node"]
    refuses(master, cmd + [f"__name:={node_name}", assignment], *must_contain)


def test_safety_envelope_file(master, tmp_path):
    envelope = yaml.safe_load((ROOT / "config" / "safety.yaml").read_text())
    envelope["max_contact_force"] = -3.0
    path = tmp_path / "bad_safety.yaml"
    path.write_text(yaml.safe_dump(envelope))
    refuses(
        master,
        _python_node("online_behavior_selection.safety.node")
        + ["__name:=safety_monitor", f"_config:={path}"],
        str(path),
        "max_contact_force",
        "-3.0",
    )


def test_the_helper_fails_when_a_node_starts(master):
    # The check itself can fail: a node that exits 0 is not "refusing".
    with pytest.raises(AssertionError, match="started although"):
        refuses(master, [sys.executable, "-c", "print('fine')"], "fine")


def test_simulator_parameter(master):
    line = refuses(
        master,
        _python_node("online_behavior_selection.simulation.node")
        + ["__name:=wam_sim_param", "_lockstep_timeout:=soon"],
        "~lockstep_timeout",
        "'soon'",
    )
    assert "must be a number" in line


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q"] + os.sys.argv[1:]))
