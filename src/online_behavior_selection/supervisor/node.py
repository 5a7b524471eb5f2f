"""rospy wrapper around SupervisorCore: topics in, Belief and ControllerCommand out.

Threads: rospy runs each subscription's callback on its own thread. The wrench callback owns
the filter (one update per filter cycle, by default per sample). The image callback classifies
on its thread and hands the result over under `_lock`, which is held only for the hand-over
and the filter update itself, never across the classification. The operator's services and
dynamic_reconfigure run on threads of their own too and change the gate, the filter and the
parameters under the same lock, so a change lands between two updates, never inside one.
"""

from __future__ import annotations

import collections
import sys
import threading
import time
import warnings

import diagnostic_updater
import numpy as np
import rospy
from diagnostic_msgs.msg import DiagnosticStatus
from dynamic_reconfigure.server import Server as ReconfigureServer
from geometry_msgs.msg import PoseStamped, Wrench, WrenchStamped
from sensor_msgs.msg import Image
from std_srvs.srv import Trigger, TriggerResponse

from online_behavior_selection.cfg import SupervisorConfig
from online_behavior_selection.msg import Belief, ControllerCommand
from online_behavior_selection.srv import (
    OperatorRequest,
    OperatorRequestResponse,
    StateRequest,
    StateRequestResponse,
)

from ..common.geometry import quaternion_to_matrix
from ..common.images import ImageError
from ..common.images import image_to_bgr as decode_bgr
from ..lockstep_client import LockstepClient
from .core import SupervisorCore, command_fields, hold_fields
from .hmm import transition_matrix
from .operator import OperatorGate
from .params import (
    RECONFIGURABLE,
    ParameterError,
    check_self_probability,
    read_parameters,
    reconfigured,
    resolve_package_path,
)
from .task_spec import TaskFileError, load_task
from .wrench_processing import CycleAverager, WrenchPreprocessor

# Lockstep publishes synchronously (queue_size=None) on purpose; rospy warns about it.
warnings.filterwarnings("ignore", message="The publisher should be created with an explicit")


def image_to_bgr(msg: Image):
    """sensor_msgs/Image -> HxWx3 uint8 BGR, or None with the reason it cannot be read."""
    try:
        return decode_bgr(msg), None
    except ImageError as exc:
        return None, str(exc)


# A stale image only removes vision evidence; any other stale input means HOLD.
EVIDENCE_ONLY_INPUTS = ("image",)


def inputs_that_hold(stale):
    """The stale inputs that stop the arm."""
    return [s for s in stale if s not in EVIDENCE_ONLY_INPUTS]


class SupervisorNode:
    def __init__(self):
        try:
            self.params = read_parameters(
                lambda key, default: rospy.get_param("~" + key, default), rospy.get_name() + "/"
            )
            self.task = load_task(self.params.task_file)
            check_self_probability(
                self.params.self_probability, len(self.task.states), rospy.get_name() + "/"
            )
            self.vision = self._load_vision()
        except (ParameterError, TaskFileError) as exc:
            rospy.logfatal(str(exc))
            raise SystemExit(1) from None
        p = self.params
        self.core = SupervisorCore(
            self.task,
            p.method,
            vision_classes=self.vision.classes if self.vision else None,
            margin=p.reactive_margin,
            min_dwell=p.reactive_min_dwell,
            confirmations=p.linear_confirmations,
            window=p.linear_window,
        )
        if p.self_probability > 0.0:
            self.core.filter.set_transition(
                transition_matrix(len(self.task.states), p.self_probability)
            )
        self.operator = OperatorGate(self.core.state_names, p.autonomy, p.confirm_timeout)
        self._running_index = None  # the state whose controller the last command runs
        self._reconfigure_status = "none yet"
        self.wrench_proc = WrenchPreprocessor.from_params(p)
        self.cycle = CycleAverager(1.0 / p.filter_rate if p.filter_rate > 0 else 0.0)
        self._lock = threading.Lock()
        self._R_base_tool = None
        self._last = {"wrench": None, "pose": None, "image": None}
        self._rejected = {"wrench": 0, "pose": 0, "image": 0}
        self._received = {"wrench": 0, "pose": 0, "image": 0}
        self._update_seconds = []  # wall time of each filter update since the last report
        self._image_pending_stamp = None  # stamp of a received image not yet classified
        self._wrench_done_stamp = None
        self._filtered_stamp = None  # newest sample stamp filtered (with a pose)
        self._sim_time = bool(rospy.get_param("/use_sim_time", False))
        self._last_decision = None
        self._last_gated = None
        self._command_msg = None

        # Lockstep: what the controller uses (command, wrench) is written to its socket before
        # the ack is (queue_size None = synchronous publish; a queue has a thread of its own
        # per connection, and the ack could overtake the command).
        queue = {"queue_size": None} if p.lockstep else {"queue_size": 20}
        # also synchronous in lockstep: a queued publisher hands every message to a thread of
        # its own, one more wake-up per 500 Hz sample for a topic nobody waits on
        self.pub_belief = rospy.Publisher("~belief", Belief, **queue)
        self.pub_command = rospy.Publisher(
            "~command", ControllerCommand, latch=True, queue_size=None if p.lockstep else 5
        )
        self.pub_wrench = rospy.Publisher("~wrench", WrenchStamped, **queue)
        # a step node of the simulator's lockstep, and a frame node when it classifies images
        self.lockstep = LockstepClient(
            step=p.lockstep, frames=p.lockstep and self.vision is not None
        )
        self._poses = collections.deque(maxlen=50)  # lockstep: (stamp, R) of recent poses
        self._pose_cond = threading.Condition()
        self._pose_absent = False  # lockstep: a pose wait timed out; no waiting until one comes
        self._images_seen = 0
        rospy.Service("~tare", Trigger, self._on_tare)
        rospy.Service("~pin_state", StateRequest, self._operator_service(self.operator.pin))
        rospy.Service("~confirm", StateRequest, self._operator_service(self.operator.confirm))
        rospy.Service("~release", OperatorRequest, self._operator_service(self.operator.release))
        rospy.Service("~pause", OperatorRequest, self._operator_service(self.operator.pause))
        rospy.Service("~resume", OperatorRequest, self._operator_service(self.operator.resume))
        self._publish_hold("waiting for wrench and pose")

        rospy.Subscriber(p.pose_topic, PoseStamped, self._on_pose, queue_size=5, tcp_nodelay=True)
        wrench_type = WrenchStamped if p.wrench_type == "stamped" else Wrench
        rospy.Subscriber(
            p.wrench_topic, wrench_type, self._on_wrench, queue_size=50, tcp_nodelay=True
        )
        if self.vision is not None:
            # queue 1 + big buffer: always classify the newest image, drop the backlog
            self._image_sub = rospy.Subscriber(
                p.image_topic,
                Image,
                self._on_image,
                queue_size=1,
                buff_size=2**24,
                tcp_nodelay=True,
            )
            self.lockstep.announce_ready(
                lambda: self._images_seen > 0, lambda: self._image_sub.get_num_connections() > 0
            )
        self._command_timer = rospy.Timer(rospy.Duration(1.0 / p.command_rate), self._on_timer)
        self._diag = diagnostic_updater.Updater()
        self._diag.setHardwareID("online_behavior_selection/supervisor")
        self._diag.add("inputs and filter", self._diagnose)
        self._diag_counts = (dict(self._received), rospy.get_time())
        rospy.Timer(rospy.Duration(1.0), lambda _e: self._diag.update())
        # last: the server calls _on_reconfigure at once with the values on the parameter
        # server, which read_parameters has already checked
        self._reconfigure = ReconfigureServer(SupervisorConfig, self._on_reconfigure)
        rospy.loginfo(
            "supervisor: task %s (%d states), method %s, vision %s",
            self.task.task,
            len(self.task.states),
            p.method,
            "on" if self.vision else "off (FT only)",
        )

    def _load_vision(self):
        path = self.params.vision_model or self.task.vision_model
        if not path:
            return None
        from online_behavior_selection.vision.classifier import VisionModel, VisionModelError

        try:
            model = VisionModel.load(str(resolve_package_path(path)))
            model.check_classes(self.task.vision_classes, self.task.path)
        except VisionModelError as exc:
            raise TaskFileError(str(exc)) from None
        return model

    # -- inputs -------------------------------------------------------------------------------
    def _on_pose(self, msg: PoseStamped):
        q = msg.pose.orientation
        try:
            R = quaternion_to_matrix(q.x, q.y, q.z, q.w)
        except ValueError as exc:
            self._reject("pose", f"{self.params.pose_topic}: {exc}")
            return
        self._R_base_tool = R
        if self.params.lockstep:
            with self._pose_cond:
                self._poses.append((msg.header.stamp, R))
                self._pose_absent = False
                self._pose_cond.notify_all()
        self._last["pose"] = self._sample_time(msg.header.stamp)
        self._received["pose"] += 1

    def _on_wrench(self, msg):
        # Header stamps are kept as rospy.Time: a float round trip truncates nanoseconds, and
        # the simulator's lockstep compares ack stamps exactly.
        # On sim time a zero stamp is the simulation's t = 0 (the simulator's first samples), a
        # sample stamp like any other; on the wall clock it means "not stamped".
        sample_stamped = self.params.wrench_type == "stamped" and (
            self._sim_time or not msg.header.stamp.is_zero()
        )
        if sample_stamped:
            stamp_ros, w = msg.header.stamp, msg.wrench
        else:
            stamp_ros = rospy.Time.now()
            w = msg.wrench if self.params.wrench_type == "stamped" else msg
        stamp = stamp_ros.to_sec()
        if self._already_filtered(stamp_ros, sample_stamped):
            self._ack(self._wrench_done_stamp)
            return
        raw = [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]
        self._last["wrench"] = self._sample_time(stamp_ros)
        self._received["wrench"] += 1
        t_start = time.perf_counter()
        R = self._pose_at(stamp_ros) if self.params.lockstep else self._R_base_tool
        if R is None:
            problem = self.wrench_proc.check_reading(raw)
            if problem is not None:
                self._reject("wrench", f"{self.params.wrench_topic}: {problem}")
            if self.params.lockstep and not self._poses:
                # start-up: no pose yet; unacked, the simulator repeats the t = 0 samples until
                # this node has a pose, so filtering starts at t = 0 in every run
                return
            self._ack_wrench(stamp_ros)
            return
        self._filtered_stamp = stamp_ros
        with self._lock:
            env = self.wrench_proc.process(raw, R, stamp)
            rejection = self.wrench_proc.last_rejection
            decision = None
            if env is None:
                self.cycle.reset()  # taring: the next cycle starts with the first tared sample
            else:
                cycle_mean = self.cycle.add(env, stamp)
                if cycle_mean is not None:
                    decision = self.core.update(cycle_mean, stamp)
                    self._last_decision = decision
                    self._update_seconds.append(time.perf_counter() - t_start)
        if rejection is not None:
            self._reject("wrench", f"{self.params.wrench_topic}: {rejection}")
        elif env is not None:
            # every sample: the nodelet force-servoes on this topic at the FT rate
            self._publish_wrench(env, stamp_ros)
            if decision is not None:
                self._publish_decision(decision, stamp_ros)
        else:
            self._publish_hold("taring the FT sensor", stamp_ros)
        self._ack_wrench(stamp_ros)

    def _on_image(self, msg: Image):
        self._image_pending_stamp = (
            msg.header.stamp if not msg.header.stamp.is_zero() else rospy.Time.now()
        )
        self._received["image"] += 1
        img, problem = image_to_bgr(msg)
        log_proba = None
        if problem is None:
            log_proba = self.vision.predict_log_proba(img)
            problem = None if log_proba is not None else self.vision.last_rejection
        if problem is not None:
            self._reject("image", f"{self.params.image_topic}: {problem}")
        else:
            self._last["image"] = self._sample_time(msg.header.stamp)
        with self._lock:
            self.core.add_vision_evidence(log_proba)
        self._image_pending_stamp = None
        self._images_seen += 1
        self.lockstep.ack_frame(msg.header.stamp)  # the next filter update will use this evidence
        if self._wrench_done_stamp is not None:
            self._ack(self._wrench_done_stamp)

    def _already_filtered(self, stamp, sample_stamped: bool) -> bool:
        """A sample whose stamp is not newer than the newest filtered one: a repeat, filtered
        once. The simulator repeats its t = 0 samples until every lockstep node has acked, and
        bags of it hold the repeats; filtered (and tared over) each time, they made the start
        depend on how many there were, and a tare over 50 copies of the t = 0 reading left a
        6 N bias on a replay outside lockstep. In every mode for sample stamps; receipt stamps
        (an unstamped stream) only in lockstep, where the clock is the simulator's step: outside
        it two readings may arrive at one clock tick, and are two readings."""
        if self._filtered_stamp is None or not (sample_stamped or self.params.lockstep):
            return False
        return stamp <= self._filtered_stamp

    def _pose_at(self, stamp):
        """Lockstep: the pose of the same sample as the wrench. It travels on another connection
        and may arrive a little later, so wait for it (bounded; a silenced pose topic costs one
        wait, not one per sample); the newest older pose otherwise."""
        with self._pose_cond:
            if not self._pose_absent:
                ok = self._pose_cond.wait_for(
                    lambda: self._poses and self._poses[-1][0] >= stamp, timeout=1.0
                )
                self._pose_absent = not ok
            for pose_stamp, R in reversed(self._poses):
                if pose_stamp <= stamp:
                    return R
        return None

    def _reject(self, what, text):
        self._rejected[what] += 1
        rospy.logwarn_throttle(2.0, f"supervisor: rejected ({self._rejected[what]} so far): {text}")

    def _diagnose(self, stat):
        counts, t_prev = self._diag_counts
        now = rospy.get_time()
        dt = max(now - t_prev, 1e-9)
        self._diag_counts = (dict(self._received), now)
        stale = self.stale_inputs()
        hard = inputs_that_hold(stale)
        level = (
            DiagnosticStatus.ERROR
            if hard
            else (DiagnosticStatus.WARN if stale else DiagnosticStatus.OK)
        )
        stat.summary(level, f"stale: {', '.join(stale)}" if stale else "inputs fresh")
        for k in self._received:
            stat.add(f"{k} rate (Hz)", f"{(self._received[k] - counts[k]) / dt:.1f}")
            stat.add(f"{k} rejected (total)", str(self._rejected[k]))
        times, self._update_seconds = self._update_seconds, []
        if times:
            stat.add("update time p50 (ms)", f"{1e3 * float(np.median(times)):.3f}")
            stat.add("update time max (ms)", f"{1e3 * max(times):.3f}")
        d = self._last_decision
        stat.add("MAP state", self.core.state_names[d.map_index] if d else "none yet")
        stat.add("command", self._command_msg.controller if self._command_msg else "none")
        gate = self.operator
        stat.add("autonomy", gate.autonomy)
        stat.add("operator", self._operator_text())
        stat.add("last reconfigure", self._reconfigure_status)
        return stat

    def _operator_text(self):
        g = self._last_gated
        if g is None or not g.mode:
            return "autonomous"
        return f"{g.mode} {g.state} ({g.source})".replace("  ", " ")

    # -- the operator ---------------------------------------------------------------------------
    def _operator_service(self, request):
        """A service handler around one OperatorGate request; the reply says what was done."""

        def handle(req):
            who = req.requested_by or req._connection_header.get("callerid", "unknown")
            args = (req.state, who) if hasattr(req, "state") else (who,)
            with self._lock:
                ok, message = request(*args)
            (rospy.loginfo if ok else rospy.logwarn)(f"supervisor: {message}")
            reply = StateRequestResponse if hasattr(req, "state") else OperatorRequestResponse
            return reply(success=ok, message=message)

        return handle

    def _on_reconfigure(self, config, _level):
        """dynamic_reconfigure: validate as at start-up, apply between two updates, or refuse
        the whole change (every value stays as it was) with the reason."""
        changes = {k: config[k] for k in RECONFIGURABLE}
        old = self.params
        try:
            new = reconfigured(old, changes, len(self.task.states), rospy.get_name() + "/")
            OperatorGate(self.core.state_names, new.autonomy, new.confirm_timeout)  # checks
        except (ParameterError, ValueError) as exc:
            self._reconfigure_status = f"refused: {exc}"
            rospy.logerr(f"supervisor: reconfigure refused: {exc}")
            for k in RECONFIGURABLE:
                config[k] = getattr(old, k)
            return config
        changed = [k for k in RECONFIGURABLE if getattr(new, k) != getattr(old, k)]
        if not changed:
            return config
        with self._lock:
            self._apply(new, changed)
        text = ", ".join(f"{k} {getattr(old, k)!r} -> {getattr(new, k)!r}" for k in changed)
        self._reconfigure_status = f"accepted: {text}"
        rospy.loginfo(f"supervisor: reconfigured: {text}")
        return config

    def _apply(self, p, changed):
        """Hand validated parameters to the filter, selector, preprocessing and gate (under
        the lock: the next update is the first to use them)."""
        self.params = p
        if "self_probability" in changed:
            k = len(self.task.states)
            A = (
                transition_matrix(k, p.self_probability)
                if p.self_probability
                else self.task.transition
            )
            self.core.filter.set_transition(A)
        self.core.selector.configure(
            margin=p.reactive_margin,
            min_dwell=p.reactive_min_dwell,
            confirmations=p.linear_confirmations,
            window=p.linear_window,
        )
        if "filter_rate" in changed:  # a cycle of the old length is not averaged on
            self.cycle = CycleAverager(1.0 / p.filter_rate if p.filter_rate > 0 else 0.0)
        self.wrench_proc.lowpass_cutoff_hz = p.lowpass_cutoff_hz
        self.operator.configure(p.autonomy, p.confirm_timeout)
        if "command_rate" in changed:
            self._command_timer.shutdown()
            self._command_timer = rospy.Timer(rospy.Duration(1.0 / p.command_rate), self._on_timer)

    def _on_tare(self, _req):
        with self._lock:
            self.wrench_proc.request_tare()
        return TriggerResponse(
            success=True, message=f"taring over {self.params.tare_samples} samples"
        )

    # -- outputs ------------------------------------------------------------------------------
    def _sample_time(self, stamp):
        """When an input was last fresh, for stale_inputs. Lockstep: the sample's stamp (sim
        time). The clock at receipt is not: /clock travels on its own connection and lags under
        load, so a sample received while it lagged looked older than it was, and a timer tick
        after the clock caught up declared the FT stream stale and held for a tick (drawer
        linear seed 1: a 2 ms HOLD at 41.57 s in one run and not in another).
        Otherwise the receipt time (the stamps of a real robot come from other clocks)."""
        if self.params.lockstep and not stamp.is_zero():
            return stamp.to_sec()
        return rospy.get_time()

    def stale_inputs(self):
        now = rospy.get_time()
        p = self.params
        limits = {"wrench": p.wrench_timeout, "pose": p.pose_timeout}
        if self.vision is not None:
            limits["image"] = p.image_timeout
        return [
            k for k, lim in limits.items() if self._last[k] is None or now - self._last[k] > lim
        ]

    def _publish_decision(self, d, stamp_ros):
        stale = self.stale_inputs()
        stale = [s for s in stale if s != "wrench"]  # this sample is fresh by definition
        names = self.core.state_names
        b = Belief()
        b.header.stamp = stamp_ros
        b.task, b.method, b.states = self.task.task, self.params.method, names
        b.probabilities = d.belief.tolist()
        b.ft_log_likelihood = d.ft_log_likelihood.tolist()
        b.vision_log_likelihood = d.vision_log_likelihood.tolist()
        b.map_state = names[d.map_index]
        hard_stale = inputs_that_hold(stale)
        gated = self.operator.gate(d.selected_index, d.stamp)
        self._last_gated = gated
        run = gated.run_index
        spec = self.task.states[run].controller if run is not None else None
        b.active_controller = "hold" if hard_stale or spec is None else spec.name
        b.stale_inputs = stale
        b.autonomy = self.operator.autonomy
        b.operator_mode, b.operator_state, b.operator_source = gated.mode, gated.state, gated.source
        self.pub_belief.publish(b)
        self._last_belief = b
        if hard_stale:
            self._publish_hold(f"stale input: {', '.join(hard_stale)}", stamp_ros)
        elif run is None:
            self._publish_hold(gated.hold_reason, stamp_ros)
        elif run != self._running_index or self._command_msg is None or self._command_msg.type == 0:
            # stamped with the FT sample decided on: switch latency is measured from it, and in
            # lockstep the controller uses a command from the tick after that sample on
            if not d.changed:  # a change the operator made, not the selector
                self.core.sequence += 1
            self._publish_command(command_fields(spec, names[run]), self.core.sequence, stamp_ros)
            self._running_index = run

    def _publish_wrench(self, env, stamp_ros):
        m = WrenchStamped()
        m.header.stamp = stamp_ros
        m.header.frame_id = self.params.tool_frame
        f, t = m.wrench.force, m.wrench.torque
        f.x, f.y, f.z, t.x, t.y, t.z = (float(v) for v in env)
        self.pub_wrench.publish(m)

    def _publish_hold(self, reason, stamp=None):
        if self._command_msg is not None and self._command_msg.type == 0:
            if self._command_msg.reason == reason:
                return
        self._publish_command(hold_fields(reason), self.core.sequence + 1, stamp)
        self.core.sequence += 1
        self.core.selected = None  # the next valid decision counts as a change
        self._running_index = None

    def _publish_command(self, fields, sequence, stamp=None):
        m = ControllerCommand()
        m.header.stamp = stamp if stamp is not None else rospy.Time.now()
        m.sequence = sequence
        for key, value in fields.items():
            if key in ("motion_direction", "target_offset"):
                vector = getattr(m, key)  # geometry_msgs/Vector3
                vector.x, vector.y, vector.z = value
            else:
                setattr(m, key, list(value) if isinstance(value, tuple) else value)
        self._command_msg = m
        self.pub_command.publish(m)

    def _on_timer(self, _event):
        # Steady low-rate repeat for late joiners and watchdogs; also where stale FT is noticed,
        # since a silent wrench topic produces no callbacks.
        stale = inputs_that_hold(self.stale_inputs())
        if stale:
            self._publish_hold(f"stale input: {', '.join(stale)}")
            # no wrench, no belief update: repeat the last belief so its stale_inputs and
            # active_controller show why the arm holds
            last = getattr(self, "_last_belief", None)
            if last is not None:
                last.header.stamp = rospy.Time.now()
                last.stale_inputs = self.stale_inputs()
                last.active_controller = "hold"
                self.pub_belief.publish(last)
        elif self._command_msg is not None:
            self._command_msg.header.stamp = rospy.Time.now()
            self.pub_command.publish(self._command_msg)

    def _ack_wrench(self, stamp):
        self._wrench_done_stamp = stamp
        self._ack(stamp)

    def _ack(self, stamp):
        if not self.lockstep.acks_steps:
            return
        pending = self._image_pending_stamp
        if pending is not None and pending <= stamp:
            return  # an image of this time is still being classified
        self.lockstep.ack_step(stamp)


def main(argv=None):
    rospy.init_node("supervisor", argv=argv if argv is not None else sys.argv)
    SupervisorNode()
    rospy.spin()
