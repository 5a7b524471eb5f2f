#!/usr/bin/env python3
"""Switch latency: from the supervisor's ControllerCommand that changes the controller
to the first tick of the controller nodelet that runs it, in sim time and in wall time.

The supervisor stamps a changing command with the FT sample it decided on; the nodelet publishes
ControllerState at once on the first tick of a new command sequence (`first_tick`, with the
command's stamp in `command_stamp` and the tick time in `header.stamp`). Sim latency is
`header.stamp - command_stamp` of those states. Wall latency is measured live only: the wall
time between this process receiving the command and receiving that first-tick state (both
transports included; bags hold receipt times on the sim clock, not wall times).

Usage (after `source tools/env.sh`; MUJOCO_GL=egl headless):
    python benchmarks/bench_switch_latency.py --bag episode.bag
    python benchmarks/bench_switch_latency.py --live [--task drawer_opening] [--scenario none]
        [--seed 0] [--sim-seconds 30] [--realtime]
--live runs sim.launch (lockstep unless --realtime) on a ROS master of its own.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import numpy as np

from online_behavior_selection.private_master import free_port

COMMAND_TOPIC = "/supervisor/command"
STATE_TOPIC = "/controller/state"


def figures(name, seconds):
    if not seconds:
        return f"{name}: no switches"
    ms = 1e3 * np.asarray(seconds)
    return (
        f"{name}: n={len(ms)}  p50 {np.percentile(ms, 50):.2f} ms  "
        f"p95 {np.percentile(ms, 95):.2f} ms  max {ms.max():.2f} ms"
    )


def from_bag(path):
    """Sim-time latencies of the first-tick states in a bag (rosbags, no ROS master needed)."""
    from rosbags.highlevel import AnyReader

    sim = []
    switches = 0
    with AnyReader([pathlib.Path(path)]) as reader:
        conns = [c for c in reader.connections if c.topic in (COMMAND_TOPIC, STATE_TOPIC)]
        if not any(c.topic == STATE_TOPIC for c in conns):
            raise SystemExit(f"{path}: no {STATE_TOPIC} in the bag")
        for conn, _t, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == COMMAND_TOPIC:
                continue
            if not getattr(msg, "first_tick", False):
                continue
            stamp = msg.command_stamp.sec + 1e-9 * msg.command_stamp.nanosec
            if stamp == 0.0:
                continue
            tick = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            sim.append(tick - stamp)
            switches += 1
    return sim, None, switches


def _param_true(master, name):
    try:
        return bool(master.getParam(name))
    except Exception:  # master not up yet, or parameter not set yet
        return False


def live(args):
    """Run sim.launch on a private master and measure while it runs."""
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI=f"http://127.0.0.1:{port}")
    os.environ["ROS_MASTER_URI"] = env["ROS_MASTER_URI"]
    cmd = [
        "roslaunch",
        "-p",
        str(port),
        "online_behavior_selection",
        "sim.launch",
        f"task:={args.task}",
        f"scenario:={args.scenario}",
        f"seed:={args.seed}",
        f"realtime:={'true' if args.realtime else 'false'}",
    ]
    launch = subprocess.Popen(
        cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    try:
        import rosgraph
        import rospy

        # sim.launch sets /use_sim_time; a node started before that would run on wall time
        master = rosgraph.Master("/bench_switch_latency")
        deadline = time.monotonic() + 60.0
        while not _param_true(master, "/use_sim_time"):
            if launch.poll() is not None or time.monotonic() > deadline:
                raise SystemExit("sim.launch did not come up (no /use_sim_time)")
            time.sleep(0.2)
        from online_behavior_selection.msg import ControllerCommand, ControllerState

        rospy.init_node("bench_switch_latency", disable_signals=True)
        lock = threading.Lock()
        command_wall = {}  # sequence -> wall time this process first received it
        sim, wall = [], []

        def on_command(msg):
            with lock:
                command_wall.setdefault(msg.sequence, time.monotonic())

        def on_state(msg):
            now = time.monotonic()
            if not msg.first_tick or msg.command_stamp.is_zero():
                return
            sim.append((msg.header.stamp - msg.command_stamp).to_sec())
            with lock:
                sent = command_wall.get(msg.command_sequence)
            if sent is not None:
                wall.append(now - sent)

        rospy.Subscriber(COMMAND_TOPIC, ControllerCommand, on_command, queue_size=100)
        rospy.Subscriber(STATE_TOPIC, ControllerState, on_state, queue_size=100)
        deadline = time.monotonic() + 120.0 + 30.0 * args.sim_seconds
        while rospy.get_time() < args.sim_seconds:
            if launch.poll() is not None:
                raise SystemExit(f"sim.launch exited with code {launch.returncode}")
            if time.monotonic() > deadline:
                raise SystemExit("sim time did not reach --sim-seconds in time")
            time.sleep(0.5)
        time.sleep(1.0)  # let the last states in
        return list(sim), list(wall), None
    finally:
        os.killpg(launch.pid, signal.SIGINT)
        try:
            launch.wait(30)
        except subprocess.TimeoutExpired:
            os.killpg(launch.pid, signal.SIGKILL)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    source = ap.add_mutually_exclusive_group(required=True)
    source.add_argument("--bag", help="episode bag with /supervisor/command and /controller/state")
    source.add_argument("--live", action="store_true", help="run sim.launch and measure")
    ap.add_argument("--task", default="drawer_opening")
    ap.add_argument("--scenario", default="none")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sim-seconds", type=float, default=30.0)
    ap.add_argument("--realtime", action="store_true")
    args = ap.parse_args()
    if args.bag:
        sim, wall, n = from_bag(args.bag)
        print(f"bag {args.bag}: {n} controller switches")
    else:
        sim, wall, n = live(args)
        mode = "realtime" if args.realtime else "lockstep"
        print(
            f"live {args.task} {args.scenario} seed {args.seed}, {mode}, {args.sim_seconds:g} s sim"
        )
    print(figures("command stamp -> first tick, sim time", sim))
    if wall is not None:
        print(figures("command received -> first-tick state received, wall time", wall))
    return 0


if __name__ == "__main__":
    sys.exit(main())
