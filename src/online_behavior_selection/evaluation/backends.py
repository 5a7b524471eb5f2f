"""`evaluate --backend ray`: the grid's trials as Ray tasks on a cluster.

Each task runs the episode CLI as a subprocess on the node that runs it (its own ROS master on a
free port, its output in a temporary directory there) and sends the record, the logs and the bag
back; the driver writes them under --out as the local backend's episodes do, record last, so a
record on disk means its trial is complete and resuming skips it. Every node must have the
package set up by tools/setup.sh at the same path and revision as the driver: checked once per
node at start and again on every record.
"""

from __future__ import annotations

import datetime
import os
import pathlib
import platform
import shutil
import signal
import socket
import subprocess
import sys
import tempfile

from ..common.atomic_write import atomic_write_bytes
from .episode import PACKAGE_ROOT, source_revision
from .records import (
    RECORD_VERSION,
    atomic_write_json,
    condition_label,
    read_record,
    record_revision,
    trial_path,
)

# A trial whose worker or node is lost, or whose episode leaves no record, is re-run once; after
# the second failure an error record with both reasons is written.
MAX_ATTEMPTS = 2
LOG_FILE_CAP = 16 << 20  # bytes of one log file sent back; a runaway log keeps its tail
NODE_CHECK_TIMEOUT_S = 120.0


def episode_command(task, method, condition, seed, out, sim_timeout, bag) -> list:
    cmd = [
        sys.executable,
        "-m",
        "online_behavior_selection.evaluation.episode",
        f"--task={task}",
        f"--method={method}",
        f"--condition={condition}",
        f"--seed={seed}",
        f"--out={out}",
    ]
    if sim_timeout:
        cmd.append(f"--sim-timeout={sim_timeout}")
    if bag:
        cmd.append("--bag")
    return cmd


def logs_dir(record_path, seed) -> pathlib.Path:
    """Where episode.py puts a trial's ROS logs: beside its record."""
    return pathlib.Path(record_path).parent / f"logs_seed_{int(seed):05d}"


def _one_line(text, limit=300) -> str:
    lines = [s.strip() for s in str(text).strip().splitlines() if s.strip()]
    line = lines[0] if lines else ""
    return line if len(line) <= limit else line[: limit - 3] + "..."


def _read_logs(directory: pathlib.Path) -> dict:
    files = {}
    if directory.is_dir():
        for p in sorted(directory.rglob("*")):
            if p.is_file():
                with open(p, "rb") as f:
                    size = f.seek(0, os.SEEK_END)
                    f.seek(max(0, size - LOG_FILE_CAP))
                    files[str(p.relative_to(directory))] = f.read()
    return files


def run_trial_in(workdir, key, sim_timeout, bag) -> dict:
    """Run one trial's episode process with its output in `workdir`; what the driver writes.

    {"record": dict or None, "bag": bytes or None, "logs": {relative path: bytes},
     "host": this node, "returncode", "stderr": the episode's last stderr line}"""
    task, method, condition, seed = key
    cmd = episode_command(task, method, condition, seed, workdir, sim_timeout, bag)
    if shutil.which("setpriv"):
        # the episode (and through its SIGTERM handler the graph) stops when this worker dies
        cmd = ["setpriv", "--pdeathsig", "SIGTERM", "--", *cmd]
    # A Ray worker blocks SIGINT, and a child inherits the mask across exec: roslaunch would
    # ignore the episode's SIGINT, be killed after its grace time and leave its nodes running.
    blocked = signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    try:
        proc = subprocess.Popen(
            cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, cwd=workdir
        )
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)
    _, err = proc.communicate()
    path = trial_path(workdir, task, method, condition, seed)
    record = read_record(path)
    stderr = [s for s in err.strip().splitlines() if s.strip()]
    result = {
        "record": record,
        "bag": None,
        "logs": _read_logs(logs_dir(path, seed)),
        "host": platform.node(),
        "returncode": proc.returncode,
        "stderr": stderr[-1].strip() if stderr else "",
    }
    if record is not None and bag and path.with_suffix(".bag").is_file():
        result["bag"] = path.with_suffix(".bag").read_bytes()
    return result


TRIAL_DIR_PREFIX = "obs_ray_trial_"  # + the worker's pid + "_": whose directory it is


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's process
        return True
    return True


def remove_orphaned_trial_dirs(base) -> list:
    """Remove the trial directories of workers that died (killed: no cleanup ran; a bag can be
    hundreds of MB); returns them."""
    removed = []
    for d in pathlib.Path(base).glob(f"{TRIAL_DIR_PREFIX}*_*"):
        pid = d.name[len(TRIAL_DIR_PREFIX) :].split("_", 1)[0]
        if d.is_dir() and pid.isdigit() and not _pid_alive(int(pid)):
            shutil.rmtree(d, ignore_errors=True)
            removed.append(d)
    return removed


def ray_trial(key, sim_timeout, bag) -> dict:
    """The Ray task: one trial in a temporary directory of the node that runs it."""
    remove_orphaned_trial_dirs(tempfile.gettempdir())
    prefix = f"{TRIAL_DIR_PREFIX}{os.getpid()}_"
    with tempfile.TemporaryDirectory(prefix=prefix) as tmp:
        return run_trial_in(pathlib.Path(tmp), key, sim_timeout, bag)


def node_setup() -> dict:
    """What a node's package is: checked against the driver's before any trial runs there."""
    return {
        "host": platform.node(),
        "package_root": str(PACKAGE_ROOT),
        "source_revision": source_revision(),
    }


def error_record(key, reasons, revision, host=None) -> dict:
    """The record of a trial that could not be run: summary counts it under errors and a resumed
    run skips it, as it does an episode's own error record (delete the file to run it again)."""
    task, method, condition, seed = key
    return {
        "record_version": RECORD_VERSION,
        "status": "error",
        "task": task,
        "method": method,
        "condition": condition_label(condition),
        "seed": int(seed),
        "host": host,
        "source_revision": revision,
        "finished": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "attempts": len(reasons),
        "error": "; ".join(f"attempt {i + 1}: {r}" for i, r in enumerate(reasons)),
    }


def _safe_relative(name: str) -> bool:
    p = pathlib.PurePosixPath(name)
    return not p.is_absolute() and ".." not in p.parts and bool(p.parts)


class MixedRevisions(SystemExit):
    pass


class TrialWriter:
    """The driver's side of the ray backend: decides re-run or write per finished task.

    Pure: no Ray here; `settle` takes what a task returned (or the exception getting it raised)
    and says whether to submit the trial again."""

    def __init__(self, out, revision, allow_mixed_revisions=False):
        self.out = pathlib.Path(out)
        self.revision = revision
        self.allow_mixed = allow_mixed_revisions
        self.reasons = {}  # key -> [why each failed attempt failed]

    def failure(self, key, result, exc) -> str | None:
        """Why this attempt produced nothing to keep, or None when its record is usable."""
        if exc is not None:
            return f"{exc.__class__.__name__}: {_one_line(exc)}"
        rec = result.get("record")
        if rec is None:
            why = result.get("stderr") or "no output"
            return (
                f"no record from the episode on {result.get('host')} "
                f"(exit code {result.get('returncode')}: {why})"
            )
        task, method, condition, seed = key
        got = (rec.get("task"), rec.get("method"), rec.get("condition"), rec.get("seed"))
        if got != (task, method, condition_label(condition), int(seed)):
            return f"record of another trial {got}"
        return None

    def settle(self, key, result=None, exc=None):
        """("retry", None) or ("written", record) for one finished attempt of trial `key`."""
        why = self.failure(key, result, exc)
        if why is not None:
            reasons = self.reasons.setdefault(key, [])
            reasons.append(why)
            if len(reasons) < MAX_ATTEMPTS:
                return "retry", None
            host = result.get("host") if result else None
            rec = error_record(key, reasons, self.revision, host)
            atomic_write_json(trial_path(self.out, *key), rec)
            return "written", rec
        rec = dict(result["record"])
        self._check_revision(rec)
        path = trial_path(self.out, *key)
        self._write_logs(logs_dir(path, key[3]), result.get("logs") or {})
        rec["log_dir"] = str(logs_dir(path, key[3]))  # the node's temporary directory is gone
        if result.get("bag") is not None:
            atomic_write_bytes(path.with_suffix(".bag"), result["bag"])
        if len(self.reasons.get(key, ())) > 0:
            rec["earlier_attempts"] = list(self.reasons[key])
        atomic_write_json(path, rec)  # last: a record on disk means the trial is complete
        return "written", rec

    def _check_revision(self, rec):
        rev = record_revision(rec)
        if self.revision is not None and rev != self.revision and not self.allow_mixed:
            raise MixedRevisions(
                f"evaluate: error: --backend ray: node {rec.get('host')} ran revision {rev}, "
                f"this tree is {self.revision}; set every node up at this revision, or pass "
                "--allow-mixed-revisions"
            )

    @staticmethod
    def _write_logs(directory: pathlib.Path, files: dict):
        if directory.exists():
            shutil.rmtree(directory)
        for name, data in files.items():
            if _safe_relative(name):
                atomic_write_bytes(directory / name, data)


def check_nodes(ray, revision, allow_mixed_revisions=False) -> list:
    """Refuse (SystemExit, one line naming the node) a cluster node whose package is elsewhere,
    cannot be imported, or is another revision; returns [{host, cpus}] of the alive nodes."""
    from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

    probe = ray.remote(num_cpus=0, max_retries=0)(node_setup)
    nodes = [n for n in ray.nodes() if n.get("Alive")]
    refs = [
        probe.options(
            scheduling_strategy=NodeAffinitySchedulingStrategy(node_id=n["NodeID"], soft=False)
        ).remote()
        for n in nodes
    ]
    found = []
    for n, ref in zip(nodes, refs, strict=True):
        where = f"node {n.get('NodeManagerAddress')}"
        try:
            got = ray.get(ref, timeout=NODE_CHECK_TIMEOUT_S)
        except Exception as exc:  # import failure on the node, timeout, node lost
            raise SystemExit(
                f"evaluate: error: --backend ray: {where} cannot run the package "
                f"({exc.__class__.__name__}: {_one_line(exc)}); run tools/setup.sh there and "
                "start ray from a shell that sourced tools/env.sh"
            ) from None
        if got["package_root"] != str(PACKAGE_ROOT):
            raise SystemExit(
                f"evaluate: error: --backend ray: {where} ({got['host']}) has the package at "
                f"{got['package_root']}, the driver at {PACKAGE_ROOT}; every node needs it at the "
                "same path"
            )
        rev = got["source_revision"] or "unknown"
        if revision is not None and rev != revision and not allow_mixed_revisions:
            raise SystemExit(
                f"evaluate: error: --backend ray: {where} ({got['host']}) is at revision {rev}, "
                f"this tree is {revision}; set every node up at this revision, or pass "
                "--allow-mixed-revisions"
            )
        found.append({"host": got["host"], "cpus": n.get("Resources", {}).get("CPU")})
    return found


def _check_reachable(address, timeout_s=10.0):
    """A HOST:PORT head that does not accept connections is refused in one line: ray.init
    would retry for minutes (other forms, e.g. "auto" or ray://, are left to Ray)."""
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit() or "/" in host:
        return
    try:
        socket.create_connection((host, int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise SystemExit(
            f"evaluate: error: --address {address}: no Ray head there ({exc.strerror or exc})"
        ) from None


def init_ray(address=None, num_cpus=None):
    """Connect to the cluster at `address`, or start a private local one (loopback only)."""
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if address is None or address.rsplit(":", 1)[0] in ("127.0.0.1", "localhost"):
        # Ray's single-machine mode (read when ray is imported): the local cluster's servers on
        # 127.0.0.1, and a loopback address is not replaced by this machine's network address
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    try:
        import ray
    except ImportError as exc:
        raise SystemExit(
            f"evaluate: error: --backend ray: cannot import ray ({exc}); tools/setup.sh "
            "installs it into the venv"
        ) from None
    if address is not None:
        _check_reachable(address)
    try:
        if address is None:
            # "local": a new cluster even if one started by `ray start` runs on this machine
            ray.init(
                address="local", num_cpus=num_cpus, include_dashboard=False, log_to_driver=False
            )
        else:
            ray.init(address=address, log_to_driver=False)
    except Exception as exc:  # Ray's start-up and connection errors have no common base
        what = f"--address {address}: cannot join" if address else "--backend ray: cannot start"
        raise SystemExit(
            f"evaluate: error: {what} the Ray cluster ({exc.__class__.__name__}: {_one_line(exc)})"
        ) from None
    return ray


def run_on_ray(
    ray, todo, writer: TrialWriter, sim_timeout, bag, cpus_per_trial, on_written, trial=ray_trial
):
    """Run every trial in `todo` as a Ray task `trial(key, sim_timeout, bag)` until each is
    written; `on_written(key, record)` after each. Ray's own retries are off (the writer counts
    attempts); tasks still out when this stops early (refusal, Ctrl-C) are cancelled."""
    task_fn = ray.remote(max_retries=0, retry_exceptions=False)(trial)
    task_fn = task_fn.options(num_cpus=cpus_per_trial)
    running = {}

    def submit(key):
        running[task_fn.remote(key, sim_timeout, bag)] = key

    for key in todo:
        submit(key)
    try:
        while running:
            ready, _ = ray.wait(list(running), num_returns=1)
            for ref in ready:
                key = running.pop(ref)
                try:
                    result, exc = ray.get(ref), None
                except ray.exceptions.RayError as e:  # worker crashed, node died, cancelled
                    result, exc = None, e
                state, rec = writer.settle(key, result, exc)
                if state == "retry":
                    submit(key)
                else:
                    on_written(key, rec)
    finally:
        for ref in running:
            ray.cancel(ref, force=True)
