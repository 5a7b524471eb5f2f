#!/usr/bin/env python3
"""Supervisor throughput and latency (a benchmark that prints figures, not a test).

1. core: wrench samples/s through WrenchPreprocessor + SupervisorCore.update, one thread.
2. node: a private roscore on a free port, the supervisor node (FT only, stamped wrench so
   that latency can be measured), 500 Hz wrench stream for --seconds; prints the share of
   samples that produced a Belief and the wrench-in -> Belief-out latency percentiles.

Usage: tools/bench.sh supervisor   (or: source tools/env.sh; python benchmarks/bench_supervisor.py)
"""

import argparse
import pathlib
import subprocess
import sys
import time

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[1]


def bench_core(task_name, n):
    from online_behavior_selection.supervisor.core import SupervisorCore
    from online_behavior_selection.supervisor.task_spec import load_task
    from online_behavior_selection.supervisor.wrench_processing import WrenchPreprocessor

    task = load_task(REPO / "config" / "tasks" / f"{task_name}.yaml")
    core = SupervisorCore(task, "reactive")
    proc = WrenchPreprocessor(0.48, (0, 0, 0.08), (0, 0, 0.125), 25.0, tare_samples=1)
    rng = np.random.default_rng(0)
    raws = rng.normal(0, 1, (n, 6))
    R = np.eye(3)
    proc.process(raws[0], R, 0.0)
    t0 = time.perf_counter()
    for i in range(1, n):
        env = proc.process(raws[i], R, i * 0.002)
        core.update(env, i * 0.002)
    dt = time.perf_counter() - t0
    return (n - 1) / dt


def bench_node(seconds, rate_hz):
    from online_behavior_selection.private_master import start_master

    master, env = start_master()
    node = None
    try:
        time.sleep(1.0)
        node = subprocess.Popen(
            [
                "rosrun",
                "online_behavior_selection",
                "supervisor",
                "_task:=drawer_opening",
                "_wrench_type:=stamped",
                "_wrench_topic:=/bench/wrench",
                "_tare_samples:=10",
            ],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        import rospy
        from geometry_msgs.msg import PoseStamped, WrenchStamped
        from online_behavior_selection.msg import Belief

        rospy.init_node("bench_supervisor", anonymous=True, disable_signals=True)
        latencies = []

        def on_belief(msg):
            latencies.append(time.time() - msg.header.stamp.to_sec())

        rospy.Subscriber(
            "/supervisor/belief", Belief, on_belief, queue_size=10000, tcp_nodelay=True
        )
        pub_w = rospy.Publisher("/bench/wrench", WrenchStamped, queue_size=1000, tcp_nodelay=True)
        pub_p = rospy.Publisher("/wam/pose", PoseStamped, queue_size=10)
        deadline = time.time() + 60
        while pub_w.get_num_connections() == 0 or pub_p.get_num_connections() == 0:
            if time.time() > deadline:
                raise RuntimeError("supervisor did not subscribe within 60 s")
            time.sleep(0.1)
        pose = PoseStamped()
        pose.pose.orientation.w = 1.0
        period = 1.0 / rate_hz
        sent = 0
        rng = np.random.default_rng(1)
        start = time.time()
        next_t = start
        warmup = 20
        while time.time() - start < seconds + warmup * period:
            now = time.time()
            if sent % 10 == 0:
                pose.header.stamp = rospy.Time.from_sec(now)
                pub_p.publish(pose)
            w = WrenchStamped()
            w.header.stamp = rospy.Time.from_sec(now)
            w.wrench.force.z = rng.normal(0, 0.3)
            pub_w.publish(w)
            sent += 1
            next_t += period
            time.sleep(max(0.0, next_t - time.time()))
        time.sleep(0.5)
        lat = np.array(latencies[warmup:]) * 1e3
        return sent - warmup, lat
    finally:
        for p in (node, master):
            if p is not None:
                p.terminate()
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    p.kill()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=50000)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=500.0)
    args = ap.parse_args()
    for task in ("drawer_opening", "ball_grasping"):
        print(f"core ({task}): {bench_core(task, args.samples):,.0f} wrench updates/s (1 thread)")
    sent, lat = bench_node(args.seconds, args.rate)
    print(
        f"node (drawer_opening, {args.rate:.0f} Hz for {args.seconds:.0f} s): {len(lat)}/{sent} "
        f"samples -> Belief ({100.0 * len(lat) / max(sent, 1):.1f} %), latency ms "
        f"p50 {np.percentile(lat, 50):.2f} p95 {np.percentile(lat, 95):.2f} "
        f"p99 {np.percentile(lat, 99):.2f} max {lat.max():.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
