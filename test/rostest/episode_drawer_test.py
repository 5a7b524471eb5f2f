#!/usr/bin/env python3
"""rostest (tier 3): one short lockstep drawer episode of the whole graph (sim.launch), judged
on the simulator's ground truth and the supervisor's belief, robot_localization style: the
expectations are parameters of the .test file.

- ~expected_map_states: the supervisor's MAP must pass through these states in this order
  (other states may come in between);
- ~expected_true_phase: the ground-truth phase (/sim/ground_truth/phase) must reach it;
- ~min_drawer_opening (m, 0 = not checked): the ground-truth opening must reach it;
- all within ~max_sim_time seconds of simulated time.
"""

import threading
import time
import unittest

import rospy
import rostest
from online_behavior_selection.msg import Belief
from std_msgs.msg import Float64, String


class DrawerEpisodeTest(unittest.TestCase):
    def setUp(self):
        self.expected = list(rospy.get_param("~expected_map_states"))
        self.true_phase = rospy.get_param("~expected_true_phase", "")
        self.min_opening = float(rospy.get_param("~min_drawer_opening", 0.0))
        self.max_sim_time = float(rospy.get_param("~max_sim_time"))
        self.lock = threading.Lock()
        self.map_states = []  # (stamp, state) at every change of MAP
        self.phases = set()
        self.max_opening = 0.0
        rospy.Subscriber("/supervisor/belief", Belief, self.on_belief, queue_size=1000)
        rospy.Subscriber("/sim/ground_truth/phase", String, self.on_phase, queue_size=100)
        rospy.Subscriber(
            "/sim/ground_truth/drawer_opening", Float64, self.on_opening, queue_size=100
        )

    def on_belief(self, msg):
        with self.lock:
            if not self.map_states or self.map_states[-1][1] != msg.map_state:
                self.map_states.append((msg.header.stamp.to_sec(), msg.map_state))

    def on_phase(self, msg):
        with self.lock:
            self.phases.add(msg.data)

    def on_opening(self, msg):
        with self.lock:
            self.max_opening = max(self.max_opening, msg.data)

    def progress(self):
        """(index of the next expected MAP state not yet seen in order, phase reached, opening)"""
        with self.lock:
            k = 0
            for _, state in self.map_states:
                if k < len(self.expected) and state == self.expected[k]:
                    k += 1
            phase_ok = not self.true_phase or self.true_phase in self.phases
            return k, phase_ok, self.max_opening >= self.min_opening

    def test_episode(self):
        # Generous wall bound: lockstep runs slower than real time on a loaded machine; the
        # verdict is on sim time.
        wall_deadline = time.monotonic() + 60.0 + 15.0 * self.max_sim_time
        while not rospy.is_shutdown():
            k, phase_ok, opening_ok = self.progress()
            if k == len(self.expected) and phase_ok and opening_ok:
                break
            sim_time = rospy.get_time()
            if sim_time > self.max_sim_time or time.monotonic() > wall_deadline:
                with self.lock:
                    seen = [f"{t:.2f} {s}" for t, s in self.map_states[:40]]
                    phases = sorted(self.phases)
                self.fail(
                    f"at sim time {sim_time:.2f} s (limit {self.max_sim_time} s): MAP states "
                    f"{self.expected[k:]} not yet seen in order (MAP changes: {seen}); "
                    f"true phases seen {phases}, wanted {self.true_phase!r}; max drawer "
                    f"opening {self.max_opening:.3f} m, wanted {self.min_opening} m"
                )
            time.sleep(0.2)
        with self.lock:
            when = {s: t for t, s in reversed(self.map_states)}
        rospy.loginfo(
            "episode_drawer: MAP reached %s at %s s sim; max opening %.3f m",
            self.expected,
            [round(when[s], 3) for s in self.expected],
            self.max_opening,
        )


if __name__ == "__main__":
    rospy.init_node("episode_drawer_test")
    rostest.rosrun("online_behavior_selection", "episode_drawer", DrawerEpisodeTest)
