"""Training views and IBVS goal views rendered in the simulator (a recording tool, no ROS).

`ViewCapture` puts the wrist camera of the simulated WAM at a requested pose of the camera
optical frame in wam/base_link by inverse kinematics on the MuJoCo model itself (damped least
squares on the camera body's Jacobian, joint limits respected, refused when unreachable or when
the arm would go through the furniture), sets qpos, runs mj_forward and renders colour and
aligned depth with the simulator's own CameraRenderer. It is what a person moving the arm to a
view does; no controller ever uses it.

View sets (config/views/view_sets.yaml; format, loader and sampler: vision/view_sets.py) are
given in the *drawer front frame*: origin at the centre of the drawer front plate's outer face,
at the cabinet's floor level; x along the face's outward normal (toward the robot), z up,
y = z x x. In the drawer task it coincides with the cabinet front (drawer closed); in the ball
task it moves with the opened drawer. The handle bar axis is at (handle_proud, 0,
Drawer.HANDLE_Z) = (0.035, 0, 0.40), the drawer floor at z 0.34.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import mujoco
import numpy as np

from online_behavior_selection.common.geometry import rotation_error, transform
from online_behavior_selection.simulation.camera import CameraRenderer, intrinsics
from online_behavior_selection.simulation.model_builder import CAMERA_BODY
from online_behavior_selection.simulation.world import World
from online_behavior_selection.vision.errors import UnreachableViewError

# IK acceptance: well inside the 5 mm / 1 deg a recorded view must match
POSITION_TOL = 1e-4
ANGLE_TOL = math.radians(0.01)
# deeper than this into the furniture is "through it", not "touching it"
MAX_PENETRATION = 0.005
RANDOM_RESTARTS = 16
RESTART_SEED = 7


class UnreachableError(UnreachableViewError, RuntimeError):
    """The camera pose cannot be reached within the joint limits without going through things."""


@dataclass
class CapturedView:
    image: np.ndarray  # HxWx3 uint8 BGR
    depth_mm: np.ndarray  # HxW uint16, aligned to the colour image, 0 = no reading
    K: np.ndarray  # 3x3
    T_base_camera: np.ndarray  # 4x4, measured on the model after IK
    q: np.ndarray  # arm joint angles used


def pose_error(T_a, T_b):
    """(position error m, angle error rad) between two poses."""
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), float(
        np.linalg.norm(rotation_error(T_a[:3, :3], T_b[:3, :3]))
    )


# --- placing the camera ----------------------------------------------------------------------
class ViewCapture:
    """IK placement of the wrist camera and rendering, on one World (one thread: GL context).

    close() it (or use it as a context manager) before making the next one: an unclosed
    renderer collected by the garbage collector blanks the GL output of the live one.
    """

    def __init__(self, world: World, q_starts=None, iterations=400):
        self.world = world
        self.model = world.model
        self.renderer = CameraRenderer(world.model, world.params.camera)
        self.camera_body = world.body_id(CAMERA_BODY)
        self.iterations = iterations
        fx, fy, cx, cy = intrinsics(world.params.camera)
        self.K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
        r = world.params.robot
        nominal = r.start_drawer if world.task == "drawer" else r.start_balls
        self.q_nominal = np.asarray(nominal, float)
        starts = [self.q_nominal] + [np.asarray(q, float) for q in (q_starts or [])]
        starts += [np.asarray(r.start_drawer), np.asarray(r.start_balls), np.asarray(r.home)]
        # then seeded random restarts within the limits: deterministic, and they find the far
        # corners of the workspace where the fixed starts run into a joint limit
        rng = np.random.default_rng(RESTART_SEED)
        lo, hi = world.arm_range[:, 0], world.arm_range[:, 1]
        starts += [rng.uniform(lo, hi) for _ in range(RANDOM_RESTARTS)]
        self.q_starts = starts
        self._last_q = None
        self._scratch = mujoco.MjData(self.model)
        self.finger_joints = np.array(
            [
                self.model.jnt_qposadr[j]
                for j in range(self.model.njnt)
                if self.model.joint(j).name.startswith("hand/finger")
            ]
        )
        furniture = {world.cabinet_body, world.drawer_body}
        self.furniture_geoms = (
            {g for g in range(self.model.ngeom) if self.model.geom_bodyid[g] in furniture}
            | {world.geom_id("floor")}
            | set(world.ball_geoms)
        )
        self.robot_geoms = world.arm_geoms | world.hand_geoms | world.finger_geoms

    def close(self):
        self.renderer.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # base <-> world
    def world_from_base(self):
        d = self.world.data
        b = self.world.base_body
        return transform(d.xmat[b].reshape(3, 3), d.xpos[b])

    def front_frame_in_base(self):
        """The drawer front frame (module docstring) in wam/base_link, from the model."""
        d = self.world.data
        body = self.world.drawer_body
        T_world_front = transform(d.xmat[body].reshape(3, 3), d.xpos[body])
        return np.linalg.inv(self.world_from_base()) @ T_world_front

    def camera_pose_in_base(self, data=None):
        d = self.world.data if data is None else data
        c, b = self.camera_body, self.world.base_body
        T_world_camera = transform(d.xmat[c].reshape(3, 3), d.xpos[c])
        T_world_base = transform(d.xmat[b].reshape(3, 3), d.xpos[b])
        return np.linalg.inv(T_world_base) @ T_world_camera

    def _solve_from(self, T_world_target, q0):
        w, m, d = self.world, self.model, self._scratch
        lo, hi = w.arm_range[:, 0], w.arm_range[:, 1]
        q = np.clip(np.asarray(q0, float), lo, hi)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        p_target, R_target = T_world_target[:3, 3], T_world_target[:3, :3]
        for _ in range(self.iterations):
            d.qpos[w.arm_qpos] = q
            mujoco.mj_kinematics(m, d)
            mujoco.mj_comPos(m, d)
            e_pos = p_target - d.xpos[self.camera_body]
            e_rot = rotation_error(d.xmat[self.camera_body].reshape(3, 3), R_target)
            if np.linalg.norm(e_pos) < POSITION_TOL and np.linalg.norm(e_rot) < ANGLE_TOL:
                return q
            mujoco.mj_jacBody(m, d, jacp, jacr, self.camera_body)
            J = np.vstack([jacp, jacr])[:, w.arm_dof]
            # damped least squares, plus a weak pull toward the task's start pose in the null
            # space so the elbow stays where a person would leave it
            J_pinv = J.T @ np.linalg.inv(J @ J.T + 1e-4 * np.eye(6))
            dq = J_pinv @ np.concatenate([e_pos, e_rot])
            dq += 0.05 * (np.eye(len(q)) - J_pinv @ J) @ (self.q_nominal - q)
            q = np.clip(q + np.clip(dq, -0.2, 0.2), lo, hi)
        return None

    def _penetration(self, data):
        """Deepest penetration (m) of the robot into the furniture, the balls or the floor."""
        deepest = 0.0
        for i in range(data.ncon):
            c = data.contact[i]
            pair = {c.geom1, c.geom2}
            robot = pair & self.robot_geoms
            if robot and pair - robot and (pair - robot) <= self.furniture_geoms:
                deepest = max(deepest, -c.dist)
        return deepest

    def solve(self, T_base_camera):
        """Arm joint angles placing the camera at T_base_camera, or None if unreachable."""
        T_world_target = self.world_from_base() @ np.asarray(T_base_camera, float)
        starts = ([self._last_q] if self._last_q is not None else []) + self.q_starts
        d = self._scratch
        for q0 in starts:
            q = self._solve_from(T_world_target, q0)
            if q is None:
                continue
            d.qpos[:] = self.world.data.qpos
            d.qpos[self.world.arm_qpos] = q
            mujoco.mj_forward(self.model, d)
            if self._penetration(d) <= MAX_PENETRATION:
                self._last_q = q
                return q
        return None

    def place(self, T_base_camera, hand_inflation=0.0):
        """Move the arm (qpos + mj_forward) so the camera is at T_base_camera; UnreachableError if
        no joint angles within the limits reach it without going through the furniture."""
        q = self.solve(T_base_camera)
        if q is None:
            p = np.round(np.asarray(T_base_camera)[:3, 3], 3).tolist()
            raise UnreachableError(f"camera pose at {p} (wam/base_link) is not reachable")
        w = self.world
        w.data.qpos[w.arm_qpos] = q
        w.data.qpos[self.finger_joints] = hand_inflation * w.params.hand.curl_at_full_inflation
        w.data.qvel[:] = 0.0
        w.set_arm_reference(q, np.zeros(len(q)))
        w.inflation = w.inflation_target = hand_inflation
        mujoco.mj_forward(w.model, w.data)
        return q

    def capture(self, T_base_camera, hand_inflation=0.0):
        """Place the camera and render: CapturedView with the pose measured after IK."""
        q = self.place(T_base_camera, hand_inflation)
        rgb, depth_mm = self.renderer.render(self.world.data.qpos)
        if not rgb.any():
            # seen when another renderer's GL context was garbage-collected unclosed while this
            # one was current: close() every ViewCapture before dropping it
            raise RuntimeError("wrist camera rendered an all-black image (GL context lost)")
        image = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
        return CapturedView(image, depth_mm, self.K.copy(), self.camera_pose_in_base(), q)


class SimRenderer:
    """The simulator as the "camera pose -> image" renderer of vision/record.py's `render` mode:

        record_views render --view-sets config/views/view_sets.yaml --task drawer_opening \
            --bag B.bag --renderer online_behavior_selection.simulation.view_capture:sim_renderer

    Calling it with a camera pose (and the hand's inflation) returns (BGR image, depth mm,
    T_base_camera measured after IK); the pose is in the drawer front frame (frame "front",
    that of config/views/view_sets.yaml) or in wam/base_link (frame "base"). randomize(rng)
    rebuilds the world with a new seed (cabinet jitter, ball places). UnreachableError (which
    the recorder skips) for a pose the arm cannot reach.
    """

    FRAMES = ("front", "base")
    takes_hand_inflation = True  # the recorder passes each view's inflation

    def __init__(self, world_task="drawer", seed=0, params=None, frame="front"):
        from online_behavior_selection.common.world_description import load_world_params

        if frame not in self.FRAMES:
            raise ValueError(f"frame must be one of {self.FRAMES}, got {frame!r}")
        self.params = load_world_params() if params is None else params
        self.world_task = world_task
        self.frame = frame
        self.capture = ViewCapture(World(self.params, world_task, seed=seed))

    def __call__(self, T_camera, hand_inflation=0.0):
        T_base_camera = np.asarray(T_camera, float)
        if self.frame == "front":
            T_base_camera = self.capture.front_frame_in_base() @ T_base_camera
        view = self.capture.capture(T_base_camera, hand_inflation)
        return view.image, view.depth_mm, view.T_base_camera

    def randomize(self, rng):
        self.capture.close()  # before the next GL context (see ViewCapture)
        seed = int(rng.integers(2**31))
        self.capture = ViewCapture(World(self.params, self.world_task, seed=seed))


def sim_renderer(config=None):
    """Factory for vision/record.py --renderer: config may name `world_task` (drawer|balls; the
    render mode passes the task's) and `frame` (front|base, default front)."""
    config = config or {}
    renderer = SimRenderer(config.get("world_task", "drawer"), frame=config.get("frame", "front"))
    return renderer, renderer.randomize


__all__ = [
    "CapturedView",
    "SimRenderer",
    "UnreachableError",
    "ViewCapture",
    "pose_error",
    "sim_renderer",
]
