#!/usr/bin/env python3
"""rostest: the controller in lockstep mode acts as the simulator expects (doc/interfaces.md).

The test plays the simulator: publishes /clock, then a joint state and a wrench stamped with that
sim time, and waits for the controller's /lockstep/ack before advancing 2 ms. It checks one
velocity command per joint state, acks naming the node and carrying the processed stamp (and in
Header.seq the count of commands published), an ack also for a rejected (NaN) joint state,
holding once bad samples outlast the timeout, and resuming. As a lockstep frame node the
controller says "ready" (stamp 0 on /lockstep/frame_ack) once it has camera_info and acks every
colour frame by its stamp, rejected ones too. Its /diagnostics status carries input rates,
stale inputs, rejection counts and tick / IBVS frame timing.
"""

import threading
import time
import unittest

import numpy as np
import rospy
import rostest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import WrenchStamped
from online_behavior_selection.msg import ControllerCommand, ControllerState
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Header

JOINTS = [f"wam_j{i}" for i in range(1, 8)]
Q_WORKING = [0.0, 0.6, 0.0, 1.9, 0.0, -0.9, 0.0]
DT = 0.002
# diagnostic_updater names a status "<node name without the leading />: <task>"
DIAGNOSTIC_STATUS = "controller: inputs and tick"
DIAGNOSTIC_KEYS = [
    "joint_states rate (Hz)",
    "wrench rate (Hz)",
    "command rate (Hz)",
    "color_image rate (Hz)",
    "depth_image rate (Hz)",
    "stale inputs",
    "joint_states rejected (total)",
    "wrench rejected (total)",
    "images rejected (total)",
    "tick time mean (ms)",
    "tick time max (ms)",
    "ibvs frame time mean (ms)",
    "ibvs frame time max (ms)",
]
WIDTH, HEIGHT = 64, 48


def image(encoding, stamp, channels, dtype):
    msg = Image(height=HEIGHT, width=WIDTH, encoding=encoding)
    msg.header.stamp = stamp
    msg.header.frame_id = "camera_color_optical_frame"
    msg.step = WIDTH * channels * np.dtype(dtype).itemsize
    msg.data = np.full((HEIGHT, WIDTH, channels), 100, dtype).tobytes()
    return msg


class LockstepHarness(unittest.TestCase):
    """Plays the simulator: sim time, samples, and the acks it waits for."""

    def setUp(self):
        self.cond = threading.Condition()
        self.acks = []
        self.frame_acks = []
        self.diagnostics = []
        self.commands = 0
        self.state = None
        rospy.Subscriber("/lockstep/ack", Header, self.on_ack, queue_size=100)
        rospy.Subscriber("/lockstep/frame_ack", Header, self.on_frame_ack, queue_size=100)
        rospy.Subscriber("/diagnostics", DiagnosticArray, self.on_diagnostics, queue_size=10)
        self.info_pub = rospy.Publisher("/camera/color/camera_info", CameraInfo, queue_size=2)
        self.color_pub = rospy.Publisher("/camera/color/image_raw", Image, queue_size=2)
        self.depth_pub = rospy.Publisher(
            "/camera/aligned_depth_to_color/image_raw", Image, queue_size=2
        )
        rospy.Subscriber("/wam/jnt_vel_cmd", rospy.AnyMsg, self.on_command, queue_size=100)
        rospy.Subscriber("/controller/state", ControllerState, self.on_state, queue_size=10)
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=1)
        self.joint_pub = rospy.Publisher("/wam/joint_states", JointState, queue_size=10)
        self.wrench_pub = rospy.Publisher("/supervisor/wrench", WrenchStamped, queue_size=10)
        self.command_pub = rospy.Publisher(
            "/supervisor/command", ControllerCommand, queue_size=1, latch=True
        )
        self.sim_time = 1.0

    def on_ack(self, msg):
        with self.cond:
            self.acks.append(msg)
            self.cond.notify_all()

    def on_frame_ack(self, msg):
        with self.cond:
            self.frame_acks.append(msg)
            self.cond.notify_all()

    def on_diagnostics(self, msg):
        with self.cond:
            self.diagnostics.extend(s for s in msg.status if s.name == DIAGNOSTIC_STATUS)
            self.cond.notify_all()

    def wait_until(self, predicate, seconds, what):
        deadline = time.monotonic() + seconds
        with self.cond:
            while not predicate():
                remaining = deadline - time.monotonic()
                self.assertGreater(remaining, 0.0, f"timed out waiting for {what}")
                self.cond.wait(remaining)

    def on_command(self, _msg):
        with self.cond:
            self.commands += 1

    def on_state(self, msg):
        self.state = msg

    def step(self, position):
        """One simulator step: publish the samples of sim time t, wait for the ack of t."""
        t = rospy.Time.from_sec(self.sim_time)
        self.clock_pub.publish(Clock(clock=t))
        wrench = WrenchStamped()
        wrench.header.stamp = t
        wrench.header.frame_id = "wam/tool"
        self.wrench_pub.publish(wrench)
        js = JointState(name=JOINTS, position=position)
        js.header.stamp = t
        with self.cond:
            n_acks = len(self.acks)
        self.joint_pub.publish(js)
        deadline = time.monotonic() + 2.0
        with self.cond:
            while not any(a.stamp == t for a in self.acks[n_acks:]):
                remaining = deadline - time.monotonic()
                self.assertGreater(remaining, 0.0, f"no ack for sim time {self.sim_time:.3f}")
                self.cond.wait(remaining)
            ack = next(a for a in self.acks[n_acks:] if a.stamp == t)
        self.sim_time += DT
        return ack

    def start_impedance(self):
        cmd = ControllerCommand(sequence=1, state="approach", controller="forward")
        cmd.type = ControllerCommand.IMPEDANCE
        cmd.motion_direction.z = 1.0
        cmd.speed = 0.02
        cmd.header.stamp = rospy.Time.from_sec(self.sim_time)
        self.command_pub.publish(cmd)
        time.sleep(0.3)

    def wait_connected(self):
        deadline = time.monotonic() + 30.0
        while (
            self.joint_pub.get_num_connections() == 0 or self.clock_pub.get_num_connections() == 0
        ):
            self.assertLess(time.monotonic(), deadline, "controller did not subscribe")
            time.sleep(0.05)
        self.clock_pub.publish(Clock(clock=rospy.Time.from_sec(self.sim_time)))
        time.sleep(0.5)  # let the other subscriptions connect as well

    def start_stepping(self):
        """Connected, an impedance controller running, a few steps taken."""
        self.wait_connected()
        self.start_impedance()
        for _ in range(5):
            self.step(Q_WORKING)

    @staticmethod
    def camera_info():
        info = CameraInfo(width=WIDTH, height=HEIGHT)
        info.K = [50.0, 0.0, 32.0, 0.0, 50.0, 24.0, 0.0, 0.0, 1.0]
        return info

    def controller_ready(self):
        return any(a.stamp.is_zero() and a.frame_id == "/controller" for a in self.frame_acks)

    def wait_ready(self, each_round=lambda: None):
        """Publish camera_info (and whatever each_round sends) until the controller says
        "ready" (stamp 0 on /lockstep/frame_ack)."""
        info = self.camera_info()
        deadline = time.monotonic() + 20.0
        while True:
            self.info_pub.publish(info)
            each_round()
            with self.cond:
                if self.controller_ready():
                    return
            self.assertLess(time.monotonic(), deadline, "no 'ready' on /lockstep/frame_ack")
            time.sleep(0.1)


class LockstepTest(LockstepHarness):
    def test_one_command_and_ack_per_joint_state(self):
        self.wait_connected()
        cmd = ControllerCommand(sequence=1, state="approach", controller="forward")
        cmd.type = ControllerCommand.IMPEDANCE
        cmd.motion_direction.z = 1.0
        cmd.speed = 0.02
        cmd.header.stamp = rospy.Time.from_sec(self.sim_time)
        self.command_pub.publish(cmd)
        time.sleep(0.3)

        ack = self.step(Q_WORKING)
        self.assertEqual(ack.frame_id, "/controller")
        # Header.seq: commands published so far (one velocity per tick, and the hand now and
        # then), so the simulator can wait for those still in flight
        seqs = [self.step(Q_WORKING).seq for _ in range(50)]
        self.assertTrue(all(1 <= d <= 2 for d in np.diff(seqs)), seqs)
        # The command of that step travels on another connection than its ack and may land
        # after it: let it arrive before counting, or it is counted among the next 200.
        time.sleep(0.2)
        with self.cond:
            start_commands = self.commands
        steps = 200
        for _ in range(steps):
            self.step(Q_WORKING)
        time.sleep(0.3)
        with self.cond:
            self.assertEqual(self.commands - start_commands, steps)
        self.assertIsNotNone(self.state)
        self.assertFalse(self.state.holding, self.state.hold_reason)

        # Bad samples are acked, and past the 0.05 s timeout the controller holds.
        bad = list(Q_WORKING)
        bad[2] = float("nan")
        for _ in range(40):
            self.step(bad)
        time.sleep(0.2)
        self.step(bad)
        time.sleep(0.2)
        self.assertTrue(self.state.holding)
        self.assertIn("joint_states stale", self.state.hold_reason)

        for _ in range(30):
            self.step(Q_WORKING)
        time.sleep(0.2)
        self.step(Q_WORKING)
        time.sleep(0.2)
        self.assertFalse(self.state.holding, self.state.hold_reason)

    def test_frame_ready_and_frame_acks(self):
        self.start_stepping()
        self.wait_ready()  # ready = connected to both image topics and camera_info received

        # A good frame (no IBVS running: acked at once) and a rejected one are both acked.
        for encoding, channels in (("rgb8", 3), ("mono8", 1)):
            stamp = rospy.Time.from_sec(self.sim_time - DT)
            self.color_pub.publish(image(encoding, stamp, channels, np.uint8))
            self.depth_pub.publish(image("16UC1", stamp, 1, np.uint16))
            self.wait_until(
                lambda stamp=stamp: any(a.stamp == stamp for a in self.frame_acks),
                10.0,
                f"the frame ack of a {encoding} frame",
            )
            self.step(Q_WORKING)

    def test_diagnostics(self):
        self.wait_connected()
        self.start_impedance()
        bad = list(Q_WORKING)
        bad[0] = float("nan")
        self.step(bad)
        # keep sim time moving across a few 1 s (wall) diagnostics periods
        deadline = time.monotonic() + 4.0
        while time.monotonic() < deadline:
            self.step(Q_WORKING)
        self.wait_until(lambda: len(self.diagnostics) >= 2, 10.0, "controller /diagnostics")
        with self.cond:
            status = self.diagnostics[-1]
        values = {kv.key: kv.value for kv in status.values}
        self.assertEqual(status.hardware_id, "online_behavior_selection/controller")
        self.assertEqual(status.level, DiagnosticStatus.WARN)  # the image is stale
        self.assertTrue(status.message.startswith("stale: "), status.message)
        for key in DIAGNOSTIC_KEYS:
            self.assertIn(key, values, f"{key!r} missing from {sorted(values)}")
        self.assertGreater(float(values["joint_states rate (Hz)"]), 0.0, values)
        self.assertGreaterEqual(int(values["joint_states rejected (total)"]), 1, values)
        self.assertGreater(float(values["tick time max (ms)"]), 0.0, values)
        self.assertIn("image", values["stale inputs"])  # no camera here


class DetectionWaitTest(LockstepHarness):
    """With lockstep_detections_from (controller_lockstep_detections.test: /fake_detector,
    detection_wait_timeout 1 s), a frame is acked only once the detector has acked it and every
    detection set its ack's seq announced has arrived: detections and acks travel on different
    connections, and the tick after the frame must see them."""

    DETECTOR = "/fake_detector"

    def setUp(self):
        super().setUp()
        from online_behavior_selection.msg import BallDetections

        self.balls_pub = rospy.Publisher("/ball_detector/balls", BallDetections, queue_size=10)
        self.detector_ack_pub = rospy.Publisher("/lockstep/frame_ack", Header, queue_size=10)

    def controller_acked(self, stamp):
        return any(a.stamp == stamp and a.frame_id == "/controller" for a in self.frame_acks)

    def assert_not_acked_for(self, stamp, seconds, why):
        time.sleep(seconds)
        with self.cond:
            self.assertFalse(self.controller_acked(stamp), why)

    def frame(self):
        stamp = rospy.Time.from_sec(self.sim_time - DT)
        self.color_pub.publish(image("rgb8", stamp, 3, np.uint8))
        self.depth_pub.publish(image("16UC1", stamp, 1, np.uint16))
        return stamp

    def detector_ack(self, stamp, published):
        self.detector_ack_pub.publish(Header(seq=published, stamp=stamp, frame_id=self.DETECTOR))

    def balls(self, stamp):
        from online_behavior_selection.msg import BallDetections

        self.balls_pub.publish(BallDetections(header=Header(stamp=stamp)))

    def test_frame_acks_wait_for_the_detections(self):
        self.start_stepping()
        # Not ready before the detector has been heard on /lockstep/frame_ack (its acks could be
        # missed): camera_info and images alone, for a while.
        deadline = time.monotonic() + 2.0
        while time.monotonic() < deadline:
            self.info_pub.publish(self.camera_info())
            time.sleep(0.1)
        with self.cond:
            self.assertFalse(self.controller_ready(), "ready before the detector was heard")
        # the detector says "ready" (stamp 0) until its first frame
        self.wait_ready(lambda: self.detector_ack(rospy.Time(0), 0))

        # Frame 1: the detector's ack (one set announced) arrives before its detections.
        stamp = self.frame()
        self.assert_not_acked_for(stamp, 0.3, "acked before the detector acked the frame")
        self.detector_ack(stamp, 1)
        self.assert_not_acked_for(stamp, 0.3, "acked before the announced detections arrived")
        self.balls(stamp)
        self.wait_until(lambda: self.controller_acked(stamp), 0.9, "the ack after the detections")
        self.step(Q_WORKING)

        # Frame 2: nothing detected or published (a rejected image): the detector's ack alone.
        stamp = self.frame()
        self.assert_not_acked_for(stamp, 0.3, "acked before the detector acked the frame")
        self.detector_ack(stamp, 1)
        self.wait_until(lambda: self.controller_acked(stamp), 0.9, "the ack after the detector's")
        self.step(Q_WORKING)

        # Frame 3: a set announced never comes: acked after detection_wait_timeout, and counted.
        stamp = self.frame()
        self.detector_ack(stamp, 2)
        start = time.monotonic()
        self.wait_until(lambda: self.controller_acked(stamp), 5.0, "the ack after the timeout")
        self.assertGreater(time.monotonic() - start, 0.8)
        self.step(Q_WORKING)

        def counted():
            for status in reversed(self.diagnostics):
                values = {kv.key: kv.value for kv in status.values}
                key = "frame acks sent without detections (total)"
                if key in values:
                    return int(values[key]) >= 1
            return False

        deadline = time.monotonic() + 5.0
        while time.monotonic() < deadline and not counted():
            self.step(Q_WORKING)
        with self.cond:
            self.assertTrue(counted(), "the timed-out wait is not on /diagnostics")


if __name__ == "__main__":
    import sys

    rospy.init_node("controller_lockstep_test")
    if "--detections" in sys.argv:
        rostest.rosrun(
            "online_behavior_selection", "controller_lockstep_detections", DetectionWaitTest
        )
    else:
        rostest.rosrun("online_behavior_selection", "controller_lockstep", LockstepTest)
