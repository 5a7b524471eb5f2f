"""View sets: the one file format of the training views and IBVS goal views, its loader and its
seeded pose sampler (pure: numpy and the common helpers; renderers and IK live elsewhere).

Read by tools/record_sim_views.py through simulation/view_capture.py (config/views/
view_sets.yaml, poses in the drawer front frame, camera placed by IK in MuJoCo) and by
`record_views render` (any "camera pose -> image" renderer, poses in the renderer's frame, e.g.
config/vision/synthetic_drawer_views.yaml for the synthetic plane scene of synthetic.py):

    tasks:
      <task>:                      # drawer_opening | ball_grasping
        views_per_world: N         # consecutive samples of a set sharing one seeded world
        goal_views: {view_id: set} # the IBVS goal views: the centre views of these sets
        classes:
          <set name>: {kind, eye, target, [up], count, seed, held_out_count, held_out_seed,
                       [class], [hand_inflation], [angle_deg], ...the kind's keys}

A set labels its views with its own name, or with `class` (another set's name: e.g. hard
negatives of a class). eye / target / up give its centre view (camera optical frame: z toward
the target, image top toward `up`, default [0, 0, 1]); sizes in metres, angles in degrees:

- sphere: eye uniform in a ball of `radius` around `eye`, orientation of the centre view;
- disk: eye uniform in a disk of `radius` in the plane spanned by `disk_axes` of the frame
  (default [y, z]), orientation of the centre view;
- range: eye at a distance in `distance` [lo, hi] from the target, in a direction turned from
  the centre's (eye - target) by `azimuth_deg` about `axis` (default [0, 0, 1]) and by
  `elevation_deg` toward it (a number a: uniform in [-a, a]; or [lo, hi]), none nearer the
  centre direction than `min_off_axis_deg`; looking at the target moved by up to
  `target_jitter` per axis; `translate` [dx, dy, dz] moves eye and target together by up to that
  much per axis.

Every kind then turns the orientation by up to `angle_deg` about a random axis.
`hand_inflation` (a number or [lo, hi], uniform) is the soft hand's inflation of each view, for
renderers that model the hand. Sampling is seeded: the same (set, seed) gives the same poses
on every machine; the recorders draw the training views with `seed`, the held-out ones with
`held_out_seed`, and start a new world (scene) every `views_per_world` views of a set.
Every key is checked and unknown keys are refused: a bad file stops its reader with one line
naming the file, the key and the value (common.config_check.ConfigError).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.config_check import Checker, ConfigError, load_yaml
from ..common.geometry import look_at, rotation_about, transform, view_is_degenerate

KINDS = ("sphere", "disk", "range")
# task -> simulator layout (drawer | balls)
WORLD_TASKS = {"drawer_opening": "drawer", "ball_grasping": "balls"}
SPLITS = ("train", "held_out")
Z_AXIS = (0.0, 0.0, 1.0)


@dataclass
class ViewSet:
    label: str  # the vision class its views are labelled with
    kind: str
    eye: np.ndarray  # centre view
    target: np.ndarray
    up: np.ndarray
    radius: float = 0.0
    angle_deg: float = 0.0
    disk_axes: tuple = (1, 2)
    distance: tuple = (1.0, 1.0)
    azimuth_deg: tuple = (0.0, 0.0)  # [lo, hi]
    elevation_deg: tuple = (0.0, 0.0)  # [lo, hi], positive toward `axis`
    axis: np.ndarray = None  # range: the azimuth's axis (default z)
    min_off_axis_deg: float = 0.0  # range: no view nearer the centre direction than this
    target_jitter: float = 0.0
    translate: tuple = (0.0, 0.0, 0.0)
    hand_inflation: tuple = (0.0, 0.0)  # [lo, hi]: the soft hand's inflation, uniform
    count: int = 1
    seed: int = 0
    held_out_count: int = 0
    held_out_seed: int = 1

    def __post_init__(self):
        if self.axis is None:
            self.axis = np.array(Z_AXIS)

    def centre_pose(self):
        """T_frame_camera of the centre view."""
        return look_at(self.eye, self.target, self.up)

    def split(self, split):
        """(count, seed) of a split: train | held_out."""
        if split == "train":
            return self.count, self.seed
        if split == "held_out":
            return self.held_out_count, self.held_out_seed
        raise ValueError(f"split must be one of {SPLITS}, got {split!r}")


@dataclass
class TaskViews:
    task: str  # task file name, e.g. drawer_opening
    world_task: str  # simulator layout: drawer | balls
    classes: list  # vision classes, in file order (a set's `class`, or its name)
    view_sets: dict  # set name -> ViewSet
    goal_views: dict  # view_id -> name of the view set whose centre is the goal view
    views_per_world: int  # consecutive samples sharing one seeded world (cabinet, balls)


def world_seed(split_seed, sample_index, views_per_world):
    """Seed of the world (cabinet jitter, ball places) of one sample: new every few views."""
    return split_seed * 100_000 + sample_index // views_per_world


# --- sampling --------------------------------------------------------------------------------
def _jitter(T, rng, angle_deg):
    axis = rng.normal(size=3)
    R = rotation_about(axis, math.radians(angle_deg) * rng.random())
    return transform(T[:3, :3] @ R, T[:3, 3])


def sample_poses(view_set, count, seed):
    """`count` camera poses (4x4, in the file's frame) of the view set, deterministic in `seed`."""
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
            side = np.cross(s.axis, direction)
            if np.linalg.norm(side) > 1e-9:  # tilt toward/away from the axis about the side
                direction = rotation_about(side, -elevation) @ direction
            direction = rotation_about(s.axis, azimuth) @ direction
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
        azimuth = rng.uniform(*s.azimuth_deg)
        elevation = rng.uniform(*s.elevation_deg)
        if math.hypot(azimuth, elevation) >= s.min_off_axis_deg:
            return math.radians(azimuth), math.radians(elevation)


def sample_inflations(view_set, count, seed):
    """Hand inflation of each of `count` views (its own stream: poses do not shift with it)."""
    rng = np.random.default_rng([seed, 1])
    return rng.uniform(*view_set.hand_inflation, count)


# --- loading ---------------------------------------------------------------------------------
def _vector3(checker, key, default=None):
    if default is not None and key not in checker.data:
        return np.asarray(default, float)
    return np.asarray(checker.vector(key, 3, -5.0, 5.0))


def _interval(checker, key, lo, hi, symmetric):
    """[low, high] within [lo, hi]; with `symmetric`, a number a means [-a, a] (a in [0, hi]),
    else a number means [a, a]."""
    value = checker.data.get(key)
    if isinstance(value, list):
        low, high = checker.vector(key, 2, lo, hi)
        if low > high:
            checker.fail(key, value, "must be [low, high] with low <= high")
        return low, high
    if symmetric:
        a = checker.number(key, 0.0, hi)
        return -a, a
    a = checker.number(key, lo, hi)
    return a, a


def _range_keys(checker, s):
    lo, hi = checker.vector("distance", 2, 0.01, 5.0)
    if lo > hi:
        checker.fail("distance", [lo, hi], "must be [low, high] with low <= high")
    s.distance = (lo, hi)
    s.azimuth_deg = _interval(checker, "azimuth_deg", -90.0, 90.0, symmetric=True)
    s.elevation_deg = _interval(checker, "elevation_deg", -80.0, 80.0, symmetric=True)
    if "axis" in checker.data:
        s.axis = _vector3(checker, "axis")
        if np.linalg.norm(s.axis) < 1e-6:
            checker.fail("axis", s.axis.tolist(), "must not be zero")
    if "min_off_axis_deg" in checker.data:
        s.min_off_axis_deg = checker.number("min_off_axis_deg", 0.0, 90.0)
        corner = math.hypot(max(map(abs, s.azimuth_deg)), max(map(abs, s.elevation_deg)))
        if s.min_off_axis_deg >= 0.95 * corner:
            checker.fail(
                "min_off_axis_deg",
                s.min_off_axis_deg,
                "leaves almost none of the azimuth x elevation box (must be below 95 % of "
                "its farthest corner)",
            )
    if "target_jitter" in checker.data:
        s.target_jitter = checker.number("target_jitter", 0.0, 0.5)
    if "translate" in checker.data:
        s.translate = tuple(checker.vector("translate", 3, 0.0, 0.5))


def _view_set(name, checker, classes):
    kind = checker.choice("kind", KINDS)
    # several sets may label their views with one class (e.g. hard negatives of a class)
    label = checker.choice("class", classes) if "class" in checker.data else name
    s = ViewSet(
        label=label,
        kind=kind,
        eye=_vector3(checker, "eye"),
        target=_vector3(checker, "target"),
        up=_vector3(checker, "up", Z_AXIS),
        count=checker.number("count", 1, 100000, integer=True),
        seed=checker.number("seed", 0, 2**31, integer=True),
        held_out_count=checker.number("held_out_count", 0, 100000, integer=True),
        held_out_seed=checker.number("held_out_seed", 0, 2**31, integer=True),
    )
    if "hand_inflation" in checker.data:
        s.hand_inflation = _interval(checker, "hand_inflation", 0.0, 1.0, symmetric=False)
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
        _range_keys(checker, s)
    if np.linalg.norm(s.eye - s.target) < 1e-3:
        checker.fail("eye", s.eye.tolist(), "must differ from 'target'")
    if view_is_degenerate(s.eye, s.target, s.up):
        checker.fail("up", s.up.tolist(), "is parallel to the view direction eye -> target")
    checker.finish()
    return s


def parse_view_sets(data, source):
    """Every task's view sets (task -> TaskViews) of a mapping read from `source`."""
    root = Checker(str(source), data)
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


def load_view_sets(path):
    """Every task's view sets of a view-set file; ConfigError names file, key and value."""
    return parse_view_sets(load_yaml(path), path)


def load_task_views(path, task):
    """One task's TaskViews of a view-set file; ConfigError if the file has no such task."""
    tasks = load_view_sets(path)
    if task not in tasks:
        raise ConfigError(f"{path}: key 'tasks.{task}' is missing (has {sorted(tasks)})")
    return tasks[task]


__all__ = [
    "ConfigError",
    "KINDS",
    "SPLITS",
    "TaskViews",
    "ViewSet",
    "WORLD_TASKS",
    "load_task_views",
    "load_view_sets",
    "parse_view_sets",
    "sample_inflations",
    "sample_poses",
    "world_seed",
]
