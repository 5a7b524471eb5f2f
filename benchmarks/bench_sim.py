#!/usr/bin/env python3
"""Benchmark of the simulation: physics step time, camera render time, and the real-time factor
of the wam_sim node in lockstep with a consumer that subscribes to every sensor topic (joint
states, FT, colour, depth) and acks each sample, with the camera at 30 Hz and 15 Hz.

Usage (after `source tools/env.sh`):
    python benchmarks/bench_sim.py [--sim-seconds 20] [--rates 30 15]
Starts its own ROS master on a free port, so it does not disturb other graphs.
"""

import argparse
import os
import pathlib
import subprocess
import sys
import threading
import time

import numpy as np

from online_behavior_selection.private_master import start_master

REPO = pathlib.Path(__file__).resolve().parents[1]


def physics_and_render():
    from online_behavior_selection.common.world_description import load_world_params
    from online_behavior_selection.simulation import ground_truth
    from online_behavior_selection.simulation.camera import CameraRenderer
    from online_behavior_selection.simulation.world import World

    params = load_world_params()
    world = World(params, "drawer", seed=0)
    for _ in range(200):
        world.step()
    n = 5000
    t0 = time.perf_counter()
    for _ in range(n):
        world.step()
    step = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(n):
        ground_truth.ContactSummary(world)
    contacts = (time.perf_counter() - t0) / n
    renderer = CameraRenderer(world.model, params.camera)
    renderer.render(world.data.qpos)
    frames = 30
    t0 = time.perf_counter()
    for _ in range(frames):
        renderer.render(world.data.qpos)
    render = (time.perf_counter() - t0) / frames
    renderer.close()
    return step, contacts, render


def lockstep_rtf(rate, sim_seconds, period):
    """Run wam_sim in lockstep with one acking consumer; returns (RTF, frames, timeouts)."""
    master, env = start_master()
    sim = None
    try:
        import rosgraph

        for _ in range(100):
            if rosgraph.is_master_online():
                break
            time.sleep(0.1)
        subprocess.run(["rosparam", "set", "/use_sim_time", "true"], env=env, check=True)
        sim = subprocess.Popen(
            [
                str(REPO / "scripts" / "wam_sim"),
                "__name:=wam_sim",
                f"_camera_rate:={rate}",
                "_lockstep_nodes:=[bench_consumer]",
                f"_duration:={sim_seconds + 1.0}",
                f"_lockstep_period:={period}",
            ],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        return consume(sim_seconds)
    finally:
        if sim is not None:
            sim.terminate()
            sim.wait(timeout=10)
        master.terminate()
        master.wait(timeout=10)


def consume(sim_seconds):
    import rospy
    from geometry_msgs.msg import Wrench
    from sensor_msgs.msg import Image, JointState
    from std_msgs.msg import Header

    if not rospy.core.is_initialized():
        rospy.init_node("bench_consumer", disable_signals=True)
    ack = rospy.Publisher("/lockstep/ack", Header, queue_size=10, tcp_nodelay=True)
    marks = {}
    frames = [0]
    done = threading.Event()

    def on_joints(msg):
        t = msg.header.stamp.to_sec()
        if t >= 1.0 and "start" not in marks:  # skip start-up
            marks["start"] = (time.monotonic(), t)
        if t >= 1.0 + sim_seconds and "end" not in marks:
            marks["end"] = (time.monotonic(), t)
            done.set()
        ack.publish(Header(stamp=msg.header.stamp, frame_id="bench_consumer"))

    def on_image(msg):
        frames[0] += 1
        np.frombuffer(msg.data, np.uint8)  # touch it like a consumer would

    subs = [
        rospy.Subscriber(
            "/wam/joint_states", JointState, on_joints, queue_size=1000, tcp_nodelay=True
        ),
        rospy.Subscriber(
            "/fts/fts_states", Wrench, lambda _m: None, queue_size=1000, tcp_nodelay=True
        ),
        rospy.Subscriber("/camera/color/image_raw", Image, on_image, queue_size=5),
        rospy.Subscriber("/camera/aligned_depth_to_color/image_raw", Image, on_image, queue_size=5),
    ]
    ok = done.wait(60.0 + 30.0 * sim_seconds)
    for s in subs:
        s.unregister()
    ack.unregister()
    if not ok:
        return float("nan"), frames[0]
    (w0, s0), (w1, s1) = marks["start"], marks["end"]
    return (s1 - s0) / (w1 - w0), frames[0]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-seconds", type=float, default=20.0)
    ap.add_argument("--rates", type=float, nargs="+", default=[30.0, 15.0])
    ap.add_argument("--lockstep-period", type=float, default=0.002)
    ap.add_argument("--one-rate", type=float, help=argparse.SUPPRESS)  # internal: child process
    args = ap.parse_args()
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    if args.one_rate is not None:  # rospy initialises once per process: one run per child
        rtf, frames = lockstep_rtf(args.one_rate, args.sim_seconds, args.lockstep_period)
        print(f"{rtf} {frames}")
        return
    step, contacts, render = physics_and_render()
    print(
        f"physics step (drawer world, servo + gravity compensation): {step * 1e3:.3f} ms "
        f"= {1.0 / step:.0f} steps/s = {0.002 / step:.1f}x real time at dt 2 ms"
    )
    print(f"contact summary (ground truth / scenario triggers): {contacts * 1e3:.3f} ms per step")
    print(f"camera render colour + aligned depth 640x480: {render * 1e3:.1f} ms per frame")
    for rate in args.rates:
        child = subprocess.run(
            [
                sys.executable,
                __file__,
                "--sim-seconds",
                str(args.sim_seconds),
                "--one-rate",
                str(rate),
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        rtf, frames = child.stdout.split()[-2:]
        rtf, frames = float(rtf), int(frames)
        print(
            f"lockstep (acks every {args.lockstep_period * 1e3:g} ms), camera {rate:g} Hz, "
            f"{args.sim_seconds:g} s sim: real-time factor {rtf:.2f} ({frames} image messages)"
        )
        sys.stdout.flush()


if __name__ == "__main__":
    main()
