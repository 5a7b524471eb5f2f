"""The rospy node `wam_sim`: the MuJoCo world behind exactly the wam_node driver interface.

A composition of the simulator's parts, one module per role:

- world.py: the running world (model_builder.py compiles its model from the URDF);
- driver_interface.py: wam_node's topics and services, the FT sensor's and the hand's;
- camera_pipeline.py: the wrist camera, as the RealSense driver's topics;
- ground_truth_publisher.py: /sim/ground_truth/ and the world's TF, for the evaluation;
- lockstep_server.py: /clock and the simulator's side of lockstep (doc/interfaces.md);
- scenario.py: disturbances and faults as data. Process faults (a node killed, a nodelet
  unloaded) are the fault_injector node's to carry out: asked on /fault_injector/inject when
  the scenario fires one, its results logged here in sim time.

This module reads the node's parameters, runs the physics loop, and publishes the scenario's
log (/sim/disturbances), the driver's /diagnostics and the real-time factor.
"""

import time

import numpy as np
import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Float64, String

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.common.world_description import (
    DEFAULT_WORLD_FILE,
    load_world_params,
)
from online_behavior_selection.simulation import ground_truth
from online_behavior_selection.simulation.camera_pipeline import CameraPipeline
from online_behavior_selection.simulation.driver_interface import DriverInterface, WamRTJointVel
from online_behavior_selection.simulation.ground_truth_publisher import GroundTruthPublisher
from online_behavior_selection.simulation.lockstep_server import LockstepServer
from online_behavior_selection.simulation.ros_helpers import WallThrottle
from online_behavior_selection.simulation.scenario import (
    PROCESS_FAULTS,
    BallCollector,
    ScenarioRunner,
    fault_request,
    load_scenario,
)
from online_behavior_selection.simulation.world import World

# WamRTJointVel: the driver's message type, imported from here by the simulator's rostest
__all__ = ["WamRTJointVel", "WamSim", "main"]

RTF_REPORT_PERIOD = 10.0  # s of sim time
DIAGNOSTICS_PERIOD = 1.0  # s of sim time


def _number_param(name, default, low, high, integer=False):
    """~name as a number in [low, high], else ConfigError naming it (bools are not numbers)."""
    value = rospy.get_param(name, default)
    kinds = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds) or not low <= value <= high:
        what = "an integer" if integer else "a number"
        raise ConfigError(f"{name} = {value!r}: must be {what} in [{low}, {high}]")
    return value


def _names_param(name):
    """~name as a list of node names, else ConfigError naming it."""
    value = rospy.get_param(name, [])
    if not isinstance(value, list) or not all(isinstance(n, str) for n in value):
        raise ConfigError(f"{name} = {value!r}: must be a list of names")
    return value


class WamSim:
    def __init__(self):
        self.task = rospy.get_param("~task", "drawer")
        self.seed = _number_param("~seed", 0, 0, 2**31 - 1, integer=True)
        self.realtime = bool(rospy.get_param("~realtime", False))
        world_file = rospy.get_param("~world_file", str(DEFAULT_WORLD_FILE))
        scenario_file = rospy.get_param("~scenario", "")
        lockstep_nodes = _names_param("~lockstep_nodes")
        lockstep_timeout = float(_number_param("~lockstep_timeout", 2.0, 0.01, 600.0))
        # Wait for acks every lockstep_period of sim time (default: every 2 ms sample, strict).
        lockstep_period = rospy.get_param("~lockstep_period", 0.002)
        publish_wrench_stamped = bool(rospy.get_param("~publish_wrench_stamped", False))
        # 0: run until shutdown
        self.duration = float(_number_param("~duration", 0.0, 0.0, 1e6))
        self.params = load_world_params(world_file)
        rate = _number_param("~camera_rate", self.params.camera.rate_hz, 0.0, 90.0)
        self.params.camera.rate_hz = float(rate)
        if self.task not in ("drawer", "balls"):
            raise ConfigError(f"~task = {self.task!r}: must be 'drawer' or 'balls'")
        # Consumers of camera frames whose results steer the robot: after publishing a frame the
        # simulator waits for each one's /lockstep/frame_ack of that frame before the next step.
        frame_nodes = _names_param("~lockstep_frame_nodes")
        startup_timeout = float(_number_param("~lockstep_startup_timeout", 30.0, 0.0, 600.0))

        self.world = World(self.params, self.task, self.seed)
        self.dt = self.world.model.opt.timestep
        period = lockstep_period
        if not isinstance(period, int | float) or not self.dt - 1e-12 <= period <= 1.0:
            raise ConfigError(f"~lockstep_period = {period!r}: must be in [{self.dt}, 1.0] s")
        # /clock every clock_period of sim time (and with every ground-truth sample). Nodes in
        # lockstep act on the samples' stamps, not on /clock; what reads it (timers, receipt
        # times of the ground truth) needs no 2 ms resolution, and each /clock message goes to
        # every node of the graph, C++ and Python: the most delivered message of a step.
        clock_period = rospy.get_param("~clock_period", self.dt)
        if not isinstance(clock_period, int | float) or not self.dt - 1e-12 <= clock_period <= 0.1:
            raise ConfigError(f"~clock_period = {clock_period!r}: must be in [{self.dt}, 0.1] s")

        self.scenario = None
        # Every disturbance the scenario applies is also published, for episode records.
        self.pub_disturbance = rospy.Publisher("/sim/disturbances", String, queue_size=20)
        self.pub_fault = None
        if scenario_file:
            scenario = load_scenario(scenario_file)
            self.scenario = ScenarioRunner(scenario, self.world, self._log_disturbance)
            if any(e["action"]["type"] in PROCESS_FAULTS for e in scenario["events"]):
                self.pub_fault = rospy.Publisher("/fault_injector/inject", String, queue_size=10)
                rospy.Subscriber(
                    "/fault_injector/result", String, self._on_fault_result, queue_size=10
                )
        balls = self.params.balls
        self.ball_collector = (
            BallCollector(balls.experimenter_take_delay)
            if self.task == "balls" and balls.experimenter_takes_removed
            else None
        )

        self.throttle = WallThrottle(2.0)
        self.lockstep = LockstepServer(
            lockstep_nodes,
            [] if self.realtime else frame_nodes,
            self.dt,
            every=max(1, round(period / self.dt)),
            clock_every=max(1, round(clock_period / self.dt)),
            timeout=lockstep_timeout,
            startup_timeout=startup_timeout,
            throttle=self.throttle,
        )
        self.driver = DriverInterface(
            self.world,
            self.params,
            self.seed,
            self.lockstep.count_command,
            publish_wrench_stamped,
            self.throttle,
        )
        self.ground_truth = GroundTruthPublisher(self.world)
        self.pub_rtf = rospy.Publisher("/sim/real_time_factor", Float64, queue_size=5)
        self.pub_diag = rospy.Publisher("/diagnostics", DiagnosticArray, queue_size=5)
        self.camera = CameraPipeline(self.world.model, self.params.camera)

    # -- the scenario's log and its process faults --------------------------------------------
    def _log_disturbance(self, text):
        rospy.loginfo(text)
        self.pub_disturbance.publish(String(text))

    def _request_process_fault(self, action):
        """Ask the fault injector; it answers on /fault_injector/result when the fault is done."""
        if self.pub_fault.get_num_connections() == 0:
            rospy.logerr(f"wam_sim: no fault_injector to carry out {action}")
            self._log_disturbance(f"fault failed: {action['type']}: no fault_injector connected")
            return
        self.pub_fault.publish(String(fault_request(action)))

    def _on_fault_result(self, msg):
        # stamped with the sim time it took effect at (as far as the simulator can tell: when
        # the injector's answer arrives), for the reliability report
        if msg.data.startswith("failed: "):
            self._log_disturbance(f"fault {msg.data}")
        else:
            self._log_disturbance(f"fault: t={self.world.time:.3f} s {msg.data}")

    def _injector_missing(self):
        """For the start-up handshake: a scenario with process faults waits for its injector."""
        if self.pub_fault is None or self.pub_fault.get_num_connections() > 0:
            return []
        return ["/fault_injector (process faults)"]

    # -- diagnostics ---------------------------------------------------------------------------
    def _publish_counts(self, stamp, rtf):
        counts = self.driver.counts()
        counts.update(self.lockstep.counts())
        status = DiagnosticStatus(name="wam_sim: driver", hardware_id="wam_sim")
        ignored = counts["bad_length"] + counts["not_finite"] + counts["bad_inflation"]
        timeouts = counts["lockstep_timeouts"] + counts["frame_ack_timeouts"]
        status.level = DiagnosticStatus.WARN if ignored or timeouts else 0
        status.message = f"{ignored} bad commands ignored, {timeouts} timeouts"
        status.values = [KeyValue(k, str(v)) for k, v in counts.items()]
        status.values.append(KeyValue("real_time_factor", f"{rtf:.3f}"))
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = stamp
        self.pub_diag.publish(arr)

    # -- the physics loop ----------------------------------------------------------------------
    def run(self):
        w = self.world
        next_diag, last_rtf = DIAGNOSTICS_PERIOD, float("nan")
        wall0, sim0 = time.monotonic(), w.time
        report_wall, report_sim = wall0, sim0
        contacts = ground_truth.ContactSummary(w)
        rospy.loginfo(
            f"wam_sim: task {self.task}, seed {self.seed}, "
            f"{'realtime' if self.realtime else 'lockstep'}, "
            f"camera {self.params.camera.rate_hz:g} Hz, lockstep nodes {self.lockstep.nodes}, "
            f"frame nodes {self.lockstep.frame_nodes}"
        )
        stamp = rospy.Time.from_sec(w.time)
        if self.camera.running:
            self.camera.publish_info(stamp)
        self.lockstep.handshake(
            stamp, self.driver.repeater(stamp), self.camera.running, self._injector_missing
        )
        while not rospy.is_shutdown():
            t = w.time
            self.driver.apply_pending(t)
            self.driver.drive(t)
            effects = self.scenario.step(t, contacts) if self.scenario else None
            w.step(effects.external if effects else ())
            t = w.time
            stamp = rospy.Time.from_sec(t)
            gt_due = self.ground_truth.due(t)
            if gt_due or self.lockstep.clock_due(t):
                self.lockstep.publish_clock(stamp)
            silenced = effects.silenced if effects else set()
            for fault in effects.process_faults if effects else ():
                self._request_process_fault(fault)
            self.driver.publish_samples(
                stamp, silenced, effects.ft_bias if effects else np.zeros(6)
            )
            if self.scenario is not None or gt_due:
                contacts = ground_truth.ContactSummary(w)
            if gt_due:
                # one look at which balls are out feeds the ground truth and the experimenter
                removed = ground_truth.balls_removed(w)
                self.ground_truth.publish(stamp, contacts, removed)
                if self.ball_collector:
                    for ball in self.ball_collector.update(t, removed):
                        w.set_ball_aside(ball)
                        self._log_disturbance(BallCollector.take_text(t, ball))
            frames = self.camera.step(
                t,
                w.data.qpos,
                effects.occlude_camera if effects else False,
                "camera" in silenced,
            )
            if self.realtime:
                for frame in frames:
                    self.camera.publish(frame)
                lag = (t - sim0) - (time.monotonic() - wall0)
                if lag > 0:
                    time.sleep(lag)
            else:
                self.lockstep.after_step(t, frames, self.camera.publish)
            if t >= next_diag - 1e-9:
                self._publish_counts(stamp, last_rtf)
                next_diag += DIAGNOSTICS_PERIOD
            if t - report_sim >= RTF_REPORT_PERIOD:
                now = time.monotonic()
                rtf = last_rtf = (t - report_sim) / max(now - report_wall, 1e-9)
                self.pub_rtf.publish(Float64(rtf))
                rospy.loginfo(f"wam_sim: t={t:.1f} s, real-time factor {rtf:.2f}")
                report_wall, report_sim = now, t
            if self.duration and t >= self.duration:
                break
        self.camera.stop()
        c = self.driver.counts()
        k = self.lockstep.counts()
        rtf = (w.time - sim0) / max(time.monotonic() - wall0, 1e-9)
        rospy.loginfo(
            f"wam_sim: done at t={w.time:.2f} s; real-time factor {rtf:.2f}; "
            f"ignored commands: {c['bad_length']} wrong length, {c['not_finite']} NaN/Inf, "
            f"{c['first_ignored']} first-of-mode, {c['clamped']} clamped; "
            f"{c['bad_inflation']} bad inflation; {k['lockstep_timeouts']} lockstep timeouts, "
            f"{k['frame_ack_timeouts']} frame ack timeouts, {k['command_resyncs']} command resyncs"
        )


def main():
    rospy.init_node("wam_sim")
    try:
        sim = WamSim()
    except (ConfigError, ValueError) as exc:
        rospy.logfatal(f"wam_sim: {exc}")
        raise SystemExit(1) from None
    sim.run()
