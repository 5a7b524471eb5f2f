"""The Python side of the simulator's lockstep (doc/interfaces.md, Lockstep): one client for
every rospy node that takes part (the supervisor, the ball detector).

A step node acks each 500 Hz sample it has dealt with on /lockstep/ack (the sample's stamp); a
frame node acks each camera frame on /lockstep/frame_ack (the frame's stamp, and a seq of its
own meaning where the protocol gives one), and until its first frame says "ready" (stamp 0)
whenever it would miss no frame. Both publishers are synchronous (queue_size None): what a node
publishes for a sample is written to its subscribers' sockets before the ack is, so the ack
cannot overtake it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import rospy
from std_msgs.msg import Header

STEP_ACK_TOPIC = "/lockstep/ack"
FRAME_ACK_TOPIC = "/lockstep/frame_ack"
READY_PERIOD_S = 0.2  # wall time between "ready" frame acks before the first frame


class LockstepClient:
    """Acks for one node: `step` for /lockstep/ack, `frames` for /lockstep/frame_ack."""

    def __init__(self, step: bool = False, frames: bool = False):
        self.name = rospy.get_name()
        self._step = rospy.Publisher(STEP_ACK_TOPIC, Header, queue_size=None) if step else None
        self._frames = rospy.Publisher(FRAME_ACK_TOPIC, Header, queue_size=None) if frames else None

    @property
    def acks_steps(self) -> bool:
        return self._step is not None

    @property
    def acks_frames(self) -> bool:
        return self._frames is not None

    def ack_step(self, stamp: rospy.Time) -> None:
        """The sample of `stamp` is dealt with (its outputs already published)."""
        if self._step is not None:
            self._step.publish(Header(stamp=stamp, frame_id=self.name))

    def ack_frame(self, stamp: rospy.Time, seq: int = 0) -> None:
        """The frame of `stamp` is dealt with; seq as the protocol gives it for this node."""
        if self._frames is not None:
            self._frames.publish(Header(seq=seq, stamp=stamp, frame_id=self.name))

    def announce_ready(self, first_frame_seen: Callable[[], bool], ready: Callable[[], bool]):
        """Until `first_frame_seen()`, ack frame 0 every READY_PERIOD_S of wall time while
        `ready()` (subscribed, nothing that a frame needs missing). Wall-paced: sim time stands
        still until the simulator has heard from every lockstep node."""
        if self._frames is None:
            return

        def loop():
            while not rospy.is_shutdown() and not first_frame_seen():
                if ready():
                    self._frames.publish(Header(frame_id=self.name))
                time.sleep(READY_PERIOD_S)

        threading.Thread(target=loop, name="lockstep_ready", daemon=True).start()
