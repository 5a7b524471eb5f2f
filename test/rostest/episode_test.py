#!/usr/bin/env python3
"""rostest (tier 3): one short lockstep episode of the whole graph (sim.launch), either task,
judged on the simulator's ground truth and the supervisor's belief, robot_localization style:
the expectations are parameters of the .test file (the same tester for both tasks).

- ~expected_true_phases: the ground-truth phase (/sim/ground_truth/phase) must pass through
  these phases in this order (others may come between);
- ~expected_map_states: the supervisor's MAP must pass through these states in this order,
  each held for at least ~min_dwell s of sim time (the belief flickers through every state in
  the first second; a flicker does not count);
- ~min_drawer_opening (m, 0 = not checked): the ground-truth opening must reach it;
- ~min_balls_removed (0 = not checked): distinct balls ever lifted out of the drawer
  (/sim/ground_truth/balls_removed_ids) must reach it;
- ~min_disturbances (0 = not checked): the scenario's events reported on /sim/disturbances (a
  push) must reach it, so that a success counts only with the disturbance applied;
- all within ~max_sim_time seconds of simulated time.
"""

import threading
import time
import unittest

import rospy
import rostest
from online_behavior_selection.msg import Belief
from std_msgs.msg import Float64, Int32MultiArray, String

from online_behavior_selection.simulation.scenario import BallCollector


class EpisodeTest(unittest.TestCase):
    def setUp(self):
        self.expected = list(rospy.get_param("~expected_map_states"))
        self.min_dwell = float(rospy.get_param("~min_dwell", 0.2))
        self.expected_phases = list(rospy.get_param("~expected_true_phases"))
        self.min_opening = float(rospy.get_param("~min_drawer_opening", 0.0))
        self.min_balls = int(rospy.get_param("~min_balls_removed", 0))
        self.min_disturbances = int(rospy.get_param("~min_disturbances", 0))
        self.max_sim_time = float(rospy.get_param("~max_sim_time"))
        self.lock = threading.Lock()
        self.map_states = []  # (stamp, state) at every change of MAP
        self.phases = []  # (sim time, phase) at every change of the ground-truth phase
        self.max_opening = 0.0
        self.removed_balls = set()
        self.disturbances = []  # (sim time, report)
        rospy.Subscriber("/supervisor/belief", Belief, self.on_belief, queue_size=1000)
        rospy.Subscriber("/sim/ground_truth/phase", String, self.on_phase, queue_size=100)
        rospy.Subscriber(
            "/sim/ground_truth/drawer_opening", Float64, self.on_opening, queue_size=100
        )
        rospy.Subscriber(
            "/sim/ground_truth/balls_removed_ids", Int32MultiArray, self.on_removed, queue_size=100
        )
        rospy.Subscriber("/sim/disturbances", String, self.on_disturbance, queue_size=100)

    def on_belief(self, msg):
        with self.lock:
            if not self.map_states or self.map_states[-1][1] != msg.map_state:
                self.map_states.append((msg.header.stamp.to_sec(), msg.map_state))

    def on_phase(self, msg):
        with self.lock:
            if not self.phases or self.phases[-1][1] != msg.data:
                self.phases.append((rospy.get_time(), msg.data))

    def on_opening(self, msg):
        with self.lock:
            self.max_opening = max(self.max_opening, msg.data)

    def on_removed(self, msg):
        with self.lock:
            self.removed_balls.update(int(i) for i in msg.data)

    def on_disturbance(self, msg):
        if BallCollector.is_take(msg.data):
            return  # the ball task's experimenter taking a removed ball is not a disturbance
        with self.lock:
            self.disturbances.append((rospy.get_time(), msg.data))

    @staticmethod
    def in_order(changes, expected, min_dwell=0.0, now=None):
        """Times at which `expected` was passed in order by the (time, value) change list; a
        value counts once it has lasted min_dwell (the last one: until now)."""
        times, k = [], 0
        for i, (t, value) in enumerate(changes):
            if k == len(expected):
                break
            end = changes[i + 1][0] if i + 1 < len(changes) else now
            if value == expected[k] and end is not None and end - t >= min_dwell:
                times.append(round(t, 3))
                k += 1
        return times

    def progress(self):
        now = rospy.get_time()
        with self.lock:
            maps = self.in_order(self.map_states, self.expected, self.min_dwell, now)
            phases = self.in_order(self.phases, self.expected_phases, 0.0, now)
            outcome_ok = (
                self.max_opening >= self.min_opening
                and len(self.removed_balls) >= self.min_balls
                and len(self.disturbances) >= self.min_disturbances
            )
        done = len(maps) == len(self.expected) and len(phases) == len(self.expected_phases)
        return done and outcome_ok, maps, phases

    def test_episode(self):
        # Generous wall bound: lockstep runs slower than real time on a loaded machine; the
        # verdict is on sim time.
        wall_deadline = time.monotonic() + 60.0 + 15.0 * self.max_sim_time
        while not rospy.is_shutdown():
            done, maps, phases = self.progress()
            if done:
                break
            sim_time = rospy.get_time()
            if sim_time > self.max_sim_time or time.monotonic() > wall_deadline:
                with self.lock:
                    seen = [f"{t:.2f} {s}" for t, s in self.map_states[-40:]]
                    truth = [f"{t:.2f} {s}" for t, s in self.phases]
                self.fail(
                    f"at sim time {sim_time:.2f} s (limit {self.max_sim_time} s): MAP passed "
                    f"{self.expected[: len(maps)]} of {self.expected} (held >= {self.min_dwell} "
                    f"s; last MAP changes {seen}); true phases passed "
                    f"{self.expected_phases[: len(phases)]} of {self.expected_phases} "
                    f"(changes {truth}); max drawer opening {self.max_opening:.3f} m, wanted "
                    f"{self.min_opening} m; balls removed {sorted(self.removed_balls)}, wanted "
                    f"{self.min_balls}; disturbances {self.disturbances}, wanted "
                    f"{self.min_disturbances}"
                )
            time.sleep(0.2)
        rospy.loginfo(
            "episode: done at %.2f s sim: MAP %s at %s s; true phases %s at %s s; "
            "max opening %.3f m; balls removed %s; disturbances %s",
            rospy.get_time(),
            self.expected,
            maps,
            self.expected_phases,
            phases,
            self.max_opening,
            sorted(self.removed_balls),
            self.disturbances,
        )


if __name__ == "__main__":
    rospy.init_node("episode_test")
    rostest.rosrun("online_behavior_selection", "episode", EpisodeTest)
