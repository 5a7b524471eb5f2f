"""Training views and IBVS goal views rendered in the simulator (a recording tool, no ROS).

`ViewCapture` puts the wrist camera of the simulated WAM at a requested pose of the camera
optical frame in wam/base_link by inverse kinematics on the MuJoCo model itself (damped least
squares on the camera body's Jacobian, joint limits respected, refused when unreachable or when
the arm would go through the furniture), sets qpos, runs mj_forward and renders colour and
aligned depth with the simulator's own CameraRenderer. It is what a person moving the arm to a
view does; no controller ever uses it.

View sets (config/views/view_sets.yaml) are given in the *drawer front frame*: origin at the
centre of the drawer front plate's outer face, at the cabinet's floor level; x along the face's
outward normal (toward the robot), z up, y = z x x. In the drawer task it coincides with the
cabinet front (drawer closed); in the ball task it moves with the opened drawer. The handle bar
axis is at (handle_proud, 0, Drawer.HANDLE_Z) = (0.035, 0, 0.40), the drawer floor at z 0.34.
A view set has a centre view (camera `eye`, looked-at `target`, image-up direction `up`; the
camera optical frame is z toward the target, y = image down) and a kind:

- sphere: eye uniform in a ball of `radius` m, orientation turned by up to `angle_deg`;
- disk: eye uniform in a disk of `radius` m in the plane spanned by `disk_axes` of the front
  frame (default y, z: parallel to the plate), orientation turned by up to `angle_deg`;
- range: eye at a distance in `distance` [lo, hi] m from the target, in a direction turned from
  the centre's by up to `azimuth_deg` about z and `elevation_deg` up/down, looking at the target
  moved by up to `target_jitter` m per axis, then turned by up to `angle_deg`; `translate`
  [dx, dy, dz] moves eye and target together by up to that much per axis (e.g. top-down views
  over different parts of the drawer).

Sampling is seeded: the same (set, seed) gives the same poses on every machine.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import mujoco
import numpy as np

from online_behavior_selection.common.config_check import Checker, ConfigError, load_yaml
from online_behavior_selection.simulation.camera import CameraRenderer, intrinsics
from online_behavior_selection.simulation.model_builder import CAMERA_BODY
from online_behavior_selection.simulation.world import World

KINDS = ("sphere", "disk", "range")
WORLD_TASKS = {"drawer_opening": "drawer", "ball_grasping": "balls"}
# IK acceptance: well inside the 5 mm / 1 deg a recorded view must match
POSITION_TOL = 1e-4
ANGLE_TOL = math.radians(0.01)
# deeper than this into the furniture is "through it", not "touching it"
MAX_PENETRATION = 0.005
RANDOM_RESTARTS = 16
RESTART_SEED = 7


class UnreachableError(RuntimeError):
    """The camera pose cannot be reached within the joint limits without going through things."""


@dataclass
class CapturedView:
    image: np.ndarray  # HxWx3 uint8 BGR
    depth_mm: np.ndarray  # HxW uint16, aligned to the colour image, 0 = no reading
    K: np.ndarray  # 3x3
    T_base_camera: np.ndarray  # 4x4, measured on the model after IK
    q: np.ndarray  # arm joint angles used


# --- small rigid-body helpers ----------------------------------------------------------------
def transform(R, p):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = p
    return T


def rotation_about(axis, angle):
    axis = np.asarray(axis, float)
    R, _ = cv2.Rodrigues((axis / np.linalg.norm(axis) * angle).reshape(3, 1))
    return R


def rotation_error(R_current, R_target):
    """Rotation vector (world) turning R_current into R_target."""
    rotvec, _ = cv2.Rodrigues(R_target @ R_current.T)
    return rotvec.ravel()


def look_at(eye, target, up):
    """Optical frame at eye: z toward target, y (image down) opposite to `up`."""
    z = np.asarray(target, float) - np.asarray(eye, float)
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    if np.linalg.norm(x) < 1e-9:
        raise ValueError(f"view direction {z} is parallel to up {up}")
    x /= np.linalg.norm(x)
    return transform(np.column_stack([x, np.cross(z, x), z]), eye)


def pose_error(T_a, T_b):
    """(position error m, angle error rad) between two poses."""
    return float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])), float(
        np.linalg.norm(rotation_error(T_a[:3, :3], T_b[:3, :3]))
    )


# --- view sets -------------------------------------------------------------------------------
@dataclass
class ViewSet:
    label: str  # the vision class its views are labelled with
    kind: str
    eye: np.ndarray  # centre view, drawer front frame
    target: np.ndarray
    up: np.ndarray
    radius: float = 0.0
    angle_deg: float = 0.0
    disk_axes: tuple = (1, 2)
    distance: tuple = (1.0, 1.0)
    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0
    min_off_axis_deg: float = 0.0  # range: no view nearer the centre direction than this
    target_jitter: float = 0.0
    translate: tuple = (0.0, 0.0, 0.0)
    hand_inflation: tuple = (0.0, 0.0)  # [lo, hi]: the soft hand's inflation, uniform
    count: int = 1
    seed: int = 0
    held_out_count: int = 0
    held_out_seed: int = 1

    def centre_pose(self):
        """T_front_camera of the centre view."""
        return look_at(self.eye, self.target, self.up)


def _jitter(T, rng, angle_deg):
    axis = rng.normal(size=3)
    R = rotation_about(axis, math.radians(angle_deg) * rng.random())
    return transform(T[:3, :3] @ R, T[:3, 3])


def sample_poses(view_set, count, seed):
    """`count` camera poses T_front_camera of the view set, deterministic in `seed`."""
    rng = np.random.default_rng(seed)
    s = view_set
    poses = []
    for _ in range(count):
        if s.kind == "sphere":
            direction = rng.normal(size=3)
            offset = direction / np.linalg.norm(direction) * s.radius * rng.random() ** (1 / 3)
            centre = s.centre_pose()
            T = transform(centre[:3, :3], s.eye + offset)
        elif s.kind == "disk":
            r, phi = s.radius * math.sqrt(rng.random()), rng.uniform(0.0, 2.0 * math.pi)
            offset = np.zeros(3)
            offset[s.disk_axes[0]], offset[s.disk_axes[1]] = r * math.cos(phi), r * math.sin(phi)
            centre = s.centre_pose()
            T = transform(centre[:3, :3], s.eye + offset)
        else:
            direction = s.eye - s.target
            direction /= np.linalg.norm(direction)
            azimuth, elevation = _off_axis_angles(s, rng)
            side = np.cross([0.0, 0.0, 1.0], direction)
            if np.linalg.norm(side) > 1e-9:  # tilt up/down about the horizontal side axis
                direction = rotation_about(side, -elevation) @ direction
            direction = rotation_about([0.0, 0.0, 1.0], azimuth) @ direction
            shift = rng.uniform(-1.0, 1.0, 3) * np.asarray(s.translate)
            aim = s.target + shift + rng.uniform(-s.target_jitter, s.target_jitter, 3)
            eye = s.target + shift + direction * rng.uniform(*s.distance)
            T = look_at(eye, aim, s.up)
        poses.append(_jitter(T, rng, s.angle_deg) if s.angle_deg > 0 else T)
    return poses


def _off_axis_angles(s, rng):
    """(azimuth, elevation) in rad, uniform over the set's box outside its min_off_axis_deg
    (rejection sampling: deterministic in the rng, and the loader keeps the box's corner
    beyond the minimum, so it ends)."""
    while True:
        azimuth = rng.uniform(-s.azimuth_deg, s.azimuth_deg)
        elevation = rng.uniform(-s.elevation_deg, s.elevation_deg)
        if math.hypot(azimuth, elevation) >= s.min_off_axis_deg:
            return math.radians(azimuth), math.radians(elevation)


def sample_inflations(view_set, count, seed):
    """Hand inflation of each of `count` views (its own stream: poses do not shift with it)."""
    rng = np.random.default_rng([seed, 1])
    return rng.uniform(*view_set.hand_inflation, count)


def _vector3(checker, key, default=None):
    if default is not None and key not in checker.data:
        return np.asarray(default, float)
    return np.asarray(checker.vector(key, 3, -5.0, 5.0))


def _view_set(name, checker, classes):
    kind = checker.choice("kind", KINDS)
    # several sets may label their views with one class (e.g. hard negatives of a class)
    label = checker.choice("class", classes) if "class" in checker.data else name
    s = ViewSet(
        label=label,
        kind=kind,
        eye=_vector3(checker, "eye"),
        target=_vector3(checker, "target"),
        up=_vector3(checker, "up", [0.0, 0.0, 1.0]),
        count=checker.number("count", 1, 100000, integer=True),
        seed=checker.number("seed", 0, 2**31, integer=True),
        held_out_count=checker.number("held_out_count", 0, 100000, integer=True),
        held_out_seed=checker.number("held_out_seed", 0, 2**31, integer=True),
    )
    value = checker.data.get("hand_inflation")
    if isinstance(value, list):
        lo, hi = checker.vector("hand_inflation", 2, 0.0, 1.0)
        if lo > hi:
            checker.fail("hand_inflation", value, "must be [low, high] with low <= high")
        s.hand_inflation = (lo, hi)
    else:
        u = checker.number("hand_inflation", 0.0, 1.0)
        s.hand_inflation = (u, u)
    if s.seed == s.held_out_seed:
        checker.fail("held_out_seed", s.held_out_seed, "must differ from 'seed'")
    if "angle_deg" in checker.data:
        s.angle_deg = checker.number("angle_deg", 0.0, 45.0)
    if kind in ("sphere", "disk"):
        s.radius = checker.number("radius", 0.0, 0.5)
    if kind == "disk" and "disk_axes" in checker.data:
        axes = checker.data["disk_axes"]
        checker.used.add("disk_axes")
        if axes not in (["x", "y"], ["x", "z"], ["y", "z"]):
            checker.fail("disk_axes", axes, "must be two of x, y, z in order, e.g. [y, z]")
        s.disk_axes = tuple("xyz".index(a) for a in axes)
    if kind == "range":
        lo, hi = checker.vector("distance", 2, 0.01, 5.0)
        if lo > hi:
            checker.fail("distance", [lo, hi], "must be [low, high] with low <= high")
        s.distance = (lo, hi)
        s.azimuth_deg = checker.number("azimuth_deg", 0.0, 90.0)
        s.elevation_deg = checker.number("elevation_deg", 0.0, 80.0)
        if "min_off_axis_deg" in checker.data:
            s.min_off_axis_deg = checker.number("min_off_axis_deg", 0.0, 90.0)
            if s.min_off_axis_deg >= 0.95 * math.hypot(s.azimuth_deg, s.elevation_deg):
                checker.fail(
                    "min_off_axis_deg",
                    s.min_off_axis_deg,
                    "leaves almost none of the azimuth x elevation box (must be below 95 % of "
                    "its half-diagonal)",
                )
        if "target_jitter" in checker.data:
            s.target_jitter = checker.number("target_jitter", 0.0, 0.5)
        if "translate" in checker.data:
            s.translate = tuple(checker.vector("translate", 3, 0.0, 0.5))
    if np.linalg.norm(s.eye - s.target) < 1e-3:
        checker.fail("eye", s.eye.tolist(), "must differ from 'target'")
    try:
        s.centre_pose()
    except ValueError as exc:
        checker.fail("up", s.up.tolist(), str(exc))
    checker.finish()
    return s


@dataclass
class TaskViews:
    task: str  # task file name, e.g. drawer_opening
    world_task: str  # simulator layout: drawer | balls
    classes: list  # vision classes, in file order (a set's `class`, or its name)
    view_sets: dict  # set name -> ViewSet
    goal_views: dict  # view_id -> name of the view set whose centre is the goal view
    views_per_world: int  # consecutive samples sharing one seeded world (cabinet, balls)


def load_view_sets(path):
    """Every task's view sets of a view_sets.yaml; ConfigError names file, key and value."""
    root = Checker(str(path), load_yaml(path))
    tasks_checker = root.section("tasks")
    tasks = {}
    for task in list(tasks_checker.data):
        if task not in WORLD_TASKS:
            tasks_checker.fail(task, "...", f"unknown task (known: {sorted(WORLD_TASKS)})")
        t = tasks_checker.section(task)
        classes_checker = t.section("classes")
        # a set with a `class` key labels its views with another set's class (its name)
        own = [
            name
            for name, entry in classes_checker.data.items()
            if not (isinstance(entry, dict) and "class" in entry)
        ]
        sets = {
            name: _view_set(name, classes_checker.section(name), own)
            for name in classes_checker.data
        }
        if not sets:
            t.fail("classes", {}, "needs at least one vision class")
        goals_checker = t.section("goal_views")
        goals = {}
        for view_id in list(goals_checker.data):
            goals[view_id] = goals_checker.choice(view_id, sorted(sets))
        per_world = t.number("views_per_world", 1, 10000, integer=True)
        classes_checker.finish()
        goals_checker.finish()
        t.finish()
        classes = list(dict.fromkeys(s.label for s in sets.values()))
        tasks[task] = TaskViews(task, WORLD_TASKS[task], classes, sets, goals, per_world)
    tasks_checker.finish()
    root.finish()
    return tasks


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

        record_views render --view-sets V.yaml --bag B.bag \
            --renderer online_behavior_selection.simulation.view_capture:sim_renderer

    Calling it with T_base_camera returns (BGR image, depth mm); randomize(rng) rebuilds the
    world with a new seed (cabinet jitter, ball places). Poses there are in wam/base_link.
    """

    def __init__(self, world_task="drawer", seed=0, params=None):
        from online_behavior_selection.common.world_description import load_world_params

        self.params = load_world_params() if params is None else params
        self.world_task = world_task
        self.capture = ViewCapture(World(self.params, world_task, seed=seed))

    def __call__(self, T_base_camera):
        view = self.capture.capture(T_base_camera)
        return view.image, view.depth_mm

    def randomize(self, rng):
        self.capture.close()  # before the next GL context (see ViewCapture)
        seed = int(rng.integers(2**31))
        self.capture = ViewCapture(World(self.params, self.world_task, seed=seed))


def sim_renderer(config=None):
    """Factory for vision/record.py --renderer: config may name `world_task` (drawer|balls)."""
    renderer = SimRenderer((config or {}).get("world_task", "drawer"))
    return renderer, renderer.randomize


__all__ = [
    "CapturedView",
    "ConfigError",
    "TaskViews",
    "UnreachableError",
    "ViewCapture",
    "ViewSet",
    "load_view_sets",
    "pose_error",
    "sample_inflations",
    "sample_poses",
    "sim_renderer",
    "SimRenderer",
]
