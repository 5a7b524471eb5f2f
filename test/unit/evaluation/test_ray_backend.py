"""`evaluate --backend ray`: the driver's re-run-once-then-record rule, a local Ray cluster of
2 CPUs running tasks that crash or leave no record, and two short drawer episodes through the
real CLI, written under --out and not run again on resume.

Ray is a requirement of the venv (tools/requirements-venv.txt): without it these tests fail,
they are not skipped. The episode test needs the built workspace (tools/env.sh)."""

import json
import os
import pathlib
import shutil
import tempfile
import time

import pytest
import record_fakes

from online_behavior_selection.evaluation import backends, evaluate
from online_behavior_selection.evaluation.evaluate import pending_trials
from online_behavior_selection.evaluation.records import RECORD_VERSION, read_record, trial_path
from online_behavior_selection.evaluation.summary import summarize

REV = "0123abc"
KEY = ("drawer_opening", "reactive", "none", 1)


def fake_record(key, revision=REV, host="node-a"):
    return record_fakes.fake_record(
        *key,
        outcome={"success": True, "sim_duration_s": 3.0},
        host=host,
        source_revision=revision,
        log_dir="/tmp/obs_trial_gone/trials/x/logs_seed_00001",
    )


def result_of(record, **extra):
    return {"record": record, "bag": None, "logs": {}, "host": "node-a", "returncode": 0} | extra


@pytest.fixture
def ray_tmp(monkeypatch):
    """Ray's session files in a short directory of their own (its sockets' paths are limited
    to 107 characters), not in the shared /tmp/ray."""
    d = tempfile.mkdtemp(prefix="obs_ray_")
    monkeypatch.setenv("RAY_TMPDIR", d)
    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")
    yield d
    shutil.rmtree(d, ignore_errors=True)


def processes_naming(path, grace_s=10.0):
    """Command lines of live processes that contain `path`, after up to grace_s for them to go."""
    deadline = time.monotonic() + grace_s
    while True:
        found = []
        for proc in pathlib.Path("/proc").glob("[0-9]*"):
            try:
                cmdline = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            except OSError:  # gone meanwhile
                continue
            if str(path) in cmdline:
                found.append(cmdline[:200])
        if not found or time.monotonic() > deadline:
            return found
        time.sleep(0.5)


# --- the driver's rule, no Ray ------------------------------------------------------------


def test_a_good_record_is_written_with_its_logs_and_bag_record_last(tmp_path, monkeypatch):
    order = []
    for name in ("atomic_write_json", "atomic_write_bytes"):
        real = getattr(backends, name)
        monkeypatch.setattr(
            backends, name, lambda p, d, real=real: (order.append(pathlib.Path(p)), real(p, d))
        )
    w = backends.TrialWriter(tmp_path, REV)
    logs = {"roslaunch.log": b"started\n", "latest/supervisor.log": b"x", "../../escape": b"no"}
    state, rec = w.settle(KEY, result_of(fake_record(KEY), bag=b"BAG", logs=logs))
    path = trial_path(tmp_path, *KEY)
    assert state == "written" and read_record(path) == rec
    assert order[-1] == path  # the record after its logs and bag: on disk means complete
    assert path.with_suffix(".bag").read_bytes() == b"BAG"
    log_dir = backends.logs_dir(path, 1)
    assert rec["log_dir"] == str(log_dir)  # the node's temporary directory, replaced
    assert (log_dir / "roslaunch.log").read_bytes() == b"started\n"
    assert (log_dir / "latest" / "supervisor.log").read_bytes() == b"x"
    assert not (tmp_path / "escape").exists() and not (path.parent / "escape").exists()
    assert "earlier_attempts" not in rec


def test_a_lost_worker_is_run_again_once_then_recorded_as_error(tmp_path):
    w = backends.TrialWriter(tmp_path, REV)

    class WorkerCrashedError(Exception):  # stands for ray.exceptions.WorkerCrashedError
        pass

    assert w.settle(KEY, exc=WorkerCrashedError("The worker died\nunexpectedly")) == ("retry", None)
    assert read_record(trial_path(tmp_path, *KEY)) is None  # nothing written yet
    state, rec = w.settle(KEY, result_of(None, returncode=1, stderr="roslaunch: no master"))
    assert state == "written" and rec["status"] == "error" and rec["attempts"] == 2
    assert rec["error"] == (
        "attempt 1: WorkerCrashedError: The worker died; attempt 2: no record from the episode "
        "on node-a (exit code 1: roslaunch: no master)"
    )
    assert rec["source_revision"] == REV  # a resume does not read it as another tree's
    assert read_record(trial_path(tmp_path, *KEY)) == rec


def test_a_second_attempt_that_succeeds_keeps_the_first_failure(tmp_path):
    w = backends.TrialWriter(tmp_path, REV)
    assert w.settle(KEY, result_of(None, returncode=-9, stderr=""))[0] == "retry"
    state, rec = w.settle(KEY, result_of(fake_record(KEY)))
    assert state == "written" and rec["status"] == "finished"
    assert rec["earlier_attempts"] == [
        "no record from the episode on node-a (exit code -9: no output)"
    ]


def test_a_record_of_another_trial_is_a_failure(tmp_path):
    w = backends.TrialWriter(tmp_path, REV)
    other = fake_record(("drawer_opening", "reactive", "none", 2))
    assert w.settle(KEY, result_of(other)) == ("retry", None)
    assert "record of another trial" in w.reasons[KEY][0]


def test_a_node_at_another_revision_is_refused_unless_allowed(tmp_path):
    foreign = fake_record(KEY, revision="fedcba9", host="node-b")
    with pytest.raises(SystemExit, match="node node-b ran revision fedcba9, this tree is 0123abc"):
        backends.TrialWriter(tmp_path, REV).settle(KEY, result_of(foreign))
    assert read_record(trial_path(tmp_path, *KEY)) is None
    state, rec = backends.TrialWriter(tmp_path, REV, allow_mixed_revisions=True).settle(
        KEY, result_of(foreign)
    )
    assert state == "written" and rec["source_revision"] == "fedcba9"


def test_error_records_count_as_errors_and_are_not_run_again(tmp_path):
    """As the local backend's episode error records: a resumed run skips them."""
    w = backends.TrialWriter(tmp_path, REV)
    for _ in range(backends.MAX_ATTEMPTS):
        w.settle(KEY, exc=RuntimeError("node lost"))
    todo, done = pending_trials(tmp_path, ["drawer_opening"], ["reactive"], ["none"], 2, 1)
    assert (todo, done) == ([("drawer_opening", "reactive", "none", 2)], 1)
    from online_behavior_selection.evaluation.records import load_records

    (cell,) = summarize(load_records(tmp_path))
    assert (cell["trials"], cell["errors"]) == (0, 1)


def test_a_task_whose_episode_refuses_sends_back_its_error_line(tmp_path):
    """The task body on a node, without Ray: the episode CLI runs and refuses a missing
    scenario; no record, its exit code and one-line reason go back to the driver."""
    missing = tmp_path / "missing.yaml"
    result = backends.run_trial_in(
        tmp_path, ("drawer_opening", "reactive", str(missing), 1), 3.0, False
    )
    assert result["record"] is None and result["returncode"] == 2
    assert result["stderr"] == f"episode: error: --condition {missing}: no scenario file {missing}"
    assert result["logs"] == {} and result["bag"] is None


def test_a_dead_workers_trial_directory_is_removed_a_live_ones_kept(tmp_path):
    import subprocess

    dead = subprocess.Popen(["true"])
    dead.wait()
    gone = tmp_path / f"{backends.TRIAL_DIR_PREFIX}{dead.pid}_abc"
    mine = tmp_path / f"{backends.TRIAL_DIR_PREFIX}{os.getpid()}_abc"
    other = tmp_path / "obs_trial_123_abc"  # not this backend's
    for d in (gone, mine, other):
        (d / "trials").mkdir(parents=True)
    assert backends.remove_orphaned_trial_dirs(tmp_path) == [gone]
    assert not gone.exists() and mine.exists() and other.exists()


def test_cli_refusals_name_the_option(tmp_path):
    with pytest.raises(SystemExit, match="--address: only with --backend ray"):
        evaluate.main(["--out", str(tmp_path), "--address", "10.0.0.1:6379"])
    with pytest.raises(SystemExit, match="--cpus-per-trial 0.0: must be > 0"):
        evaluate.main(["--out", str(tmp_path), "--backend", "ray", "--cpus-per-trial", "0"])


# --- a local Ray cluster ---------------------------------------------------------------------


def test_ray_tasks_that_crash_or_leave_no_record(tmp_path, ray_tmp):
    """The node check, then real Ray failures: a worker killed mid-task (WorkerCrashedError)
    is run again and then written; one that always dies, and one whose episode never leaves a
    record, end as error records after two attempts each."""
    marks = tmp_path / "attempts"
    marks.mkdir()
    rev = REV

    def flaky(key, sim_timeout, bag):
        import os
        import pathlib

        task, method, condition, seed = key
        mark = pathlib.Path(marks) / f"seed_{seed}"
        attempt = len(list(mark.parent.glob(f"{mark.name}.*"))) + 1
        (mark.parent / f"{mark.name}.{attempt}").touch()
        if seed == 1 and attempt == 1 or seed == 2:
            os._exit(1)  # the worker process dies as if the node's OOM killer took it
        if seed == 3:
            return {"record": None, "host": "n", "returncode": 1, "stderr": "episode: error"}
        rec = {
            "record_version": RECORD_VERSION,
            "status": "finished",
            "task": task,
            "method": method,
            "condition": condition,
            "seed": seed,
            "source_revision": rev,
            "outcome": {"success": False, "sim_duration_s": 1.0},
        }
        return {"record": rec, "bag": None, "logs": {}, "host": "n", "returncode": 0}

    ray = backends.init_ray(None, num_cpus=2)
    written = {}
    try:
        # the node check before any trial: the package found there, at the driver's revision
        (node,) = backends.check_nodes(ray, None)
        assert node["cpus"] == 2 and node["host"]
        with pytest.raises(SystemExit, match=r"is at revision .*, this tree is not-this-tree"):
            backends.check_nodes(ray, "not-this-tree")
        keys = [("drawer_opening", "reactive", "none", s) for s in (1, 2, 3)]
        writer = backends.TrialWriter(tmp_path / "out", rev)
        backends.run_on_ray(
            ray, keys, writer, None, False, 1, lambda k, r: written.update({k: r}), trial=flaky
        )
    finally:
        ray.shutdown()
    assert sorted(written) == keys
    one, two, three = (written[k] for k in keys)
    assert one["status"] == "finished" and "WorkerCrashedError" in one["earlier_attempts"][0]
    assert two["status"] == "error" and two["error"].count("WorkerCrashedError") == 2
    assert three["status"] == "error" and "no record from the episode" in three["error"]
    assert three["error"].count("episode: error") == 2
    for k in keys:  # two attempts each, never more: Ray's own retries are off
        assert len(list(marks.glob(f"seed_{k[3]}.*"))) == 2
        assert read_record(trial_path(tmp_path / "out", *k)) == written[k]


def test_two_drawer_episodes_through_the_ray_backend_then_a_resume_runs_nothing(
    tmp_path, ray_tmp, monkeypatch, capsys
):
    out = tmp_path / "out"
    writes = []
    real_write = backends.atomic_write_json
    monkeypatch.setattr(
        backends,
        "atomic_write_json",
        lambda p, o: (writes.append(pathlib.Path(p)), real_write(p, o)),
    )
    # the nodes' temporary directories (Ray's workers inherit the environment): a graph
    # left running after its trial would name it in its __log argument
    node_tmp = pathlib.Path(ray_tmp) / "node"
    node_tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(node_tmp))
    argv = ["--backend", "ray", "--workers", "2", "--cpus-per-trial", "1", "--out", str(out)]
    argv += ["--task", "drawer_opening", "--method", "reactive", "--condition", "none"]
    argv += ["--trials", "2", "--seed", "1", "--sim-timeout", "3"]
    # others commit to a shared checkout while this runs; the refusal of another revision is
    # tested on the writer above
    argv += ["--allow-mixed-revisions"]
    started = time.monotonic()
    # trials that ran count as run whatever their outcome (the drawer does not open in 3 s)
    assert evaluate.main(argv) == 0
    wall = time.monotonic() - started
    paths = [trial_path(out, "drawer_opening", "reactive", "none", s) for s in (1, 2)]
    assert sorted(writes) == sorted(paths)  # the driver wrote both, atomically
    for seed, path in zip((1, 2), paths, strict=True):
        rec = read_record(path)
        assert rec is not None and rec["status"] == "finished", rec
        assert (rec["task"], rec["method"], rec["condition"], rec["seed"]) == (
            "drawer_opening",
            "reactive",
            "none",
            seed,
        )
        # ran to its timeout: the monitor notices the end on its 50 ms wall-clock poll while
        # the simulation goes on, so the record may run a few tenths past it on a loaded machine
        assert 3.0 <= rec["outcome"]["sim_duration_s"] < 3.6
        assert rec["source_revision"] and rec["host"]  # what the node reported
        assert (pathlib.Path(rec["log_dir"]) / "roslaunch.log").is_file()
    assert not list(out.rglob("*.tmp"))  # no half-written file left
    assert processes_naming(node_tmp) == [], "a trial's ROS graph outlived it"
    assert not list(node_tmp.iterdir())  # the trials' directories removed on their nodes
    meta = json.loads((out / "summary.json").read_text())["meta"]
    assert meta["backend"]["name"] == "ray" and len(meta["backend"]["nodes"]) == 1
    with capsys.disabled():  # shown with pytest -s
        print(f"\ntwo drawer trials through a local 2-CPU Ray cluster: {wall:.1f} s wall")

    mtimes = [os.stat(p).st_mtime_ns for p in paths]

    def no_cluster(*_args):
        raise AssertionError("a finished run started a Ray cluster")

    monkeypatch.setattr(backends, "init_ray", no_cluster)
    capsys.readouterr()
    evaluate.main(argv)
    assert "2 trials already finished" in capsys.readouterr().out
    assert [os.stat(p).st_mtime_ns for p in paths] == mtimes
