"""Record one simulated episode into a small bag for replay tests (tools/record_test_bags.sh).

Starts a ROS master of its own, `rosbag record` of RECORD_TOPICS, then launch/record_bag.launch
(sim.launch in lockstep + the colour JPEG compressor); stops when the episode monitor says the
episode is over (success + settle time, or the sim-time limit), closes the bag and moves it into
place atomically. The ground truth is recorded for judging the replayed belief, never as input.

  python -m online_behavior_selection.inspection.record_bag --task drawer_opening \
      --method reactive --condition strong --seed 3 --out test/data/drawer_strong.bag
"""

from __future__ import annotations

import argparse
import os
import pathlib
import signal
import subprocess
import sys
import tempfile
import time

from ..common.atomic_write import atomic_output
from ..evaluation.episode import SIM_TASK, scenario_file
from ..evaluation.monitor import EpisodeLimits, EpisodeMonitor
from ..private_master import start_master

# What the supervisor, rviz and the replay tests need; the same list for a real WAM minus
# /sim/* (doc/inspection.md). Raw colour and depth are left out: the colour stream is recorded
# JPEG-compressed and thinned, the depth is used only by the controllers and the ball detector.
# /controller/state is left out too: its message still changes, and a bag must replay with
# later builds (rosbag play offers the recorded MD5; a changed definition drops the link).
SENSOR_TOPICS = [
    "/wam/joint_states",
    "/wam/pose",
    "/fts/wrench_stamped",
    "/camera/color/image_raw/compressed",
    "/camera/color/camera_info",
    "/hand/inflation",
    "/ball_detector/balls",
    "/tf_static",
]
GROUND_TRUTH_TOPICS = [
    "/sim/ground_truth/phase",
    "/sim/ground_truth/drawer_opening",
    "/sim/ground_truth/drawer_pose",
    "/sim/ground_truth/ball_poses",
    "/sim/ground_truth/balls_removed",
    "/sim/disturbances",
]
RECORD_TOPICS = SENSOR_TOPICS + GROUND_TRUTH_TOPICS
# Topics only rviz looks at are thinned to display rates (Hz) after recording, to keep test bags
# small; the supervisor's inputs (/fts/wrench_stamped, /wam/pose) and the phase stay complete.
DISPLAY_RATES = {
    "/wam/joint_states": 50.0,
    "/sim/ground_truth/ball_poses": 10.0,
    "/sim/ground_truth/drawer_pose": 10.0,
    "/sim/ground_truth/drawer_opening": 10.0,
    "/sim/ground_truth/balls_removed": 10.0,
}


def _set_sim_time(env, timeout=20.0):
    import rosgraph

    deadline = time.monotonic() + timeout
    while True:
        try:
            rosgraph.Master("/record_bag", master_uri=env["ROS_MASTER_URI"]).setParam(
                "/use_sim_time", True
            )
            return
        except Exception:  # master not listening yet
            if time.monotonic() > deadline:
                raise
            time.sleep(0.2)


def thin_bag(src, dst, max_rates, drop=(), until=None):
    """Copy a bag keeping at most max_rates[topic] messages per second (bag time) of the listed
    topics, none of `drop`, nothing after `until` s from its start, and everything else,
    bz2-compressed; dst is written atomically."""
    import rosbag

    from .image_codec import RateLimiter

    limiters = {t: RateLimiter(1.0 / hz) for t, hz in max_rates.items()}
    with (
        atomic_output(dst, suffix=".bag") as tmp,
        rosbag.Bag(str(src)) as inp,
        rosbag.Bag(tmp, "w", compression="bz2") as out,
    ):
        end = None if until is None else inp.get_start_time() + until
        for topic, raw, t in inp.read_messages(raw=True):
            if topic in drop or (end is not None and t.to_sec() > end):
                continue
            if topic in limiters and not limiters[topic].accept(t.to_sec()):
                continue
            out.write(topic, raw, t, raw=True)


def _stop(proc, sig=signal.SIGINT, wait=30.0):
    if proc.poll() is None:
        try:
            os.killpg(proc.pid, sig)
            proc.wait(wait)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(5)
        except ProcessLookupError:
            pass


def record(task, method, condition, seed, out, sim_limit, settle, image_rate, jpeg_quality):
    out = pathlib.Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    log_dir = pathlib.Path(tempfile.mkdtemp(prefix="obs_record_"))
    os.environ["ROS_LOG_DIR"] = str(log_dir)
    master, env = start_master()
    partial = out.with_name(out.stem + ".partial.bag")
    procs = []
    try:
        _set_sim_time(env)  # before the recorder and the watcher start: both stamp in sim time
        log = open(log_dir / "record.log", "wb")
        recorder = subprocess.Popen(
            ["rosbag", "record", "--lz4", "-O", str(partial), *RECORD_TOPICS],
            env=env,
            stdout=log,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        procs.append(recorder)
        time.sleep(1.0)  # subscribed before the first sample
        launch = subprocess.Popen(
            [
                "roslaunch",
                "online_behavior_selection",
                "record_bag.launch",
                f"task:={task}",
                f"method:={method}",
                f"scenario:={scenario_file(task, condition)}",
                f"seed:={seed}",
                f"image_rate:={image_rate}",
                f"jpeg_quality:={jpeg_quality}",
            ],
            env=env,
            stdout=open(log_dir / "roslaunch.log", "wb"),
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        procs.append(launch)
        monitor = _watch(env, task, launch, sim_limit, settle)
        _stop(recorder)  # SIGINT: rosbag closes the bag and drops the .active suffix
        _stop(launch)
    finally:
        for p in reversed(procs):
            _stop(p, signal.SIGKILL, 5)
        master.terminate()
        master.wait(10)
    import rosbag

    thin_bag(partial, out, DISPLAY_RATES | {"/camera/color/camera_info": image_rate})
    partial.unlink()
    with rosbag.Bag(str(out)) as bag:
        info = bag.get_type_and_topic_info().topics
        duration = bag.get_end_time() - bag.get_start_time()
    print(
        f"{out}: {out.stat().st_size / 1e6:.1f} MB, {duration:.1f} s, "
        f"outcome {monitor.outcome()}, phases "
        f"{[p for _t, p in monitor.true_phase_timeline]}, logs {log_dir}"
    )
    for topic, t in sorted(info.items()):
        print(f"  {topic}: {t.message_count} msgs")
    return out


def _watch(env, task, launch, sim_limit, settle):
    import rospy
    from std_msgs.msg import Float64, Int32, String

    os.environ["ROS_MASTER_URI"] = env["ROS_MASTER_URI"]
    rospy.init_node("record_watch", disable_signals=True)
    m = EpisodeMonitor(task, EpisodeLimits(sim_timeout_s=sim_limit, settle_s=settle))
    rospy.Subscriber(
        "/sim/ground_truth/drawer_opening",
        Float64,
        lambda x: m.on_drawer_opening(rospy.get_time(), x.data),
    )
    rospy.Subscriber(
        "/sim/ground_truth/balls_removed",
        Int32,
        lambda x: m.on_balls_removed(rospy.get_time(), x.data),
    )
    rospy.Subscriber(
        "/sim/ground_truth/phase", String, lambda x: m.on_true_phase(rospy.get_time(), x.data)
    )
    wall_deadline = time.monotonic() + 120.0 + 20.0 * sim_limit
    while not m.finished():
        if launch.poll() is not None:
            raise RuntimeError(f"record_bag.launch exited with code {launch.returncode}")
        if time.monotonic() > wall_deadline:
            raise TimeoutError("episode did not finish in time")
        time.sleep(0.1)
    rospy.signal_shutdown("recorded")
    return m


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", choices=sorted(SIM_TASK), required=True)
    ap.add_argument("--method", choices=["reactive", "linear"], default="reactive")
    ap.add_argument("--condition", default="none", help="none|light|strong|scenario file")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", required=True)
    ap.add_argument("--sim-limit", type=float, default=60.0, help="max s of sim time")
    ap.add_argument("--settle", type=float, default=2.0, help="s recorded after success")
    ap.add_argument("--image-rate", type=float, default=4.0)
    ap.add_argument("--jpeg-quality", type=int, default=75)
    a = ap.parse_args(argv)
    record(
        a.task,
        a.method,
        a.condition,
        a.seed,
        a.out,
        a.sim_limit,
        a.settle,
        a.image_rate,
        a.jpeg_quality,
    )


if __name__ == "__main__":
    sys.exit(main())
