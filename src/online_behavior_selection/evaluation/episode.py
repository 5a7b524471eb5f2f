"""One simulated episode: its own ROS master, the whole graph from sim.launch, a monitor node
that judges the outcome from the simulator's ground truth, and an atomically written record.

Run as a process of its own (rospy allows one node per process), e.g.
  python -m online_behavior_selection.evaluation.episode --task drawer_opening \
      --method reactive --condition strong --seed 3 --out results/demo --plot
"""

from __future__ import annotations

import argparse
import datetime
import os
import pathlib
import platform
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

from ..private_master import free_port
from .figures import plot_belief
from .monitor import EpisodeLimits, EpisodeMonitor
from .records import RECORD_VERSION, atomic_write_json, condition_label, trial_path

PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[3]
SCENARIO_DIR = PACKAGE_ROOT / "config" / "scenarios"

# What the monitor listens to (the simulator's ground truth is for judging only).
TOPICS = {
    "belief": "/supervisor/belief",
    "command": "/supervisor/command",
    "drawer_opening": "/sim/ground_truth/drawer_opening",
    "balls_removed": "/sim/ground_truth/balls_removed",
    "balls_removed_ids": "/sim/ground_truth/balls_removed_ids",
    "phase": "/sim/ground_truth/phase",
    "disturbance": "/sim/disturbances",
    "controller_state": "/controller/state",
    "lockstep_ack": "/lockstep/ack",
}
DEFAULT_SIM_TIMEOUT = {"drawer_opening": 60.0, "ball_grasping": 120.0}


SIM_TASK = {"drawer_opening": "drawer", "ball_grasping": "balls"}  # the simulator's world names


def source_revision(root: pathlib.Path = PACKAGE_ROOT) -> str | None:
    """The package's git commit (with "-dirty" if tracked files differ), or None outside a
    checkout: a record says which tree produced it, so a run resumed later can be checked."""
    try:
        rev = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
        )
        if rev.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return rev.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def scenario_file(task: str, condition: str) -> pathlib.Path:
    """none|light|strong -> the shipped scenario of that task; anything else is a file path."""
    if condition == "none":
        return SCENARIO_DIR / "none.yaml"
    if condition in ("light", "strong"):
        return SCENARIO_DIR / f"{SIM_TASK[task]}_{condition}.yaml"
    return pathlib.Path(condition).resolve()


def _wait_for_param(name, timeout):
    import rosgraph

    master = rosgraph.Master("/episode_runner")
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            return master.getParam(name)
        except Exception:  # master not up yet, or param not set yet
            time.sleep(0.2)
    raise TimeoutError(f"ROS parameter {name} not set within {timeout:.0f} s")


def _launch_args(task, method, condition, seed, bag, world=None, driver_config=None):
    from ..simulation.scenario import launch_requirements, load_scenario

    needs = launch_requirements(load_scenario(scenario_file(task, condition)))
    args = [f"{k}:={v}" for k, v in needs.items()] + [
        f"task:={task}",
        f"method:={method}",
        f"scenario:={scenario_file(task, condition)}",
        f"seed:={seed}",
        "realtime:=false",
        "rviz:=false",
    ]
    if bag:
        args.append(f"record:={bag}")
    else:
        # nothing in a headless episode reads the arm's TF; a bag keeps it for rviz replay
        args.append("state_publisher:=false")
    if world:
        args.append(f"world:={world}")
    if driver_config:
        args.append(f"driver_config:={driver_config}")
    return args


def run_episode(
    task,
    method,
    condition,
    seed,
    sim_timeout=None,
    bag=None,
    log_dir=None,
    world=None,
    driver_config=None,
):
    """Run one episode in this process; returns the record (dict).

    world: a world parameter file instead of config/sim/world.yaml (an experiment's variant).
    driver_config: controller parameters for the driver's loop (sim.launch driver_config)."""
    sim_timeout = sim_timeout or DEFAULT_SIM_TIMEOUT[task]
    port = free_port()
    os.environ["ROS_MASTER_URI"] = f"http://127.0.0.1:{port}"
    log_dir = pathlib.Path(log_dir or tempfile.mkdtemp(prefix="obs_episode_"))
    log_dir.mkdir(parents=True, exist_ok=True)
    os.environ["ROS_LOG_DIR"] = str(log_dir)
    cmd = ["roslaunch", "-p", str(port), "--screen", "online_behavior_selection", "sim.launch"]
    cmd += _launch_args(task, method, condition, seed, bag, world, driver_config)
    started = time.time()
    log_file = open(log_dir / "roslaunch.log", "wb")
    launch = subprocess.Popen(
        cmd, stdout=log_file, stderr=subprocess.STDOUT, start_new_session=True
    )
    record = {
        "record_version": RECORD_VERSION,
        "task": task,
        "method": method,
        "condition": condition_label(condition),
        "scenario": str(scenario_file(task, condition)),
        "seed": int(seed),
        "started": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "host": platform.node(),
        "source_revision": source_revision(),
        "world_file": str(world) if world else None,  # None: config/sim/world.yaml
        "driver_config": str(driver_config) if driver_config else None,
        "log_dir": str(log_dir),
    }
    watchdog = _GraphWatchdog(launch)
    try:
        monitor = _monitor(task, launch, sim_timeout, record)
        record["status"] = "finished"
        record["outcome"] = monitor.outcome()
        record["timeline"] = monitor.timelines()
    except Exception as exc:  # the record says why; the evaluation goes on with other trials
        record["status"] = "error"
        record["error"] = f"{exc.__class__.__name__}: {exc}"
    finally:
        watchdog.stop()
        _stop(launch)
        log_file.close()
    record["wall_duration_s"] = round(time.time() - started, 2)
    return record


class GraphDiedError(RuntimeError):
    pass


class _GraphWatchdog:
    """Ends the monitor when sim.launch exits while the monitor is still starting: rospy's
    init_node and get_param retry a vanished master forever, so a graph that died at start-up
    (a node failing to import, say) would hang the trial instead of recording the error. The
    main thread gets SIGUSR1, whose handler raises GraphDiedError there."""

    def __init__(self, launch, grace_s=5.0):
        self.launch, self.grace_s = launch, grace_s
        self.done = threading.Event()
        self.lock = threading.Lock()  # stop() and the kill never interleave
        self.active = threading.current_thread() is threading.main_thread()
        if self.active:  # signal handlers belong to the main thread
            self.previous = signal.signal(signal.SIGUSR1, self._raise)
            self.thread = threading.Thread(target=self._watch, daemon=True)
            self.thread.start()

    def _raise(self, _signum, _frame):
        raise GraphDiedError(
            f"sim.launch exited with code {self.launch.returncode} while the monitor was "
            "connecting (see log_dir)"
        )

    def _watch(self):
        while not self.done.wait(0.5):
            if self.launch.poll() is not None:
                # the monitor's own loop reports an exit once it runs; give it the chance
                if not self.done.wait(self.grace_s):
                    with self.lock:
                        if not self.done.is_set():
                            os.kill(os.getpid(), signal.SIGUSR1)
                return

    def stop(self):
        if not self.active:
            return
        with self.lock:
            self.done.set()
        self.thread.join()
        signal.signal(signal.SIGUSR1, self.previous)


def records_controller_ticks(scenario) -> bool:
    """Whether an episode of this scenario records the controller's tick timeline: only fault
    scenarios, where the reliability report times the command stream's stops and restarts
    from it. Elsewhere nobody reads it, and the lockstep acks it is taken from are the most
    frequent messages the judge would receive (two nodes at 500 Hz)."""
    from ..simulation.scenario import FAULT_ACTIONS

    return any(e["action"]["type"] in FAULT_ACTIONS for e in scenario["events"])


def _monitor(task, launch, sim_timeout, record):
    from ..simulation.scenario import load_scenario

    ticks = records_controller_ticks(load_scenario(record["scenario"]))
    _wait_for_param("/use_sim_time", 60)
    import rospy
    from std_msgs.msg import Float64, Header, Int32, Int32MultiArray, String

    from online_behavior_selection.msg import Belief, ControllerCommand, ControllerState

    rospy.init_node("episode_monitor", disable_signals=True)
    travel = rospy.get_param("/wam_sim/drawer/travel", 0.30)
    limits = EpisodeLimits(sim_timeout_s=sim_timeout, drawer_travel_m=float(travel))
    m = EpisodeMonitor(task, limits)

    def now():
        return rospy.get_time()

    def on_ack(h):
        if h.frame_id.lstrip("/") == "controller":
            m.on_controller_tick(h.stamp.to_sec())

    def on_belief(b):
        m.on_belief(b.header.stamp.to_sec(), b.states, b.probabilities, b.map_state)
        m.on_stale_inputs(b.header.stamp.to_sec(), list(b.stale_inputs))

    subs = [
        rospy.Subscriber(
            TOPICS["belief"],
            Belief,
            on_belief,
            queue_size=200,
        ),
        rospy.Subscriber(
            TOPICS["command"],
            ControllerCommand,
            lambda c: m.on_command(now(), c.controller, c.sequence, c.type == 0),
            queue_size=50,
        ),
        rospy.Subscriber(
            TOPICS["drawer_opening"],
            Float64,
            lambda x: m.on_drawer_opening(now(), x.data),
            queue_size=10,
        ),
        rospy.Subscriber(
            TOPICS["balls_removed"],
            Int32,
            lambda x: m.on_balls_removed(now(), x.data),
            queue_size=10,
        ),
        rospy.Subscriber(
            TOPICS["balls_removed_ids"],
            Int32MultiArray,
            lambda x: m.on_balls_removed_ids(now(), x.data),
            queue_size=10,
        ),
        rospy.Subscriber(
            TOPICS["phase"], String, lambda x: m.on_true_phase(now(), x.data), queue_size=10
        ),
        rospy.Subscriber(
            TOPICS["disturbance"], String, lambda x: m.on_disturbance(now(), x.data), queue_size=50
        ),
        rospy.Subscriber(
            TOPICS["controller_state"],
            ControllerState,
            lambda s: m.on_controller_state(
                s.header.stamp.to_sec(), s.holding, s.hold_reason, s.active_controller
            ),
            queue_size=200,
        ),
    ]
    if ticks:
        # the controller acks every lockstep tick (= one velocity command) with the joint
        # state's stamp: when the command stream stops, exactly (the command has no stamp)
        subs.append(rospy.Subscriber(TOPICS["lockstep_ack"], Header, on_ack, queue_size=1000))
    # A stuck graph must not hang the evaluation: the wall-clock limit is generous because
    # lockstep may run slower than real time on a loaded machine.
    wall_deadline = time.monotonic() + 60.0 + 20.0 * sim_timeout
    last_progress = (time.monotonic(), m.last_t)
    while not m.finished():
        if launch.poll() is not None:
            raise RuntimeError(f"sim.launch exited with code {launch.returncode} (see log_dir)")
        if time.monotonic() > wall_deadline:
            raise TimeoutError(f"episode not finished after {wall_deadline:.0f} s wall time")
        if m.last_t != last_progress[1]:
            last_progress = (time.monotonic(), m.last_t)
        elif time.monotonic() - last_progress[0] > 120.0:
            raise TimeoutError(f"simulation time stalled at {m.last_t:.2f} s for 120 s")
        time.sleep(0.05)
    for s in subs:
        s.unregister()
    # None (not 0) when the monitor did not run: a missing monitor must not read as "safe"
    violations = rospy.get_param("/safety_monitor/violations", None)
    record["safety_violations"] = None if violations is None else int(violations)
    record["safety_violations_by_kind"] = rospy.get_param(
        "/safety_monitor/violations_by_kind", None
    )
    record["safety_worst"] = rospy.get_param("/safety_monitor/worst", None)
    record["safety_peak"] = rospy.get_param("/safety_monitor/peak", None)
    record["safety_events"] = rospy.get_param("/safety_monitor/events", None)  # [[t, kind]]
    # entries that began under a force on the hand (safety/envelope.py): reported, not violations
    record["safety_external"] = rospy.get_param("/safety_monitor/external", None)
    record["safety_external_by_kind"] = rospy.get_param("/safety_monitor/external_by_kind", None)
    record["safety_external_events"] = rospy.get_param("/safety_monitor/external_events", None)
    # waits the simulator gave up (timeouts) or re-based (resyncs; one at start-up is normal):
    # None outside lockstep
    record["lockstep_counts"] = rospy.get_param("/wam_sim/lockstep_counts", None)
    rospy.signal_shutdown("episode finished")
    return m


def _stop(launch):
    if launch.poll() is None:
        try:
            os.killpg(launch.pid, signal.SIGINT)
            launch.wait(20)
        except (subprocess.TimeoutExpired, ProcessLookupError):
            try:
                os.killpg(launch.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            launch.wait(5)


def format_timeline(record) -> str:
    tl = record.get("timeline")
    if not tl:
        return f"  no timeline ({record.get('error', 'no data')})"
    events = [(t, "MAP", s) for t, s in tl["map_state"]]
    events += [(t, "controller", c) for t, c, _ in tl["controller"]]
    events += [(t, "disturbance", d) for t, d in tl["disturbances"]]
    t0 = min((e[0] for e in events), default=0.0)
    lines = [f"  {t - t0:8.3f} s  {kind:<11} {what}" for t, kind, what in sorted(events)]
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description="Run one simulated episode and write its record.")
    ap.add_argument("--task", required=True, choices=["drawer_opening", "ball_grasping"])
    ap.add_argument("--method", default="reactive", choices=["reactive", "linear"])
    ap.add_argument("--condition", default="none", help="none|light|strong|<scenario file>")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True, help="output directory (trials/... inside)")
    ap.add_argument("--sim-timeout", type=float, default=None, help="simulated seconds")
    ap.add_argument("--bag", action="store_true", help="record a bag next to the record")
    ap.add_argument("--plot", action="store_true", help="write a belief-over-time PNG")
    ap.add_argument("--print-timeline", action="store_true")
    ap.add_argument(
        "--world", default=None, help="world parameter file (default config/sim/world.yaml)"
    )
    ap.add_argument(
        "--driver-config",
        default=None,
        help="controller parameters for the driver's loop (config/velocity_loop_controller.yaml)",
    )
    a = ap.parse_args(argv)

    def _terminate(signum, _frame):
        raise SystemExit(128 + signum)  # unwinds through run_episode's finally: graph stopped

    signal.signal(signal.SIGTERM, _terminate)
    scen = scenario_file(a.task, a.condition)
    if not scen.is_file():
        print(
            f"episode: error: --condition {a.condition}: no scenario file {scen}", file=sys.stderr
        )
        return 2
    world = None
    if a.world:
        from ..common.config_check import ConfigError
        from ..common.world_description import load_world_params

        world = pathlib.Path(a.world).resolve()
        try:
            load_world_params(world)  # refused here in one line, not in the simulator's log
        except ConfigError as exc:
            print(f"episode: error: --world: {exc}", file=sys.stderr)
            return 2
    driver_config = None
    if a.driver_config:
        driver_config = pathlib.Path(a.driver_config).resolve()
        if not driver_config.is_file():
            print(f"episode: error: --driver-config: no file {driver_config}", file=sys.stderr)
            return 2
    path = trial_path(a.out, a.task, a.method, a.condition, a.seed)
    bag = str(path.with_suffix(".bag")) if a.bag else None
    log_dir = path.parent / f"logs_seed_{a.seed:05d}"
    if log_dir.exists():
        shutil.rmtree(log_dir)
    record = run_episode(
        a.task, a.method, a.condition, a.seed, a.sim_timeout, bag, log_dir, world, driver_config
    )
    if a.plot and record["status"] == "finished":
        png = plot_belief(record, path.with_name(path.stem + "_belief.png"))
        record["belief_plot"] = str(png) if png else None
    atomic_write_json(path, record)
    if a.print_timeline:
        print(f"{a.task} / {a.method} / {record['condition']} / seed {a.seed}:")
        print(format_timeline(record))
    o = record.get("outcome")
    print(
        f"{a.task} {a.method} {record['condition']} seed {a.seed}: "
        + (
            ("SUCCESS" if o["success"] else "FAILURE") + f" {o}"
            if o
            else f"ERROR {record.get('error')}"
        )
    )
    return 0 if record["status"] == "finished" else 1


if __name__ == "__main__":
    sys.exit(main())
