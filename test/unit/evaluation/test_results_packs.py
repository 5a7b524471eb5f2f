"""Trial-record packs (evaluation/records.py) and the committed runs in results/: every run
folder's records are one pack from which the summary code regenerates its committed summary
byte for byte, and results/README.md indexes exactly the folders there are."""

import json
import pathlib
import re
import subprocess
import tarfile

import pytest
import yaml
from record_fakes import fake_record

from online_behavior_selection.evaluation import evaluate, reliability
from online_behavior_selection.evaluation.records import (
    TRIALS_PACK,
    atomic_write_json,
    load_pack,
    load_records,
    pack_trials,
    trial_path,
)
from online_behavior_selection.evaluation.summary import summarize, summary_texts

ROOT = pathlib.Path(__file__).resolve().parents[3]
RESULTS = ROOT / "results"


def record(task, method, condition, seed, **extra):
    outcome = {"success": seed % 2 == 0, "sim_duration_s": 10.0 + seed}
    return fake_record(task, method, condition, seed, outcome, **extra)


def write_run(out):
    for task, method, condition in [
        ("drawer_opening", "reactive", "none"),
        ("drawer_opening", "reactive", "ft_silent"),
        ("drawer_opening", "linear", "strong"),
    ]:
        for seed in (1, 2, 10):
            atomic_write_json(
                trial_path(out, task, method, condition, seed),
                record(task, method, condition, seed),
            )


def test_pack_round_trip_is_byte_reproducible_and_leaves_other_files_out(tmp_path):
    write_run(tmp_path)
    bag = tmp_path / "trials" / "drawer_opening" / "reactive" / "none" / "seed_00001.bag"
    bag.write_bytes(b"not a record")
    count, left_out = pack_trials(tmp_path)
    assert count == 9 and left_out == [bag]
    pack = tmp_path / TRIALS_PACK
    first = pack.read_bytes()
    with tarfile.open(pack, "r:xz") as tar:
        members = tar.getmembers()
    assert all(m.mtime == 0 and m.uid == 0 and m.mode == 0o644 for m in members)
    assert not any(m.name.endswith(".bag") for m in members)
    from_trials = load_records(tmp_path)
    assert load_pack(pack) == from_trials and len(from_trials) == 9
    pack_trials(tmp_path)
    assert pack.read_bytes() == first  # same records, same bytes


def test_load_records_prefers_trials_and_falls_back_to_the_pack(tmp_path):
    write_run(tmp_path)
    pack_trials(tmp_path)
    everything = load_records(tmp_path)
    trial_path(tmp_path, "drawer_opening", "linear", "strong", 10).unlink()
    assert len(load_records(tmp_path)) == 8  # trials/ exists: the pack is not read
    for p in sorted((tmp_path / "trials").rglob("*"), reverse=True):
        p.unlink() if p.is_file() else p.rmdir()
    (tmp_path / "trials").rmdir()
    assert load_records(tmp_path) == everything


def test_pack_refuses_a_file_that_is_not_a_record(tmp_path):
    write_run(tmp_path)
    bad = trial_path(tmp_path, "drawer_opening", "reactive", "none", 3)
    bad.write_text('{"record_version": 1, "status": "fini')  # a truncated write
    with pytest.raises(ValueError, match="seed_00003.json: not a finished or errored record"):
        pack_trials(tmp_path)
    assert not (tmp_path / TRIALS_PACK).exists()


def test_a_damaged_pack_is_named_in_one_line(tmp_path):
    (tmp_path / TRIALS_PACK).write_bytes(b"\xfd7zXZ\x00 truncated")
    with pytest.raises(ValueError, match=r"trials\.tar\.xz: not a readable trials pack"):
        load_records(tmp_path)


def test_a_run_packed_without_trials_is_not_resumed_over(tmp_path, capsys):
    write_run(tmp_path)
    pack_trials(tmp_path)
    for p in sorted((tmp_path / "trials").rglob("*"), reverse=True):
        p.unlink() if p.is_file() else p.rmdir()
    (tmp_path / "trials").rmdir()
    with pytest.raises(SystemExit, match="records are packed in trials.tar.xz; unpack"):
        evaluate.main(["--task", "drawer_opening", "--method", "reactive", "--condition", "none",
                       "--trials", "1", "--out", str(tmp_path)])  # fmt: skip
    assert reliability.main(["--faults", "none", "--trials", "1", "--out", str(tmp_path)]) == 2
    assert "records are packed in trials.tar.xz" in capsys.readouterr().err
    assert not (tmp_path / "trials").exists()


def committed_runs():
    return sorted(p for p in RESULTS.iterdir() if p.is_dir())


def test_results_holds_indexed_packed_runs_only():
    runs = committed_runs()
    assert len(runs) >= 3
    index = (RESULTS / "README.md").read_text()
    linked = set(re.findall(r"\]\(([^)/]+)/(?:README\.md)?\)", index))
    assert linked == {p.name for p in runs}, "results/README.md must link every run folder"
    for run in runs:
        assert (run / TRIALS_PACK).is_file(), f"{run.name}: no {TRIALS_PACK}"
        assert not (run / "trials").exists(), f"{run.name}: records both packed and unpacked"
        text = (run / "README.md").read_text()
        assert "robot.stream_servo:" in text, f"{run.name}/README.md: no servo model"


def tree_controller_params(revision):
    """config/controller.yaml of the tree that ran the episodes: its timeouts are the table's
    requirement, whatever the file says now."""
    shown = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{revision}:config/controller.yaml"],
        capture_output=True,
        text=True,
    )
    if shown.returncode != 0:
        pytest.fail(f"git show {revision}:config/controller.yaml: {shown.stderr.strip()}")
    return yaml.safe_load(shown.stdout)


@pytest.mark.parametrize("run", committed_runs(), ids=lambda p: p.name)
def test_committed_summary_regenerates_byte_identically_from_the_pack(run):
    records = load_records(run)
    assert records, f"{run.name}: no records"
    if (run / "summary.json").is_file():
        meta = json.loads((run / "summary.json").read_text())["meta"]
        texts = summary_texts(summarize(records), meta)
    else:
        (revision,) = {r["source_revision"] for r in records}
        rows = reliability.report_rows(records, tree_controller_params(revision))
        texts = reliability.report_texts(rows)
    for name, text in texts.items():
        assert text == (run / name).read_text(), f"{run.name}/{name} differs from its pack's"
