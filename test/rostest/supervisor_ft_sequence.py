#!/usr/bin/env python3
"""Publishes tool-frame FT signatures of the drawer states through /fts/fts_states (raw, with
the tool's weight, as wam_node would) and checks the supervisor's Belief and commands."""

import threading
import unittest

import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Wrench
from online_behavior_selection.msg import Belief, ControllerCommand

# The states whose FT signatures are published in turn; each signature is the state's own FT
# model mean from the task file (tool frame, at the tool origin), so a refit moves it along.
SEQUENCE_STATES = [
    "free_space",
    "front_plate_contact",
    "handle_grasped",
    "drawer_open",
    "front_plate_contact",
]
CONTROLLERS = {
    "free_space": "ibvs_to_pregrasp",
    "front_plate_contact": "slide_down_to_handle",
    "handle_grasped": "grasp_and_pull",
    "drawer_open": "release_and_retreat",
}


def task_signatures(states=SEQUENCE_STATES):
    """(state, its FT model mean) for `states`, from the task file the node runs."""
    from online_behavior_selection.supervisor.params import resolve_task_file
    from online_behavior_selection.supervisor.task_spec import load_task

    task = load_task(resolve_task_file(rospy.get_param("/supervisor/task")))
    means = {state.name: state.ft_mean for state in task.states}
    return [(name, means[name]) for name in states]


def tool_load():
    """(mass, centre of mass, sensor-to-tool offset) as the supervisor's parameters say."""
    return (
        float(rospy.get_param("/supervisor/tool_mass")),
        np.asarray(rospy.get_param("/supervisor/tool_com"), float),
        np.asarray(rospy.get_param("/supervisor/sensor_to_tool"), float),
    )


def raw_reading(env_at_tool, R, tool):
    """Sensor reading (sensor frame, at the sensor origin) for an environment wrench, with the
    tool load the supervisor compensates (tool: mass, centre of mass, sensor-to-tool offset)."""
    mass, com, sensor_to_tool = tool
    f = np.asarray(env_at_tool[:3], float)
    tau_sensor = np.asarray(env_at_tool[3:], float) + np.cross(sensor_to_tool, f)
    f_g = mass * R.T @ np.array([0, 0, -9.81])
    return np.concatenate([f + f_g, tau_sensor + np.cross(com, f_g)])


class SupervisorFtSequence(unittest.TestCase):
    def setUp(self):
        self.beliefs, self.commands = [], []
        self.lock = threading.Lock()
        rospy.Subscriber("/supervisor/belief", Belief, self._on_belief, queue_size=1000)
        rospy.Subscriber("/supervisor/command", ControllerCommand, self._on_command, queue_size=100)
        self.diagnostics = []
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.diagnostics.append, queue_size=50)
        self.pub_w = rospy.Publisher("/fts/fts_states", Wrench, queue_size=100)
        self.pub_p = rospy.Publisher("/wam/pose", PoseStamped, queue_size=10)
        self.n = rospy.get_param("~samples_per_state", 150)
        self.tool = tool_load()
        self.filter_rate = float(rospy.get_param("/supervisor/filter_rate"))
        self.noise = rospy.get_param("~noise_std", 0.2)
        deadline = rospy.Time.now() + rospy.Duration(20)
        while self.pub_w.get_num_connections() == 0 and rospy.Time.now() < deadline:
            rospy.sleep(0.1)

    def _on_belief(self, msg):
        with self.lock:
            self.beliefs.append(msg)

    def _on_command(self, msg):
        with self.lock:
            self.commands.append(msg)

    def _publish(self, env, n, R, rng):
        pose = PoseStamped()
        # tool pointing along base x, x down: a rotation of -90 deg about y (quaternion)
        pose.pose.orientation.y, pose.pose.orientation.w = -np.sqrt(0.5), np.sqrt(0.5)
        rate = rospy.Rate(500)
        for _ in range(n):
            pose.header.stamp = rospy.Time.now()
            self.pub_p.publish(pose)
            noise = rng.normal(0, self.noise, 6) * [1, 1, 1, 0.1, 0.1, 0.1]
            v = raw_reading(env, R, self.tool) + noise
            w = Wrench()
            w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z = v
            self.pub_w.publish(w)
            rate.sleep()

    def test_map_follows_ft_sequence_and_commands_match(self):
        rng = np.random.default_rng(3)
        c, s = np.sqrt(0.5), -np.sqrt(0.5)
        # rotation matrix of the quaternion (0, s, 0, c): -90 deg about y
        R = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], float)
        assert np.isclose(c * c - s * s, 0)
        self._publish(np.zeros(6), 100, R, rng)  # tare
        marks = []
        sequence = task_signatures()
        for state, env in sequence:
            with self.lock:
                start = len(self.beliefs)
            self._publish(env, self.n, R, rng)
            rospy.sleep(0.2)
            with self.lock:
                marks.append((state, self.beliefs[start:]))
        # one belief per filter update: per sample, or per 1/filter_rate s of samples (500 Hz)
        per_segment = self.n * self.filter_rate / 500.0 if self.filter_rate > 0 else self.n
        for state, beliefs in marks:
            self.assertGreater(len(beliefs), per_segment // 2, f"too few beliefs during {state}")
            tail = beliefs[-max(2, len(beliefs) // 3) :]
            maps = {b.map_state for b in tail}
            self.assertEqual(maps, {state}, f"during {state} MAP was {maps}")
            for b in tail:
                self.assertAlmostEqual(sum(b.probabilities), 1.0, places=6)
                # In the 0.2 s pause after each segment the wrench goes stale: the supervisor
                # re-publishes its last belief marked stale, with the arm held.
                held = {"wrench", "pose"} & set(b.stale_inputs)
                expected = "hold" if held else CONTROLLERS[state]
                self.assertEqual(b.active_controller, expected)
        with self.lock:
            commands = list(self.commands)
        seqs = [m.sequence for m in commands]
        # The selection changes produce commands in the same order. Between two signatures the
        # low-passed wrench may cross a third state's model: the samples are stamped on receipt,
        # and on a loaded machine they arrive in bursts, so the filter moves through the values
        # between the two over many samples. Such a crossing may select that state briefly
        # (< 0.1 s); a selection that lasts is one of the sequence's.
        runs = []  # [controller, its first command's stamp, the next controller's] (no HOLDs)
        for m in commands:
            t = m.header.stamp.to_sec()
            if m.type != ControllerCommand.HOLD and (not runs or runs[-1][0] != m.controller):
                if runs:
                    runs[-1][2] = t
                runs.append([m.controller, t, None])
        lasting = [r[0] for r in runs if r[2] is None or r[2] - r[1] >= 0.1]
        changes = [n for i, n in enumerate(lasting) if i == 0 or n != lasting[i - 1]]
        self.assertEqual(changes, [CONTROLLERS[s] for s in SEQUENCE_STATES], f"runs {runs}")
        self.assertEqual(seqs, sorted(seqs))

    def test_stale_wrench_gives_hold(self):
        rng = np.random.default_rng(4)
        R = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], float)
        self._publish(np.zeros(6), 100, R, rng)
        rospy.sleep(0.6)  # wrench_timeout 0.1 s, command timer 10 Hz
        with self.lock:
            last = self.commands[-1]
        self.assertEqual(last.type, ControllerCommand.HOLD)
        self.assertIn("wrench", last.reason)

    def test_diagnostics_report_rates_and_rejections(self):
        rng = np.random.default_rng(5)
        R = np.array([[0, 0, -1], [0, 1, 0], [1, 0, 0]], float)
        w = Wrench()
        w.force.x = float("nan")
        for _ in range(3):
            self.pub_w.publish(w)  # rejected, counted
        self._publish(np.zeros(6), 1200, R, rng)  # 2.4 s at 500 Hz
        found = {}
        for arr in list(self.diagnostics):
            for st in arr.status:
                if "supervisor" in st.name:
                    found.update({kv.key: kv.value for kv in st.values})
        self.assertIn("wrench rate (Hz)", found)
        self.assertGreater(max(float(found["wrench rate (Hz)"]), 0), 100.0)
        self.assertGreaterEqual(int(found["wrench rejected (total)"]), 3)


if __name__ == "__main__":
    rospy.init_node("supervisor_ft_sequence_tester")
    rostest.rosrun("online_behavior_selection", "supervisor_ft_sequence", SupervisorFtSequence)
