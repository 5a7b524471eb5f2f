#!/usr/bin/env python3
"""Plays a recorded bag (`rosbag play --clock`) into the supervisor, no simulator, and compares
what the supervisor says with the bag's ground-truth phase (/sim/ground_truth/phase, read from
the bag file itself so no truth message can be lost).

Private parameters (expected values and tolerances, set in the .test file):
  bag                 path of the bag
  signal              map_state: the filter's MAP state; selected_state: the state whose
                      controller the supervisor runs (for the linear selector: its current node)
  task_file           task file mapping controllers to states (signal selected_state)
  min_agreement       optional: the share of the scored time with signal == true phase must
                      be >= this
  lag                 s (default 0): the signal counts as agreeing at t when it equals the
                      true phase at some time in [t - lag, t] (it may trail the truth)
  max_delay           s; each phase of `phases` must be shown within this delay of its first
                      true segment lasting >= min_phase_duration
  phases              true phases that must be recognised (default none): a list (each within
                      max_delay) or a mapping {phase: its own max delay in s}
  min_phase_duration  s (default 0.3)
  skip_start          s after the bag's start not scored (tare, first image; default 1.0)
  rate                rosbag play rate (default 1.0)
  never_back          true: the signal must never return to an earlier state of the task
                      file's order (the linear selector's rule; default false)
  final_state         optional: the signal's last state must be this one
  max_map_changes     optional: the replayed supervisor's MAP state (the Belief's map_state,
                      whatever `signal` is) may change at most this often in the scored time
  max_map_changes_per_window
                      optional: ... and at most this often within any `change_window` s
  change_window       s of simulated (bag) time (default 1.0)
  report              optional path: the measured figures are written there as JSON

The MAP changes are also counted in the bag's true phase and, when the bag recorded one, in its
own /supervisor/belief (the supervisor that ran while recording), and printed beside the
replayed ones; only the replayed count is asserted.
"""

import json
import math
import os
import subprocess
import threading
import time
import unittest

import rosbag
import rospy
import rostest
from online_behavior_selection.msg import Belief

from online_behavior_selection.inspection.replay_score import (
    agreement,
    backward_steps,
    count_changes,
    judge,
)
from online_behavior_selection.supervisor.task_spec import load_task

PLAYED_TOPICS = ["/fts/wrench_stamped", "/wam/pose", "/camera/color/image_raw/compressed"]
RECORDED_BELIEF = "/supervisor/belief"  # not played: the replayed supervisor publishes its own


def truth_from_bag(path):
    with rosbag.Bag(path) as bag:
        truth = [
            (t.to_sec(), m.data)
            for _topic, m, t in bag.read_messages(topics=["/sim/ground_truth/phase"])
        ]
        n_wrench = bag.get_message_count(topic_filters=[PLAYED_TOPICS[0]])
        return truth, bag.get_start_time(), bag.get_end_time(), n_wrench


def recorded_map_from_bag(path):
    """[(stamp, map_state)] of the bag's own /supervisor/belief in the order recorded (the order
    of arrival at the recorder); None if the bag did not record it."""
    with rosbag.Bag(path) as bag:
        if not bag.get_message_count(topic_filters=[RECORDED_BELIEF]):
            return None
        return [
            (m.header.stamp.to_sec(), m.map_state)
            for _topic, m, _t in bag.read_messages(topics=[RECORDED_BELIEF])
        ]


def change_figures(timeline, start, end, window):
    c = count_changes(timeline, start, end, window)
    return {
        "total": c.total,
        "per_s": round(c.per_s, 3),
        "max_in_window": c.max_in_window,
        "window_start_s": None if math.isnan(c.window_start) else round(c.window_start, 3),
    }


def _changes(timeline):
    return [e for i, e in enumerate(timeline) if i == 0 or e[1] != timeline[i - 1][1]]


class BagReplay(unittest.TestCase):
    def test_replay_matches_true_phase(self):
        p = rospy.get_param("~")
        bag = p["bag"]
        signal = p.get("signal", "map_state")
        self.assertIn(signal, ("map_state", "selected_state"), f"~signal: {signal!r}")
        state_of, order = {}, []
        if signal == "selected_state" or p.get("never_back", False):
            states = load_task(p["task_file"]).states
            state_of = {s.controller.name: s.name for s in states}
            order = [s.name for s in states]
        truth, start, end, n_wrench = truth_from_bag(bag)
        self.assertTrue(truth, f"{bag}: no /sim/ground_truth/phase messages")

        estimate, lock, received, holds = [], threading.Lock(), [0], [0]
        # (stamp, map_state) of every Belief in the order received, as the episode monitor
        # counts MAP changes (whatever `signal` is)
        map_states = []

        def on_belief(b):
            label = b.map_state if signal == "map_state" else state_of.get(b.active_controller)
            with lock:
                received[0] += 1
                map_states.append((b.header.stamp.to_sec(), b.map_state))
                if b.active_controller == "hold":
                    # stale input (a loaded machine can delay the bag's samples past the
                    # timeouts): the selection is unchanged underneath, so it is not a label
                    holds[0] += 1
                    if signal == "selected_state":
                        return
                if not estimate or estimate[-1][1] != label:
                    estimate.append((b.header.stamp.to_sec(), label))

        sub = rospy.Subscriber("/supervisor/belief", Belief, on_belief, queue_size=500)
        deadline = time.monotonic() + 120.0
        while sub.get_num_connections() == 0:  # the supervisor loads its vision model first
            self.assertLess(
                time.monotonic(), deadline, "no supervisor publishing /supervisor/belief"
            )
            time.sleep(0.2)
        rate = float(p.get("rate", 1.0))
        cmd = ["rosbag", "play", "--clock", "-q", "--wait-for-subscribers", "-r", str(rate)]
        player = subprocess.run(cmd + [bag, "--topics", *PLAYED_TOPICS], timeout=600)
        self.assertEqual(player.returncode, 0, "rosbag play failed")
        time.sleep(1.0)  # the last beliefs in flight
        sub.unregister()

        with lock:  # beliefs of the hold path carry their own stamps: order by stamp
            est = sorted(estimate, key=lambda e: e[0])
            replayed_map = list(map_states)
        self.assertTrue(est, "no Belief received while the bag played")
        scored_from = start + float(p.get("skip_start", 1.0))
        verdict = judge(
            truth,
            est,
            scored_from,
            end,
            float(p.get("min_agreement", -math.inf)),
            float(p.get("max_delay", math.inf)),
            p.get("phases", {}),
            float(p.get("min_phase_duration", 0.3)),
            float(p.get("lag", 0.0)),
        )
        figures = {
            "bag": os.path.basename(bag),
            "signal": signal,
            "rate": rate,
            "scored_s": round(end - scored_from, 2),
            "lag_s": float(p.get("lag", 0.0)),
            "agreement": round(verdict.agreement, 4),
            "agreement_no_lag": round(agreement(truth, est, scored_from, end), 4),
            "delays_s": {
                k: (round(v, 3) if math.isfinite(v) else None) for k, v in verdict.delays.items()
            },
            "estimate_changes": len(est),
            # one Belief per FT sample processed: shows whether the supervisor kept up
            "beliefs": received[0],
            "wrench_samples": n_wrench,
            "hold_beliefs": holds[0],
        }
        window = float(p.get("change_window", 1.0))
        recorded_map = recorded_map_from_bag(bag)
        figures["map_changes"] = {
            "window_s": window,
            "replayed": change_figures(replayed_map, scored_from, end, window),
            "recorded": None
            if recorded_map is None
            else change_figures(recorded_map, scored_from, end, window),
            "true_phase": change_figures(truth, scored_from, end, window),
        }
        rospy.loginfo("bag replay figures: %s", json.dumps(figures))
        print("bag replay figures:", json.dumps(figures), flush=True)
        back = backward_steps(est, order) if p.get("never_back", False) else []
        if p.get("report"):
            with open(p["report"] + ".tmp", "w") as f:
                json.dump(dict(figures, truth=_changes(truth), estimate=est), f, indent=1)
            os.replace(p["report"] + ".tmp", p["report"])
        self.assertTrue(verdict.ok, "; ".join(verdict.failures) + f" (figures {figures})")
        replayed = figures["map_changes"]["replayed"]
        if "max_map_changes" in p:
            self.assertLessEqual(
                replayed["total"],
                int(p["max_map_changes"]),
                f"~max_map_changes: the MAP state changed {replayed['total']} times in "
                f"{figures['scored_s']} s (figures {figures['map_changes']})",
            )
        if "max_map_changes_per_window" in p:
            self.assertLessEqual(
                replayed["max_in_window"],
                int(p["max_map_changes_per_window"]),
                f"~max_map_changes_per_window: {replayed['max_in_window']} MAP changes within "
                f"{window} s from {replayed['window_start_s']} s "
                f"(figures {figures['map_changes']})",
            )
        self.assertEqual(back, [], f"went back to an earlier state: {back[:5]}")
        if p.get("final_state"):  # where the selection ends (e.g. a linear order that waits)
            self.assertEqual(est[-1][1], p["final_state"], f"~final_state (figures {figures})")


if __name__ == "__main__":
    rospy.init_node("bag_replay_tester")
    rostest.rosrun("online_behavior_selection", "bag_replay", BagReplay)
