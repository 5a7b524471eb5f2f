"""`bag_analysis`: one CLI over the episode-bag analyses, run here on the committed test bags."""

import pathlib
import re

import pytest

from online_behavior_selection.evaluation.bag_analysis import cli

DATA = pathlib.Path(__file__).resolve().parents[2] / "data"
BALLS = DATA / "balls_none.bag"  # a grasping episode's inputs: no supervisor topics


def test_every_subcommand_is_a_module_with_arguments_and_a_run():
    for name in cli.SUBCOMMANDS:
        module = cli._module(name)
        assert callable(module.add_arguments) and callable(module.run), name
        assert module.__doc__.strip().splitlines()[0].endswith("."), name  # the help line


def test_ball_detections_prints_rows_in_the_tool_frame(capsys):
    assert cli.main(["ball-detections", str(BALLS), "--every", "1", "--to", "5"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("t_s  detected_in_tool")
    times = [float(line.split()[0]) for line in lines[1:]]
    assert len(times) >= 4 and times == sorted(times) and times[-1] <= 5.0
    assert all(b - a >= 1.0 for a, b in zip(times, times[1:], strict=False))
    # the detected balls lie in front of the camera, below the tool: z tool of 0.3..1 m
    first = re.findall(r"\[([-+.\d]+) ([-+.\d]+) ([-+.\d]+)\]", lines[1].split("|")[0])
    assert first and all(0.3 < float(z) < 1.0 for _, _, z in first)


def test_jacobian_conditioning_prints_the_singular_values(capsys):
    assert cli.main(["jacobian-conditioning", str(BALLS), "--step", "2", "--to", "5"]) == 0
    rows = capsys.readouterr().out.splitlines()[1:]
    assert len(rows) == 3  # a row per 2 s of joint-state stamps: about 0, 2 and 4 s
    for row in rows:
        lam = float(row.split()[-1])
        assert 0.0 < lam < 1.0


def test_a_bag_without_the_topics_is_refused_naming_it(capsys):
    assert cli.main(["wrench-map", str(BALLS)]) == 1
    err = capsys.readouterr().err
    assert err.startswith("bag_analysis: error: ") and str(BALLS) in err
    assert "/supervisor/wrench" in err and len(err.strip().splitlines()) == 1
    assert cli.main(["tool-speed", str(BALLS)]) == 1
    assert "no topic /wam/jnt_vel_cmd" in capsys.readouterr().err


def test_an_unknown_subcommand_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["bag-forensics", str(BALLS)])
    assert exit_.value.code == 2
    assert "invalid choice" in capsys.readouterr().err
