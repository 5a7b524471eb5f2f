#!/usr/bin/env python3
"""Where a lockstep episode's CPU goes: CPU seconds per simulated second, by process and by stage.

Runs whole episodes with the episode CLI (evaluation/episode.py: its own ROS master, the graph of
sim.launch, lockstep) and meanwhile
- reads every process of the episode's graph from /proc (user + system CPU time, kept until the
  process exits), and
- samples the Python nodes' stacks with py-spy (`py-spy record --format raw`, idle threads left
  out), so each process's CPU time is split into stages by what its threads were running.
The C++ controller node is split into stages with `perf record` where the kernel allows it
(software clock; `--no-perf` to skip), else reported as one stage.

Usage (after `source tools/env.sh`):
    python benchmarks/profile_episode.py --task drawer_opening --condition strong --seed 1
    python benchmarks/profile_episode.py --repo /path/to/other/checkout ...   # another tree
    python benchmarks/profile_episode.py --compare /path/to/base/checkout --parallel ...

`--repo` runs the episode CLI of another checkout (with its own `tools/env.sh` workspace), so
two trees are measured side by side in one run on the same machine; `--parallel` runs both at
once, so both see the same machine load (CPU time per process grows with the load on a shared
virtual machine, by up to 2x seen here, so sequential runs under changing load do not compare).
Prints a table per tree and, with --compare, the ratio; `--json FILE` keeps the figures, and
`--keep-samples DIR` the samples and the episode's record (DIR/<checkout name>/).
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

REPO = pathlib.Path(__file__).resolve().parents[1]
TICK = os.sysconf("SC_CLK_TCK")

# Stages: the first rule whose pattern matches a sampled stack (innermost frames last) names it.
# Patterns are matched against "function (file)" frames joined by ";".
PY_STAGES = [
    ("camera render", r"camera\.py.*render|CameraWorker\._run"),
    ("frame encode + publish", r"_publish_frame"),
    ("physics", r"World\.step|mj_step|set_arm_reference|world\.py"),
    ("ground truth", r"ground_truth|_publish_ground_truth|ContactSummary|BallCollector"),
    ("SIFT + bag of words (supervisor)", r"predict_log_proba|descriptor\.py|classifier\.py"),
    ("image decode", r"image_to_bgr|imgmsg_to_cv2|image_codec"),
    ("ball detector", r"ball_detector\.py|detector_node"),
    ("HMM filter + selector", r"core\.py|hmm\.py|selectors\.py|ft_model\.py"),
    ("wrench preprocessing", r"wrench_processing\.py|CycleAverager"),
    ("safety envelope", r"envelope\.py"),
    ("episode judge + records", r"monitor\.py|on_belief|on_controller_tick|timelines"),
    (
        "500 Hz publishing",
        r"publish_samples|publish_clock|pub_clock|_publish_wrench|_publish_decision|_ack\b|"
        r"_ack_wrench|publish \(.*topics\.py",
    ),
    (
        "lockstep waits + acks",
        r"_wait_until|_wait_for|_on_ack|_on_frame_ack|count_command|"
        r"_pose_at|handshake|lockstep_server\.py",
    ),
    (
        "ROS receive + deserialise",
        r"tcpros|deserialize|receive_loop|_invoke_callback|"
        r"read_messages|recv",
    ),
    ("ROS other (timers, diagnostics, logging)", r"rospy|diagnostic|logging"),
]
CPP_STAGES = [
    ("SIFT + matching (IBVS)", r"cv::|SIFT|Feature2D|BFMatcher|flann|features2d|solvePnP"),
    ("ViSP servo law", r"vpServo|vpFeature|vpMatrix|vpColVector"),
    ("KDL kinematics", r"KDL::"),
    ("image copy + convert", r"cv_bridge|onColor|onDepth|imageLoop"),
    ("controller tick (core)", r"ControllerCore|runTick"),
    ("roscpp messaging + thread wake-ups", r"ros::|boost::|epoll|futex|schedule|tcp_|sock_"),
]


def node_label(cmdline: list[str]) -> str | None:
    for arg in cmdline:
        if arg.startswith("__name:="):
            return arg.split(":=", 1)[1]
    text = " ".join(cmdline)
    if "evaluation.episode" in text:
        return "episode monitor"
    if "rosmaster" in text:
        return "rosmaster"
    if "roslaunch" in text:
        return "roslaunch"
    return None


def descendants(root: int) -> list[int]:
    children = collections.defaultdict(list)
    for d in pathlib.Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        children[int(fields[1])].append(int(d.name))
    out, todo = [], [root]
    while todo:
        pid = todo.pop()
        out.append(pid)
        todo.extend(children.get(pid, []))
    return out


def cpu_seconds(pid: int) -> float | None:
    try:
        fields = pathlib.Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / TICK  # utime + stime


def cmdline(pid: int) -> list[str]:
    try:
        return pathlib.Path(f"/proc/{pid}/cmdline").read_bytes().decode().split("\0")
    except OSError:
        return []


class ProcessWatch:
    """Polls the episode's process tree; keeps each process's newest CPU time and label, and
    starts py-spy on each Python node once (and perf on the C++ node) when they appear."""

    def __init__(self, root, spy_dir, use_spy, use_perf):
        self.root, self.spy_dir, self.use_spy, self.use_perf = root, spy_dir, use_spy, use_perf
        self.cpu, self.label, self.samplers = {}, {}, []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _start_sampler(self, pid, label, cmd):
        safe = re.sub(r"\W+", "_", label)
        if "python" in " ".join(cmd[:2]) and self.use_spy:
            out = self.spy_dir / f"{safe}.{pid}.txt"
            argv = [
                "py-spy",
                "record",
                "--pid",
                str(pid),
                "--rate",
                "100",
                "--format",
                "raw",
                "--output",
                str(out),
                "--nonblocking",
            ]
        elif self.use_perf and label == "controller":
            out = self.spy_dir / f"{safe}.{pid}.perf"
            argv = [
                "perf",
                "record",
                "-e",
                "cpu-clock",
                "-F",
                "200",
                "-g",
                "-p",
                str(pid),
                "-o",
                str(out),
                "--quiet",
            ]
        else:
            return
        self.samplers.append(
            subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        )

    def _run(self):
        while not self.stop.is_set():
            for pid in descendants(self.root):
                c = cpu_seconds(pid)
                if c is None:
                    continue
                if pid not in self.label:
                    cmd = cmdline(pid)
                    label = node_label(cmd)
                    if label is None:
                        continue
                    self.label[pid] = label
                    self._start_sampler(pid, label, cmd)
                self.cpu[pid] = c
            self.stop.wait(0.2)

    def finish(self):
        self.stop.set()
        self.thread.join()
        for p in self.samplers:  # py-spy writes its file when its target exits
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                p.terminate()
        by_label = collections.Counter()
        for pid, c in self.cpu.items():
            by_label[self.label[pid]] += c
        return by_label


def py_stage_split(spy_dir: pathlib.Path, label: str) -> collections.Counter:
    """Sample counts per stage over every py-spy file of `label`."""
    counts = collections.Counter()
    safe = re.sub(r"\W+", "_", label)
    for f in spy_dir.glob(f"{safe}.*.txt"):
        for line in f.read_text().splitlines():
            stack, _, n = line.rpartition(" ")
            if not n.isdigit():
                continue
            counts[classify(stack, PY_STAGES)] += int(n)
    return counts


def perf_stage_split(spy_dir: pathlib.Path) -> collections.Counter:
    counts = collections.Counter()
    for f in spy_dir.glob("controller.*.perf"):
        r = subprocess.run(["perf", "script", "-i", str(f)], capture_output=True, text=True)
        for sample in r.stdout.split("\n\n"):
            if sample.strip():
                counts[classify(sample.replace("\n", ";"), CPP_STAGES)] += 1
    return counts


def classify(stack: str, rules) -> str:
    for stage, pattern in rules:
        if re.search(pattern, stack):
            return stage
    return "other"


def run_one(repo, task, method, condition, seed, world, use_spy, use_perf, keep=None):
    work = pathlib.Path(tempfile.mkdtemp(prefix="obs_profile_"))
    cmd = (
        f"source {repo}/tools/env.sh && exec python -m "
        f"online_behavior_selection.evaluation.episode --task {task} --method {method} "
        f"--condition {condition} --seed {seed} --out {work}/out"
        + (f" --world {world}" if world else "")
    )
    started = time.monotonic()
    proc = subprocess.Popen(["bash", "-c", cmd], stdout=subprocess.PIPE, text=True)
    watch = ProcessWatch(proc.pid, work, use_spy, use_perf)
    out, _ = proc.communicate()
    wall = time.monotonic() - started
    by_label = watch.finish()
    rec_files = list((work / "out").rglob("*.json"))
    record = json.loads(rec_files[0].read_text()) if rec_files else {}
    sim_s = (record.get("outcome") or {}).get("sim_duration_s")
    stages = {}
    for label in by_label:
        split = perf_stage_split(work) if label == "controller" else py_stage_split(work, label)
        total = sum(split.values())
        if total:
            stages[label] = {k: by_label[label] * v / total for k, v in split.most_common()}
    if keep:
        shutil.copytree(work, pathlib.Path(keep) / repo.name, dirs_exist_ok=True)
    shutil.rmtree(work, ignore_errors=True)
    return {
        "repo": str(repo),
        "revision": record.get("source_revision"),
        "episode": f"{task} {method} {condition} seed {seed}",
        "outcome": record.get("outcome"),
        "sim_s": sim_s,
        "wall_s": round(wall, 1),
        "cpu_s": dict(by_label),
        "stages_cpu_s": stages,
        "last_line": out.strip().splitlines()[-1] if out.strip() else "",
    }


def print_table(r):
    sim = r["sim_s"] or float("nan")
    total = sum(r["cpu_s"].values())
    print(f"\n{r['episode']} — tree {r['revision']}: {sim:.1f} s simulated, {r['wall_s']} s wall")
    print(f"  {r['last_line'][:160]}")
    print(f"  {'process / stage':<44} {'CPU s':>8} {'CPU s per sim s':>16}")
    print(f"  {'all processes':<44} {total:8.1f} {total / sim:16.3f}")
    for label, c in sorted(r["cpu_s"].items(), key=lambda kv: -kv[1]):
        print(f"  {label:<44} {c:8.1f} {c / sim:16.3f}")
        for stage, s in (r["stages_cpu_s"].get(label) or {}).items():
            if s / sim >= 0.005:
                print(f"    {stage:<42} {s:8.1f} {s / sim:16.3f}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="drawer_opening", choices=["drawer_opening", "ball_grasping"])
    ap.add_argument("--method", default="reactive")
    ap.add_argument("--condition", default="strong")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--world", default=None, help="world parameter file (episode --world)")
    ap.add_argument("--repo", default=str(REPO), help="checkout whose episode CLI runs")
    ap.add_argument("--compare", default=None, help="a second checkout, run after --repo")
    ap.add_argument(
        "--parallel", action="store_true", help="with --compare: run both trees at the same time"
    )
    ap.add_argument("--no-spy", action="store_true", help="per-process figures only")
    ap.add_argument("--no-perf", action="store_true", help="no perf on the C++ node")
    ap.add_argument("--json", default=None, help="write the figures to this file")
    ap.add_argument("--keep-samples", default=None, help="copy the raw samples to this folder")
    a = ap.parse_args(argv)
    if not a.no_spy and shutil.which("py-spy") is None:
        raise SystemExit("profile_episode: error: py-spy not on PATH (pip install py-spy)")
    use_perf = not a.no_perf and shutil.which("perf") is not None
    repos = [a.repo] + ([a.compare] if a.compare else [])
    args = (a.task, a.method, a.condition, a.seed, a.world, not a.no_spy, use_perf, a.keep_samples)
    if a.parallel and len(repos) == 2:
        # both trees at once: the same machine load for each, whatever else runs
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(2) as pool:
            results = list(pool.map(lambda r: run_one(pathlib.Path(r).resolve(), *args), repos))
    else:
        results = [run_one(pathlib.Path(r).resolve(), *args) for r in repos]
    for r in results:
        print_table(r)
    if len(results) == 2 and all(r["sim_s"] for r in results):
        per = [sum(r["cpu_s"].values()) / r["sim_s"] for r in results]
        print(
            f"\nCPU s per sim s: {per[0]:.3f} ({results[0]['revision']}) vs {per[1]:.3f} "
            f"({results[1]['revision']}): ratio {per[1] / per[0]:.2f}"
        )
    if a.json:
        pathlib.Path(a.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
