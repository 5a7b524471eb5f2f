"""The simulator's side of the lockstep protocol (doc/interfaces.md, Lockstep), all of it.

Sim time: /clock, published before the samples it dates. Step acks: after the samples of t the
simulator waits until every lockstep node has acked t on /lockstep/ack and every command those
acks announce (Header.seq, counted per publishing process) has arrived. Frame acks: a camera
frame goes out after the step acks, and the next step waits until every frame node has acked
it on /lockstep/frame_ack. The start-up handshake repeats the t = 0 samples until every node
has acked (and every frame node said "ready"). Every wait is bounded by a wall-clock timeout;
what was given up is counted (diagnostics, ~lockstep_counts) and warned about, throttled.

Threads: the ack and command callbacks run on rospy's threads and only record, under
`ack_cond`; the waits run on the physics loop's thread.
"""

import math
import threading
import time

import rospy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Header

from online_behavior_selection.simulation.ros_helpers import SYNCHRONOUS, synchronous_publishers

COMMAND_WAIT = 0.25  # wall s to wait for commands an ack announced (normally microseconds)


def _callerid(msg):
    """Name of the process that published a received message (rospy's connection header)."""
    header = getattr(msg, "_connection_header", None) or {}
    return header.get("callerid", "")


class LockstepServer:
    """nodes: lockstep node names (step acks); frame_nodes: frame node names (frame acks, empty
    when realtime); dt: the physics step; every / clock_every: steps between ack waits and
    between /clock messages; timeout, startup_timeout: wall s; throttle: a WallThrottle."""

    def __init__(
        self, nodes, frame_nodes, dt, every, clock_every, timeout, startup_timeout, throttle
    ):
        # node names with or without the leading slash of the global namespace
        self.nodes = [n.lstrip("/") for n in nodes]
        self.frame_nodes = [n.lstrip("/") for n in frame_nodes]
        self.dt = dt
        self.every = every
        self.clock_every = clock_every
        self.timeout = timeout
        self.startup_timeout = startup_timeout
        self.throttle = throttle

        self.acks = {}  # lockstep node -> newest sample stamp it has acked
        # Commands received per publishing process (callerid), and per lockstep node the
        # (callerid, count) its newest ack says it had published: a step is applied only once
        # those commands are here (an ack and a command travel on different connections).
        self.commands_received = {}
        self.commands_announced = {}
        self.command_offset = {}  # callerid -> commands announced but never delivered
        self.command_resyncs = 0
        self.frame_acks = {}  # frame node -> newest frame stamp it has processed
        self.frame_ready = set()  # frame nodes connected to the camera, camera_info received
        self.frame_ack_timeouts = 0
        self.frame_absent = set()
        # Lockstep nodes that missed an ack deadline (dead, unloaded, or fed by a silenced
        # topic) are not waited for again until they ack a sample at least as new as the one they
        # missed (an ack of an older one, e.g. the supervisor's image ack, does not count): one
        # stall per fault, not per step. name -> stamp missed.
        self.absent = {}
        self.ack_cond = threading.Condition()
        self.lockstep_timeouts = 0
        self._noted_counts = None  # the ~lockstep_counts last set

        with synchronous_publishers():
            self.pub_clock = rospy.Publisher("/clock", Clock, **SYNCHRONOUS)
        rospy.Subscriber("/lockstep/ack", Header, self._on_ack, queue_size=100, tcp_nodelay=True)
        rospy.Subscriber(
            "/lockstep/frame_ack", Header, self._on_frame_ack, queue_size=100, tcp_nodelay=True
        )

    # -- sim time ----------------------------------------------------------------------------
    def publish_clock(self, stamp):
        self.pub_clock.publish(Clock(clock=stamp))

    def clock_due(self, t):
        """Whether the samples of t go out with a /clock (every ~clock_period of sim time)."""
        return round(t / self.dt) % self.clock_every == 0

    # -- callbacks (rospy's threads) ---------------------------------------------------------
    def count_command(self, msg):
        """A command (joint velocities, inflation) arrived: the driver interface calls this for
        each, so that a step can wait for the commands an ack announced."""
        caller = _callerid(msg)
        with self.ack_cond:
            self.commands_received[caller] = self.commands_received.get(caller, 0) + 1
            self.ack_cond.notify_all()

    def _on_ack(self, msg):
        with self.ack_cond:
            stamp = msg.stamp.to_sec()
            name = msg.frame_id.lstrip("/")
            if stamp >= self.acks.get(name, -math.inf):
                self.acks[name] = stamp
                caller = _callerid(msg)
                previous = self.commands_announced.get(name)
                if previous and previous[0] == caller and msg.seq < previous[1]:
                    # a restarted process counts from 0 again: take its count as delivered
                    received = self.commands_received.get(caller, 0)
                    self.command_offset[caller] = msg.seq - received
                self.commands_announced[name] = (caller, msg.seq)
            if name in self.absent and stamp >= self.absent[name] - 1e-9:
                del self.absent[name]
                rospy.loginfo(f"wam_sim: lockstep node {name} acks again")
            self.ack_cond.notify_all()

    def _on_frame_ack(self, msg):
        with self.ack_cond:
            name = msg.frame_id.lstrip("/")
            if msg.stamp.is_zero():  # "ready": subscribed to the camera, camera_info received
                self.frame_ready.add(name)
            else:
                self.frame_acks[name] = max(msg.stamp.to_sec(), self.frame_acks.get(name, 0.0))
                self.frame_absent.discard(name)
            self.ack_cond.notify_all()

    # -- the waits (the physics loop's thread) -----------------------------------------------
    def after_step(self, t, frames, publish_frame):
        """Lockstep at the end of the step to t: wait for the step acks of t (every `every`
        steps, and whenever a frame is due), then publish each due frame and wait for its frame
        acks, so that its results (IBVS features, ball detections, vision evidence) are used
        from the samples of t + dt on, whatever the load."""
        if frames or round(t / self.dt) % self.every == 0:
            self._wait_for_acks(t)
        for frame in frames:
            publish_frame(frame)
            if self.frame_nodes:
                self._wait_for_frame_acks(frame.stamp)
        self._note_lockstep_counts()

    def _wait_until(self, timeout, pending, on_timeout):
        """Wait on ack_cond until pending() (called under the lock) returns nothing: True. After
        `timeout` wall seconds, on_timeout(what was still pending) and False."""
        deadline = time.monotonic() + timeout
        with self.ack_cond:
            while not rospy.is_shutdown():
                missing = pending()
                if not missing:
                    return True
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    on_timeout(missing)
                    return False
                self.ack_cond.wait(min(remaining, 0.05))
        return False

    def _wait_for_acks(self, t):
        if not self.nodes:
            return

        def late():
            return [
                n
                for n in self.nodes
                if n not in self.absent and self.acks.get(n, -math.inf) < t - 1e-9
            ]

        def give_up(nodes):
            self.lockstep_timeouts += 1
            self.absent.update(dict.fromkeys(nodes, t))
            self.throttle.warn(
                "ack",
                f"wam_sim: lockstep ack timeout at t={t:.3f} s from {nodes} "
                f"({self.lockstep_timeouts} so far)",
            )

        if self._wait_until(self.timeout, late, give_up):
            self._wait_for_commands(t)

    def _wait_for_commands(self, t):
        """Wait until the commands each acking node published before its ack have arrived
        (Header.seq of an ack = commands its process has published so far). Messages published
        before the simulator was connected never arrive: after COMMAND_WAIT the shortfall is
        accepted once (counted as a resync) instead of stalling every step."""

        def short():
            missing = {}
            for caller, announced in self.commands_announced.values():
                have = self.commands_received.get(caller, 0)
                have += self.command_offset.get(caller, 0)
                if have < announced:
                    missing[caller] = announced - have
                elif have > announced:
                    # More than announced: a latched message replayed on connection (counted
                    # once by its publisher). A node publishes nothing between its ack and
                    # the next step, so re-base, or the surplus would hide a late command.
                    self.command_offset[caller] = self.command_offset.get(caller, 0) - (
                        have - announced
                    )
            return missing

        def resync(missing):
            for caller, count in missing.items():
                self.command_offset[caller] = self.command_offset.get(caller, 0) + count
            self.command_resyncs += 1
            self.throttle.warn(
                "cmd",
                f"wam_sim: t={t:.3f} s: {missing} announced commands never arrived "
                f"(published before the simulator connected?); not waiting for them",
            )

        self._wait_until(COMMAND_WAIT, short, resync)

    def _wait_for_frame_acks(self, stamp_sec):
        """Block until every frame node has processed the frame stamped stamp_sec. A node that
        misses the deadline is not waited for again until it acks a frame (one stall per fault)."""

        def late():
            return [
                n
                for n in self.frame_nodes
                if n not in self.frame_absent
                and self.frame_acks.get(n, -math.inf) < stamp_sec - 1e-9
            ]

        def give_up(nodes):
            self.frame_ack_timeouts += 1
            self.frame_absent.update(nodes)
            self.throttle.warn(
                "frame_ack",
                f"wam_sim: frame ack timeout for the frame of t={stamp_sec:.3f} s from "
                f"{nodes} ({self.frame_ack_timeouts} so far)",
            )

        self._wait_until(self.timeout, late, give_up)

    def handshake(self, stamp, publish_samples, frames, also_late=list):
        """Repeat the t = 0 samples (publish_samples(), after the /clock of `stamp`) until every
        lockstep node has acked them and, with a camera (`frames`), every frame node has said it
        is ready (stamp 0 on /lockstep/frame_ack), so that nodes which connect late do not miss
        the first sample or frame; also_late() names anything else the start waits for.
        Bounded by the startup timeout: then it starts without them, with a warning."""
        deadline = time.monotonic() + self.startup_timeout
        while not rospy.is_shutdown():
            self.publish_clock(stamp)
            publish_samples()
            with self.ack_cond:
                late = [n for n in self.nodes if n not in self.acks]
                if frames:
                    late += [f"{n} (frames)" for n in self.frame_nodes if n not in self.frame_ready]
                late += also_late()
                if not late:
                    return
                if time.monotonic() > deadline:
                    rospy.logwarn(f"wam_sim: starting without acks from {late}")
                    self.frame_absent.update(set(self.frame_nodes) - self.frame_ready)
                    return
                self.ack_cond.wait(0.1)

    # -- what was given up -------------------------------------------------------------------
    def counts(self):
        return {
            "lockstep_timeouts": self.lockstep_timeouts,
            "frame_ack_timeouts": self.frame_ack_timeouts,
            "command_resyncs": self.command_resyncs,
        }

    def _note_lockstep_counts(self):
        """~lockstep_counts (parameter): every wait the simulator gave up or re-based, set as
        it changes (rare), so an episode's record can say whether lockstep held throughout (a
        give-up lets the machine's load into the outcome). Outside the ack lock."""
        counts = self.counts()
        if counts == self._noted_counts:
            return
        self._noted_counts = counts
        rospy.set_param("~lockstep_counts", counts)
