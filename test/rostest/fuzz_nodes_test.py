#!/usr/bin/env python3
"""Node-level fuzzing: a fixed-seed stream of random and malformed Wrench, PoseStamped,
JointState, Image, CameraInfo, WrenchStamped and ControllerCommand messages into the running
supervisor and controller. Afterwards: both nodes are alive, no output carries NaN or Inf,
every belief is a normalised distribution, joint velocities stay within the limit, bad
commands hold with a reason, and the rejections are counted on /diagnostics.
"""

import math
import random
import sys
import threading
import time
import unittest
import xmlrpc.client

import rosgraph
import rospy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, Wrench, WrenchStamped
from online_behavior_selection.msg import Belief, ControllerCommand, ControllerState, RTJointVel
from sensor_msgs.msg import CameraInfo, Image, JointState

JOINTS = [f"wam_j{i}" for i in range(1, 8)]
SPECIALS = [0.0, -0.0, 1e-310, 1e30, -1e30, math.nan, math.inf, -math.inf]
FUZZ_SECONDS = 12.0


def finite(values):
    return all(math.isfinite(v) for v in values)


class NodeFuzz(unittest.TestCase):
    def setUp(self):
        self.rng = random.Random(8)
        self.lock = threading.Lock()
        self.beliefs, self.states, self.velocities, self.commands = [], [], [], []
        self.diagnostics = {}  # status name -> {key: value}
        rospy.Subscriber("/supervisor/belief", Belief, self._keep(self.beliefs), queue_size=1000)
        rospy.Subscriber(
            "/controller/state", ControllerState, self._keep(self.states), queue_size=1000
        )
        rospy.Subscriber(
            "/wam/jnt_vel_cmd", RTJointVel, self._keep(self.velocities), queue_size=5000
        )
        rospy.Subscriber(
            "/supervisor/command", ControllerCommand, self._keep(self.commands), queue_size=1000
        )
        rospy.Subscriber("/diagnostics", DiagnosticArray, self._on_diag, queue_size=100)
        self.pubs = {
            "wrench": rospy.Publisher("/fts/fts_states", Wrench, queue_size=100),
            "pose": rospy.Publisher("/wam/pose", PoseStamped, queue_size=100),
            "joints": rospy.Publisher("/wam/joint_states", JointState, queue_size=100),
            "image": rospy.Publisher("/camera/color/image_raw", Image, queue_size=10),
            "info": rospy.Publisher("/camera/color/camera_info", CameraInfo, queue_size=10),
            "tool_wrench": rospy.Publisher("/supervisor/wrench", WrenchStamped, queue_size=100),
            "command": rospy.Publisher("/supervisor/command", ControllerCommand, queue_size=10),
        }

    def _keep(self, store):
        def callback(msg):
            with self.lock:
                store.append(msg)

        return callback

    def _on_diag(self, msg):
        with self.lock:
            for s in msg.status:
                self.diagnostics[s.name] = {kv.key: kv.value for kv in s.values}

    # -- message generators (mostly plausible, often malformed) ---------------------------------
    def value(self, scale):
        return (
            self.rng.choice(SPECIALS)
            if self.rng.random() < 0.15
            else self.rng.uniform(-scale, scale)
        )

    def wrench(self):
        w = Wrench()
        w.force.x, w.force.y, w.force.z = (self.value(30.0) for _ in range(3))
        w.torque.x, w.torque.y, w.torque.z = (self.value(3.0) for _ in range(3))
        return w

    def pose(self):
        p = PoseStamped()
        p.header.stamp = rospy.Time.now()
        p.pose.position.x, p.pose.position.y, p.pose.position.z = 0.5, 0.0, 0.4
        q = p.pose.orientation
        if self.rng.random() < 0.6:
            q.w = 1.0
        else:
            q.x, q.y, q.z, q.w = (self.value(2.0) for _ in range(4))
        return p

    def joints(self):
        js = JointState()
        js.header.stamp = rospy.Time.now()
        js.name = list(JOINTS)
        js.position = [0.0, -1.0, 0.0, 2.0, 0.0, 0.5, 0.0]
        r = self.rng.random()
        if r < 0.15:
            js.name = js.name[: self.rng.randint(0, 6)]
        elif r < 0.3:
            js.position[self.rng.randrange(7)] = self.rng.choice([math.nan, math.inf])
        elif r < 0.4:
            self.rng.shuffle(js.name)  # valid: reordered by name
        elif r < 0.5:
            js.name = [n.upper() for n in js.name]
        return js

    def image(self):
        img = Image()
        img.header.stamp = rospy.Time.now()
        img.encoding = self.rng.choice(["rgb8", "bgr8", "mono8", "16UC1", "weird", ""])
        img.width, img.height = self.rng.randint(0, 64), self.rng.randint(0, 48)
        img.step = self.rng.choice([img.width * 3, 0, self.rng.randint(0, 400)])
        n = self.rng.choice([img.step * img.height, self.rng.randint(0, 5000)])
        img.data = bytes(self.rng.getrandbits(8) for _ in range(n))
        return img

    def info(self):
        ci = CameraInfo()
        ci.header.stamp = rospy.Time.now()
        ci.width, ci.height = self.rng.randint(0, 1000), self.rng.randint(0, 1000)
        ci.K = [self.value(600.0) for _ in range(9)]
        ci.P = [self.value(600.0) for _ in range(12)]
        return ci

    def tool_wrench(self):
        m = WrenchStamped()
        m.header.stamp = rospy.Time.now()
        m.header.frame_id = self.rng.choice(["wam/tool", "wam/tool", "", "world"])
        m.wrench = self.wrench()
        return m

    def command(self, sequence):
        c = ControllerCommand()
        c.header.stamp = rospy.Time.now()
        c.sequence = sequence
        c.controller = self.rng.choice(["fuzz", ""])
        c.type = self.rng.choice([0, 1, 2, 3, 3, 3, 7, 255])
        c.target_view = self.rng.choice(["", "pregrasp", "nowhere"])
        c.motion_direction.x, c.motion_direction.y, c.motion_direction.z = (
            self.value(1.0) for _ in range(3)
        )
        c.speed = self.value(0.1)
        c.desired_wrench = [self.value(10.0) for _ in range(6)]
        c.wrench_servo_axes = [self.rng.random() < 0.3 for _ in range(6)]
        c.stiffness = [self.value(400.0) for _ in range(6)]
        c.hand_inflation = self.value(1.5)
        return c

    # -- the test ------------------------------------------------------------------------------
    def test_malformed_inputs_are_survived_rejected_and_counted(self):
        deadline = time.monotonic() + 60.0
        while not all(p.get_num_connections() for k, p in self.pubs.items() if k != "command"):
            self.assertLess(time.monotonic(), deadline, "nodes did not subscribe")
            time.sleep(0.1)
        end = time.monotonic() + FUZZ_SECONDS
        k = 0
        rate = rospy.Rate(200)
        while time.monotonic() < end and not rospy.is_shutdown():
            self.pubs["wrench"].publish(self.wrench())
            self.pubs["pose"].publish(self.pose())
            self.pubs["joints"].publish(self.joints())
            self.pubs["tool_wrench"].publish(self.tool_wrench())
            if k % 20 == 0:
                self.pubs["image"].publish(self.image())
                self.pubs["info"].publish(self.info())
            if k % 40 == 0:
                self.pubs["command"].publish(self.command(10000 + k))
            k += 1
            rate.sleep()
        time.sleep(3.0)  # let the diagnostics (1 s period) catch up

        master = rosgraph.Master("/fuzz_nodes_test")
        for node in ("/supervisor", "/controller"):
            pid = xmlrpc.client.ServerProxy(master.lookupNode(node)).getPid("/fuzz_nodes_test")
            self.assertEqual(pid[0], 1, f"{node} does not answer")
        limit = float(rospy.get_param("/controller/max_joint_velocity"))
        with self.lock:
            self.assertTrue(self.beliefs, "the supervisor published no belief")
            for b in self.beliefs:
                self.assertTrue(finite(b.probabilities) and min(b.probabilities) >= 0.0)
                self.assertAlmostEqual(sum(b.probabilities), 1.0, places=6)
                self.assertIn(b.map_state, b.states)
            self.assertTrue(self.velocities, "the controller streamed no commands")
            for v in self.velocities:
                self.assertTrue(finite(v.velocities))
                self.assertLessEqual(max(abs(x) for x in v.velocities), limit + 1e-6)
            for s in self.states:
                self.assertTrue(finite(s.joint_velocities) and math.isfinite(s.error_norm))
                if s.holding:
                    self.assertTrue(s.hold_reason)
            self.assertTrue(
                any(s.hold_reason.startswith("bad command") for s in self.states),
                "no malformed command was refused",
            )
            for c in self.commands:
                if c.controller != "fuzz" and c.controller != "":  # the supervisor's own
                    self.assertTrue(finite(c.desired_wrench) and finite(c.stiffness))
            sup = next(v for n, v in self.diagnostics.items() if n.startswith("supervisor"))
            ctl = next(v for n, v in self.diagnostics.items() if n == "controller: inputs and tick")
        for key in ("wrench rejected (total)", "pose rejected (total)", "image rejected (total)"):
            self.assertGreater(int(sup[key]), 0, f"supervisor {key}")
        for key in (
            "joint_states rejected (total)",
            "wrench rejected (total)",
            "camera_info rejected (total)",
        ):
            self.assertGreater(int(ctl[key]), 0, f"controller {key}")
        rospy.loginfo(f"fuzz_nodes: supervisor {sup}; controller {ctl}")


if __name__ == "__main__":
    import rostest

    rospy.init_node("fuzz_nodes_test")
    rostest.rosrun("online_behavior_selection", "fuzz_nodes", NodeFuzz, sys.argv)
