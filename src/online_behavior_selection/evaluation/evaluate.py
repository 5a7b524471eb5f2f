"""`evaluate`: the paper's experiment over tasks x methods x conditions, resumable.

Each trial runs as its own process with its own ROS master (episode.py); W workers run trials
in parallel, or (--backend ray) Ray tasks run them on the nodes of a cluster (backends.py).
Finished trials are files, so an interrupted run resumes where it stopped and never repeats a
finished trial. At the end: summary.json, summary.md and the figures.
"""

from __future__ import annotations

import argparse
import datetime
import itertools
import json
import math
import os
import pathlib
import platform
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

from . import backends
from .episode import scenario_file, source_revision
from .records import (
    TRIALS_PACK,
    load_records,
    packed_only,
    read_record,
    record_revision,
    trial_path,
)
from .summary import markdown_table, write_summary

TASKS = ("drawer_opening", "ball_grasping")
METHODS = ("reactive", "linear")
CONDITIONS = ("none", "light", "strong")


def _split(value, allowed, name):
    items = [v.strip() for v in value.split(",") if v.strip()]
    for v in items:
        if allowed is not None and v not in allowed:
            raise SystemExit(f"evaluate: error: --{name} {v!r}: choose from {', '.join(allowed)}")
    return items


def run_trial(task, method, condition, seed, out, sim_timeout, bag):
    cmd = backends.episode_command(task, method, condition, seed, out, sim_timeout, bag)
    r = subprocess.run(cmd, capture_output=True, text=True)
    return read_record(trial_path(out, task, method, condition, seed)), r


def pending_trials(out, tasks, methods, conditions, trials, first_seed):
    """([(task, method, condition, seed)] still to run, number already finished in out).

    Seed-major order: an interrupted run has about as many trials in every cell."""
    todo, done = [], 0
    for i in range(trials):
        for task, method, cond in itertools.product(tasks, methods, conditions):
            seed = first_seed + i
            if read_record(trial_path(out, task, method, cond, seed)) is not None:
                done += 1
            else:
                todo.append((task, method, cond, seed))
    return todo, done


def other_revisions(records, current) -> dict:
    """{revision: records} of finished records another tree wrote; empty when this tree's
    revision is unknown."""
    if current is None:
        return {}
    other = {}
    for r in records:
        rev = record_revision(r)
        if rev != current:
            other[rev] = other.get(rev, 0) + 1
    return other


def _start_ray(a, todo, current):
    """(ray, [{host, cpus}] of its nodes, checked) for --backend ray, or (None, None) when there
    is nothing left to run (no cluster is started for a finished run)."""
    if a.backend != "ray" or not todo:
        return None, None
    num_cpus = None
    if a.address is None:
        num_cpus = math.ceil(a.workers * a.cpus_per_trial) if a.workers else os.cpu_count()
    ray = backends.init_ray(a.address, num_cpus)
    try:
        return ray, backends.check_nodes(ray, current, a.allow_mixed_revisions)
    except BaseException:
        ray.shutdown()
        raise


def _run(a, todo, out, current, ray):
    """Run the trials still to do (on the Ray cluster `ray`, or here); the number that failed."""
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - Debian's python3-tqdm is a dependency
        tqdm = None
    bar = tqdm(total=len(todo), unit="trial", dynamic_ncols=True) if tqdm else None
    failures = 0

    def settled(key, rec, why=None):
        nonlocal failures
        if rec is None or rec["status"] != "finished":
            failures += 1
            task, method, cond, seed = key
            why = rec.get("error") if rec else why
            (bar.write if bar else print)(f"trial {task}/{method}/{cond}/seed {seed} failed: {why}")
        if bar:
            bar.update(1)

    if ray is not None:
        writer = backends.TrialWriter(out, current, a.allow_mixed_revisions)
        backends.run_on_ray(ray, todo, writer, a.sim_timeout, a.bag, a.cpus_per_trial, settled)
    else:
        with ThreadPoolExecutor(max_workers=a.workers or 1) as pool:
            futures = {pool.submit(run_trial, *t, out, a.sim_timeout, a.bag): t for t in todo}
            for fut in as_completed(futures):
                rec, proc = fut.result()
                settled(futures[fut], rec, (proc.stderr.strip().splitlines() or ["?"])[-1])
    if bar:
        bar.close()
    return failures


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default=",".join(TASKS), help="comma list of tasks")
    ap.add_argument("--method", default=",".join(METHODS), help="comma list: reactive,linear")
    ap.add_argument(
        "--condition", default=",".join(CONDITIONS), help="comma list: none,light,strong or files"
    )
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1, help="first seed; trial i uses seed + i")
    ap.add_argument("--out", required=True)
    ap.add_argument(
        "--workers",
        type=int,
        default=None,
        help="trials at a time (default 1); with --backend ray and no --address, the local "
        "cluster gets workers x --cpus-per-trial CPUs (default: every core)",
    )
    ap.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="local: episode processes on this machine; ray: Ray tasks on a cluster",
    )
    ap.add_argument(
        "--address",
        default=None,
        help="--backend ray: the cluster to join (ray.init address, e.g. HEAD:6379); "
        "default: a local cluster of this machine",
    )
    ap.add_argument(
        "--cpus-per-trial",
        type=float,
        default=2.0,
        help="--backend ray: CPUs a trial reserves (an episode keeps about 3 processes busy)",
    )
    ap.add_argument("--sim-timeout", type=float, default=None)
    ap.add_argument("--bag", action="store_true", help="record a bag per trial")
    ap.add_argument(
        "--allow-mixed-revisions",
        action="store_true",
        help="resume a run whose records another source tree wrote",
    )
    a = ap.parse_args(argv)
    tasks = _split(a.task, TASKS, "task")
    methods = _split(a.method, METHODS, "method")
    conditions = _split(a.condition, None, "condition")
    if a.trials < 1 or (a.workers is not None and a.workers < 1):
        raise SystemExit("evaluate: error: --trials and --workers must be >= 1")
    if a.backend != "ray" and a.address is not None:
        raise SystemExit("evaluate: error: --address: only with --backend ray")
    if a.cpus_per_trial <= 0:
        raise SystemExit(f"evaluate: error: --cpus-per-trial {a.cpus_per_trial}: must be > 0")
    for task, cond in itertools.product(tasks, conditions):
        if not scenario_file(task, cond).is_file():
            raise SystemExit(
                f"evaluate: error: --condition {cond}: no scenario file {scenario_file(task, cond)}"
            )
    out = pathlib.Path(a.out)
    if packed_only(out):
        raise SystemExit(
            f"evaluate: error: --out {out}: its records are packed in {TRIALS_PACK}; unpack "
            f"them to resume (tar -xJf {out / TRIALS_PACK} -C {out})"
        )
    out.mkdir(parents=True, exist_ok=True)
    todo, done = pending_trials(out, tasks, methods, conditions, a.trials, a.seed)
    current = source_revision()
    other = other_revisions(load_records(out), current)
    if todo and other and not a.allow_mixed_revisions:
        found = ", ".join(f"{n} by {rev}" for rev, n in sorted(other.items()))
        raise SystemExit(
            f"evaluate: error: --out {out}: records written by another tree ({found}), this "
            f"tree is {current}; resume from a checkout at that revision, or pass "
            "--allow-mixed-revisions"
        )
    started = time.time()
    print(f"evaluate: {done} trials already finished in {out}, {len(todo)} to run")
    ray, cluster = _start_ray(a, todo, current)
    try:
        failures = _run(a, todo, out, current, ray)
    finally:
        if ray is not None:
            ray.shutdown()
    meta = {
        "command": "evaluate " + " ".join(sys.argv[1:] if argv is None else argv),
        "host": platform.node(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.platform()}",
        "finished": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "wall_duration_s_this_invocation": round(time.time() - started, 1),
    }
    if cluster is not None:
        meta["backend"] = {"name": "ray", "address": a.address, "nodes": cluster}
    records = load_records(out)
    # Every revision that wrote a record here: more than one means the run mixes trees.
    meta["source_revisions"] = sorted({record_revision(r) for r in records})
    entries = write_summary(records, out, meta)
    print(markdown_table(entries))
    print(json.dumps({"out": str(out), "trials_failed_to_run": failures}))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
