"""The rospy node `wam_sim`: the MuJoCo world behind exactly the wam_node driver interface.

Publishes /wam/joint_states and /wam/pose (500 Hz), /fts/fts_states (geometry_msgs/Wrench, the
hand's load in the sensor frame, untared like a real sensor) and /fts/wrench_stamped, the
realsense2_camera topics, /clock, TF of the world and ground truth under /sim/ground_truth/.
Subscribes /wam/jnt_vel_cmd (wam_msgs/RTJointVel by name and MD5) and /hand/inflation; serves
/wam/go_home, /wam/hold_joint_pos, /wam/joint_move. Lockstep contract: doc/interfaces.md.
"""

import math
import queue
import threading
import time
import warnings

import numpy as np
import rospy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Pose, PoseArray, PoseStamped, TransformStamped, Wrench, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Float64, Header, Int32, Int32MultiArray, String
from std_srvs.srv import Empty, EmptyResponse

from online_behavior_selection.common.config_check import ConfigError
from online_behavior_selection.common.world_description import (
    DEFAULT_WORLD_FILE,
    load_world_params,
)
from online_behavior_selection.msg import RTJointVel
from online_behavior_selection.simulation import ground_truth
from online_behavior_selection.simulation.camera import CameraRenderer, intrinsics
from online_behavior_selection.simulation.driver_rules import DriverRules
from online_behavior_selection.simulation.ft_sensor import FtSensorModel
from online_behavior_selection.simulation.scenario import (
    BallCollector,
    ScenarioRunner,
    load_scenario,
)
from online_behavior_selection.simulation.world import ARM_JOINT_NAMES, World
from online_behavior_selection.srv import Hold, HoldResponse, JointMove, JointMoveResponse


class WamRTJointVel(RTJointVel):
    """Same definition and MD5 as the driver's message, under the driver's type name."""

    _type = "wam_msgs/RTJointVel"


class WamHold(Hold):
    _type = "wam_srvs/Hold"


class WamJointMove(JointMove):
    _type = "wam_srvs/JointMove"


GROUND_TRUTH_PERIOD = 0.02  # s of sim time (50 Hz)
COMMAND_WAIT = 0.25  # wall s to wait for commands an ack announced (normally microseconds)
RTF_REPORT_PERIOD = 10.0  # s of sim time
DIAGNOSTICS_PERIOD = 1.0  # s of sim time


def _callerid(msg):
    """Name of the process that published a received message (rospy's connection header)."""
    header = getattr(msg, "_connection_header", None) or {}
    return header.get("callerid", "")


def _pose(pos, quat_wxyz):
    p = Pose()
    p.position.x, p.position.y, p.position.z = (float(v) for v in pos)
    p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z = (
        float(v) for v in quat_wxyz
    )
    return p


class CameraWorker:
    """Renders on its own thread (its own GL context and MjData) while physics proceeds.

    Frames are captured at fixed sim times and published at capture + latency sim time; the
    main loop blocks for a frame that is not ready yet, so what consumers see, and when in sim
    time, does not depend on machine load.
    """

    def __init__(self, model, cam):
        self.requests = queue.Queue()
        self.results = queue.Queue()
        self.error = None
        self.thread = threading.Thread(target=self._run, args=(model, cam), daemon=True)
        self.thread.start()

    def _run(self, model, cam):
        try:
            renderer = CameraRenderer(model, cam)
        except Exception as exc:  # reported by the main thread
            self.error = f"camera renderer failed to start: {exc}"
            self.results.put(None)
            return
        while True:
            item = self.requests.get()
            if item is None:
                break
            stamp, qpos = item
            self.results.put((stamp, *renderer.render(qpos)))
        renderer.close()

    def submit(self, stamp, qpos):
        self.requests.put((stamp, qpos.copy()))

    def collect(self):
        result = self.results.get()
        if result is None:
            raise RuntimeError(self.error)
        return result

    def stop(self):
        self.requests.put(None)


class WallThrottle:
    """At most one message per key every `period` wall seconds (rospy throttles on sim time)."""

    def __init__(self, period):
        self.period = period
        self.last = {}

    def warn(self, key, text):
        now = time.monotonic()
        if now - self.last.get(key, -math.inf) >= self.period:
            self.last[key] = now
            rospy.logwarn(text)


def _number_param(name, default, low, high, integer=False):
    """~name as a number in [low, high], else ConfigError naming it (bools are not numbers)."""
    value = rospy.get_param(name, default)
    kinds = (int,) if integer else (int, float)
    if isinstance(value, bool) or not isinstance(value, kinds) or not low <= value <= high:
        what = "an integer" if integer else "a number"
        raise ConfigError(f"{name} = {value!r}: must be {what} in [{low}, {high}]")
    return value


class WamSim:
    def __init__(self):
        self.task = rospy.get_param("~task", "drawer")
        self.seed = _number_param("~seed", 0, 0, 2**31 - 1, integer=True)
        self.realtime = bool(rospy.get_param("~realtime", False))
        world_file = rospy.get_param("~world_file", str(DEFAULT_WORLD_FILE))
        scenario_file = rospy.get_param("~scenario", "")
        self.lockstep_nodes = list(rospy.get_param("~lockstep_nodes", []))
        self.lockstep_timeout = float(_number_param("~lockstep_timeout", 2.0, 0.01, 600.0))
        # Wait for acks every lockstep_period of sim time (default: every 2 ms sample, strict).
        self.lockstep_period = rospy.get_param("~lockstep_period", 0.002)
        self.publish_wrench_stamped = bool(rospy.get_param("~publish_wrench_stamped", False))
        # 0: run until shutdown
        self.duration = float(_number_param("~duration", 0.0, 0.0, 1e6))
        self.params = load_world_params(world_file)
        rate = _number_param("~camera_rate", self.params.camera.rate_hz, 0.0, 90.0)
        self.params.camera.rate_hz = float(rate)
        if self.task not in ("drawer", "balls"):
            raise ConfigError(f"~task = {self.task!r}: must be 'drawer' or 'balls'")
        if not isinstance(self.lockstep_nodes, list) or not all(
            isinstance(n, str) for n in self.lockstep_nodes
        ):
            raise ConfigError(f"~lockstep_nodes = {self.lockstep_nodes!r}: must be a list of names")
        # node names with or without the leading slash of the global namespace
        self.lockstep_nodes = [n.lstrip("/") for n in self.lockstep_nodes]
        # Consumers of camera frames whose results steer the robot: after publishing a frame the
        # simulator waits for each one's /lockstep/frame_ack of that frame before the next step.
        self.frame_nodes = rospy.get_param("~lockstep_frame_nodes", [])
        if not isinstance(self.frame_nodes, list) or not all(
            isinstance(n, str) for n in self.frame_nodes
        ):
            raise ConfigError(
                f"~lockstep_frame_nodes = {self.frame_nodes!r}: must be a list of names"
            )
        self.frame_nodes = [] if self.realtime else [n.lstrip("/") for n in self.frame_nodes]

        self.world = World(self.params, self.task, self.seed)
        self.dt = self.world.model.opt.timestep
        period = self.lockstep_period
        if not isinstance(period, int | float) or not self.dt - 1e-12 <= period <= 1.0:
            raise ConfigError(f"~lockstep_period = {period!r}: must be in [{self.dt}, 1.0] s")
        self.lockstep_every = max(1, round(period / self.dt))
        # /clock every clock_period of sim time (and with every ground-truth sample). Nodes in
        # lockstep act on the samples' stamps, not on /clock; what reads it (timers, receipt
        # times of the ground truth) needs no 2 ms resolution, and each /clock message goes to
        # every node of the graph, C++ and Python: the most delivered message of a step.
        clock_period = rospy.get_param("~clock_period", self.dt)
        if not isinstance(clock_period, int | float) or not self.dt - 1e-12 <= clock_period <= 0.1:
            raise ConfigError(f"~clock_period = {clock_period!r}: must be in [{self.dt}, 0.1] s")
        self.clock_every = max(1, round(clock_period / self.dt))
        self.rules = DriverRules(
            7,
            self.params.robot.velocity_limit,
            self.params.robot.joint_move_speed,
            self.world.arm_q(),
        )
        self.ft = FtSensorModel(self.params.ft_sensor, self.seed)
        self.scenario = None
        # Every disturbance the scenario applies is also published, for episode records.
        self.pub_disturbance = rospy.Publisher("/sim/disturbances", String, queue_size=20)
        if scenario_file:
            self.scenario = ScenarioRunner(
                load_scenario(scenario_file), self.world, self._log_disturbance
            )

        balls = self.params.balls
        self.ball_collector = (
            BallCollector(balls.experimenter_take_delay)
            if self.task == "balls" and balls.experimenter_takes_removed
            else None
        )

        self.lock = threading.Lock()
        self.pending = []  # (kind, payload) from callbacks, applied at the next step
        self.acks = {}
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
        self.bad_inflation = 0
        self.lockstep_timeouts = 0
        self._noted_counts = None  # the ~lockstep_counts last set
        self.throttle = WallThrottle(2.0)
        self.startup_timeout = float(_number_param("~lockstep_startup_timeout", 30.0, 0.0, 600.0))

        # The 500 Hz topics publish synchronously (queue_size None): no queue thread and no
        # thread switch per message, which is most of the per-step cost in rospy, and the
        # samples of a step are on the wire before the simulator waits for acks.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sync = {"queue_size": None, "tcp_nodelay": True}
            self.pub_clock = rospy.Publisher("/clock", Clock, **sync)
            self.pub_js = rospy.Publisher("/wam/joint_states", JointState, **sync)
            self.pub_pose = rospy.Publisher("/wam/pose", PoseStamped, **sync)
            self.pub_ft = rospy.Publisher("/fts/fts_states", Wrench, **sync)
            self.pub_fts = rospy.Publisher("/fts/wrench_stamped", WrenchStamped, **sync)
        self.pub_rgb = rospy.Publisher("/camera/color/image_raw", Image, queue_size=2)
        # camera_info is latched, and published before the first step (_handshake), so a frame
        # consumer has the intrinsics before the first image whatever the arrival order.
        self.pub_info = rospy.Publisher(
            "/camera/color/camera_info", CameraInfo, queue_size=2, latch=True
        )
        self.pub_depth = rospy.Publisher(
            "/camera/aligned_depth_to_color/image_raw", Image, queue_size=2
        )
        self.pub_dinfo = rospy.Publisher(
            "/camera/aligned_depth_to_color/camera_info", CameraInfo, queue_size=2, latch=True
        )
        gt = "/sim/ground_truth/"
        self.pub_open = rospy.Publisher(gt + "drawer_opening", Float64, queue_size=5)
        self.pub_balls = rospy.Publisher(gt + "ball_poses", PoseArray, queue_size=5)
        self.pub_removed = rospy.Publisher(gt + "balls_removed", Int32, queue_size=5)
        self.pub_removed_ids = rospy.Publisher(
            gt + "balls_removed_ids", Int32MultiArray, queue_size=5
        )
        self.pub_phase = rospy.Publisher(gt + "phase", String, queue_size=5)
        self.pub_drawer_pose = rospy.Publisher(gt + "drawer_pose", PoseStamped, queue_size=5)
        self.pub_rtf = rospy.Publisher("/sim/real_time_factor", Float64, queue_size=5)
        self.pub_diag = rospy.Publisher("/diagnostics", DiagnosticArray, queue_size=5)
        self._setup_tf()

        rospy.Subscriber(
            "/wam/jnt_vel_cmd", WamRTJointVel, self._on_jnt_vel, queue_size=50, tcp_nodelay=True
        )
        rospy.Subscriber(
            "/hand/inflation", Float64, self._on_inflation, queue_size=10, tcp_nodelay=True
        )
        rospy.Subscriber("/lockstep/ack", Header, self._on_ack, queue_size=100, tcp_nodelay=True)
        rospy.Subscriber(
            "/lockstep/frame_ack", Header, self._on_frame_ack, queue_size=100, tcp_nodelay=True
        )
        rospy.Service("/wam/go_home", Empty, self._srv_home)
        rospy.Service("/wam/hold_joint_pos", WamHold, self._srv_hold)
        rospy.Service("/wam/joint_move", WamJointMove, self._srv_move)

        self.camera = None
        if self.params.camera.rate_hz > 0:
            self.camera = CameraWorker(self.world.model, self.params.camera)
        self.camera_info = self._camera_info()

    def _log_disturbance(self, text):
        rospy.loginfo(text)
        self.pub_disturbance.publish(String(text))

    def _inject_process_fault(self, action):
        # on a thread: the node being shut down may take a while to answer
        threading.Thread(target=self._run_process_fault, args=(action,), daemon=True).start()

    def _run_process_fault(self, a):
        import xmlrpc.client

        import rosgraph

        me = rospy.get_name()
        try:
            if a["type"] == "kill_node":
                uri = rosgraph.Master(me).lookupNode(a["node"])
                xmlrpc.client.ServerProxy(uri).shutdown(me, "fault injection: scenario kill_node")
                self._log_disturbance(f"fault: t={self.world.time:.3f} s killed {a['node']}")
            else:
                from nodelet.srv import NodeletUnload

                unload = rospy.ServiceProxy(f"{a['manager']}/unload_nodelet", NodeletUnload)
                unload.wait_for_service(10.0)
                ok = unload(name=a["nodelet"]).success
                self._log_disturbance(
                    f"fault: t={self.world.time:.3f} s unloaded {a['nodelet']} (success {ok})"
                )
        except Exception as exc:  # the episode goes on; the record shows the fault did not happen
            rospy.logerr(f"wam_sim: fault injection {a} failed: {exc}")
            self._log_disturbance(f"fault failed: {a['type']}: {exc}")

    # -- callbacks (other threads): queue for the physics loop ------------------------------
    def _on_jnt_vel(self, msg):
        with self.lock:
            self.pending.append(("vel", list(msg.velocities)))
        self._count_command(msg)

    def _on_inflation(self, msg):
        with self.lock:
            self.pending.append(("inflation", msg.data))
        self._count_command(msg)

    def _count_command(self, msg):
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

    def _srv_home(self, _req):
        with self.lock:
            self.pending.append(("move", list(self.params.robot.home)))
        return EmptyResponse()

    def _srv_hold(self, req):
        with self.lock:
            self.pending.append(("hold", bool(req.hold)))
        return HoldResponse()

    def _srv_move(self, req):
        with self.lock:
            self.pending.append(("move", list(req.joints)))
        return JointMoveResponse()

    def _apply_pending(self, t):
        with self.lock:
            pending, self.pending = self.pending, []
        q = self.world.arm_q()
        for kind, payload in pending:
            if kind == "vel":
                why = self.rules.joint_velocity(t, q, payload)
                if why:
                    self.throttle.warn("vel", f"wam_sim: /wam/jnt_vel_cmd ignored: {why}")
            elif kind == "move":
                why = self.rules.joint_move(t, q, payload)
                if why:
                    rospy.logwarn(f"wam_sim: /wam/joint_move ignored: {why}")
            elif kind == "hold":
                self.rules.hold(q, payload)
            elif kind == "inflation":
                if not math.isfinite(payload):
                    self.bad_inflation += 1
                    self.throttle.warn("infl", f"wam_sim: /hand/inflation ignored: {payload}")
                    continue
                if not 0.0 <= payload <= 1.0:
                    self.throttle.warn(
                        "clip", f"wam_sim: /hand/inflation {payload} clipped to [0, 1]"
                    )
                self.world.set_inflation(payload)

    # -- publishing --------------------------------------------------------------------------
    def _setup_tf(self):
        import tf2_ros

        self.tf_static = tf2_ros.StaticTransformBroadcaster()
        self.tf = tf2_ros.TransformBroadcaster()
        w = self.world
        base_pos, base_quat = w.data.xpos[w.base_body], w.data.xquat[w.base_body]
        cab_pos, cab_quat = w.data.xpos[w.cabinet_body], w.data.xquat[w.cabinet_body]
        self.tf_static.sendTransform(
            [
                self._transform("world", "wam/base_link", base_pos, base_quat, rospy.Time(0)),
                self._transform("world", "cabinet", cab_pos, cab_quat, rospy.Time(0)),
            ]
        )

    @staticmethod
    def _transform(parent, child, pos, quat_wxyz, stamp):
        t = TransformStamped()
        t.header.stamp = stamp
        t.header.frame_id = parent
        t.child_frame_id = child
        t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (
            float(v) for v in pos
        )
        q = t.transform.rotation
        q.w, q.x, q.y, q.z = (float(v) for v in quat_wxyz)
        return t

    def _camera_info(self):
        cam = self.params.camera
        fx, fy, cx, cy = intrinsics(cam)
        info = CameraInfo()
        info.header.frame_id = "camera_color_optical_frame"
        info.width, info.height = cam.width, cam.height
        info.distortion_model = "plumb_bob"
        info.D = [0.0] * 5
        info.K = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
        info.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
        info.P = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
        return info

    def _publish_robot(self, stamp, silenced, ft_bias, wrench=None):
        """Publish the 500 Hz samples; returns the FT sample (pass it back to repeat it)."""
        w = self.world
        if "joint_states" not in silenced:
            js = JointState()
            js.header.stamp = stamp
            js.name = ARM_JOINT_NAMES
            js.position = w.arm_q().tolist()
            js.velocity = w.arm_qd().tolist()
            js.effort = w.arm_effort().tolist()
            self.pub_js.publish(js)
        if "pose" not in silenced:
            ps = PoseStamped()
            ps.header.stamp = stamp  # wam_node leaves frame_id empty; it is wam/base_link
            ps.pose = _pose(*w.tool_pose_in_base())
            self.pub_pose.publish(ps)
        if wrench is None:  # a new sample draws noise; a repeated one must not (determinism)
            force, torque = w.ft_load()
            self.ft.scripted_bias = ft_bias
            wrench = self.ft.measure(force, torque, self.dt)
        if "fts" not in silenced:
            msg = Wrench()
            msg.force.x, msg.force.y, msg.force.z = (float(v) for v in wrench[:3])
            msg.torque.x, msg.torque.y, msg.torque.z = (float(v) for v in wrench[3:])
            self.pub_ft.publish(msg)
            if self.publish_wrench_stamped:
                stamped = WrenchStamped()
                stamped.header.stamp = stamp
                stamped.header.frame_id = "wam/ft_sensor_link"
                stamped.wrench = msg
                self.pub_fts.publish(stamped)
        return wrench

    def _publish_frame(self, stamp_sec, rgb, depth, occluded):
        if occluded:
            # a hand in front of the lens: dark, nearly uniform, no valid depth
            rgb = np.full_like(rgb, 18)
            depth = np.zeros_like(depth)
        stamp = rospy.Time.from_sec(stamp_sec)
        header = Header(stamp=stamp, frame_id="camera_color_optical_frame")
        img = Image(header=header, height=rgb.shape[0], width=rgb.shape[1], encoding="rgb8")
        img.step = rgb.shape[1] * 3
        img.data = rgb.tobytes()
        dep = Image(header=header, height=depth.shape[0], width=depth.shape[1], encoding="16UC1")
        dep.step = depth.shape[1] * 2
        dep.data = depth.tobytes()
        self.camera_info.header.stamp = stamp
        self.pub_rgb.publish(img)
        self.pub_info.publish(self.camera_info)
        self.pub_depth.publish(dep)
        self.pub_dinfo.publish(self.camera_info)

    def _publish_ground_truth(self, stamp, contacts, removed):
        w = self.world
        self.pub_open.publish(Float64(w.drawer_opening()))
        arr = PoseArray()
        arr.header.stamp = stamp
        arr.header.frame_id = "world"
        arr.poses = [_pose(p, q) for p, q in zip(w.ball_positions(), w.ball_quats(), strict=True)]
        self.pub_balls.publish(arr)
        self.pub_removed.publish(Int32(len(removed)))
        self.pub_removed_ids.publish(Int32MultiArray(data=removed))
        self.pub_phase.publish(String(ground_truth.phase(w, contacts)))
        dpos, dquat = w.data.xpos[w.drawer_body], w.data.xquat[w.drawer_body]
        dp = PoseStamped()
        dp.header.stamp = stamp
        dp.header.frame_id = "world"
        dp.pose = _pose(dpos, dquat)
        self.pub_drawer_pose.publish(dp)
        self.tf.sendTransform(self._transform("world", "drawer", dpos, dquat, stamp))

    def _note_lockstep_counts(self):
        """~lockstep_counts (parameter): every wait the simulator gave up or re-based, set as
        it changes (rare), so an episode's record can say whether lockstep held throughout (a
        give-up lets the machine's load into the outcome). Outside the ack lock."""
        counts = {
            "lockstep_timeouts": self.lockstep_timeouts,
            "frame_ack_timeouts": self.frame_ack_timeouts,
            "command_resyncs": self.command_resyncs,
        }
        if counts == self._noted_counts:
            return
        self._noted_counts = counts
        rospy.set_param("~lockstep_counts", counts)

    def _publish_counts(self, stamp, rtf):
        counts = dict(self.rules.counts)
        counts.update(
            bad_inflation=self.bad_inflation,
            lockstep_timeouts=self.lockstep_timeouts,
            frame_ack_timeouts=self.frame_ack_timeouts,
            command_resyncs=self.command_resyncs,
        )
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

    # -- time ---------------------------------------------------------------------------------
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
        if not self.lockstep_nodes:
            return

        def late():
            return [
                n
                for n in self.lockstep_nodes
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

        if self._wait_until(self.lockstep_timeout, late, give_up):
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

        self._wait_until(self.lockstep_timeout, late, give_up)

    def _handshake(self):
        """Repeat the t = 0 samples until every lockstep node has acked them and every frame
        node has said it is ready (stamp 0 on /lockstep/frame_ack), so that nodes which connect
        late do not miss the first sample or frame (bounded by ~lockstep_startup_timeout)."""
        w = self.world
        stamp = rospy.Time.from_sec(w.time)
        deadline = time.monotonic() + self.startup_timeout
        wrench = None
        if self.camera:
            self.camera_info.header.stamp = stamp
            self.pub_info.publish(self.camera_info)
            self.pub_dinfo.publish(self.camera_info)
        while not rospy.is_shutdown():
            self.pub_clock.publish(Clock(clock=stamp))
            wrench = self._publish_robot(stamp, set(), np.zeros(6), wrench)
            with self.ack_cond:
                late = [n for n in self.lockstep_nodes if n not in self.acks]
                if self.camera:
                    late += [f"{n} (frames)" for n in self.frame_nodes if n not in self.frame_ready]
                if not late:
                    return
                if time.monotonic() > deadline:
                    rospy.logwarn(f"wam_sim: starting without acks from {late}")
                    self.frame_absent.update(set(self.frame_nodes) - self.frame_ready)
                    return
                self.ack_cond.wait(0.1)

    def run(self):
        w = self.world
        cam = self.params.camera
        frame_period = 1.0 / cam.rate_hz if cam.rate_hz > 0 else math.inf
        next_frame = 0.0
        in_flight = []  # (capture stamp, occluded)
        next_gt = 0.0
        next_diag, last_rtf = DIAGNOSTICS_PERIOD, float("nan")
        wall0, sim0 = time.monotonic(), w.time
        report_wall, report_sim = wall0, sim0
        contacts = ground_truth.ContactSummary(w)
        rospy.loginfo(
            f"wam_sim: task {self.task}, seed {self.seed}, "
            f"{'realtime' if self.realtime else 'lockstep'}, camera {cam.rate_hz:g} Hz, "
            f"lockstep nodes {self.lockstep_nodes}, frame nodes {self.frame_nodes}"
        )
        self._handshake()
        while not rospy.is_shutdown():
            t = w.time
            self._apply_pending(t)
            q_ref, qd_ref, free = self.rules.reference(t, w.arm_q(), self.dt)
            w.set_arm_reference(q_ref, qd_ref, free, self.rules.streaming)
            effects = self.scenario.step(t, contacts) if self.scenario else None
            w.step(effects.external if effects else ())
            t = w.time
            stamp = rospy.Time.from_sec(t)
            gt_due = t >= next_gt - 1e-9
            if gt_due or round(t / self.dt) % self.clock_every == 0:
                self.pub_clock.publish(Clock(clock=stamp))
            silenced = effects.silenced if effects else set()
            for fault in effects.process_faults if effects else ():
                self._inject_process_fault(fault)
            self._publish_robot(stamp, silenced, effects.ft_bias if effects else np.zeros(6))
            if self.scenario is not None or gt_due:
                contacts = ground_truth.ContactSummary(w)
            if gt_due:
                # one look at which balls are out feeds the ground truth and the experimenter
                removed = ground_truth.balls_removed(w)
                self._publish_ground_truth(stamp, contacts, removed)
                if self.ball_collector:
                    for ball in self.ball_collector.update(t, removed):
                        w.set_ball_aside(ball)
                        self._log_disturbance(BallCollector.take_text(t, ball))
                next_gt += GROUND_TRUTH_PERIOD
            if self.camera and t >= next_frame - 1e-9:
                self.camera.submit(t, w.data.qpos)
                in_flight.append(
                    (t, effects.occlude_camera if effects else False, "camera" in silenced)
                )
                next_frame += frame_period
            due = []  # frames whose publication time (capture + latency) has come
            while in_flight and t >= in_flight[0][0] + cam.latency - 1e-9:
                capture, occluded, muted = in_flight.pop(0)
                stamp_sec, rgb, depth = self.camera.collect()
                if not muted:
                    due.append((stamp_sec, rgb, depth, occluded))
            if self.realtime:
                for frame in due:
                    self._publish_frame(*frame)
                lag = (t - sim0) - (time.monotonic() - wall0)
                if lag > 0:
                    time.sleep(lag)
            else:
                # Lockstep: a frame goes out only after every node has finished the samples of
                # t, and the next step waits until every frame node has processed it, so its
                # results (IBVS features, ball detections, vision evidence) are used from the
                # samples of t + dt on, whatever the load (doc/interfaces.md, Lockstep).
                if due or round(t / self.dt) % self.lockstep_every == 0:
                    self._wait_for_acks(t)
                for frame in due:
                    self._publish_frame(*frame)
                    if self.frame_nodes:
                        self._wait_for_frame_acks(frame[0])
                self._note_lockstep_counts()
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
        if self.camera:
            self.camera.stop()
        c = self.rules.counts
        rtf = (w.time - sim0) / max(time.monotonic() - wall0, 1e-9)
        rospy.loginfo(
            f"wam_sim: done at t={w.time:.2f} s; real-time factor {rtf:.2f}; "
            f"ignored commands: {c['bad_length']} wrong length, {c['not_finite']} NaN/Inf, "
            f"{c['first_ignored']} first-of-mode, {c['clamped']} clamped; "
            f"{self.bad_inflation} bad inflation; {self.lockstep_timeouts} lockstep timeouts, "
            f"{self.frame_ack_timeouts} frame ack timeouts, {self.command_resyncs} command resyncs"
        )


def main():
    rospy.init_node("wam_sim")
    try:
        sim = WamSim()
    except (ConfigError, ValueError) as exc:
        rospy.logfatal(f"wam_sim: {exc}")
        raise SystemExit(1) from None
    sim.run()
