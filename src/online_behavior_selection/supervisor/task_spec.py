"""Task files: the paper's behaviours as data (config/tasks/*.yaml), validated on load.

A task lists its discrete states in the order of the idealised linear plan (the linear
baseline's node order; the reactive supervisor ignores the order). Each state has an FT model
(6-D Gaussian in the tool frame of doc/interfaces.md), an optional vision class, and exactly
one controller. Every error is one line naming the file, the key path and the value.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass, field

import numpy as np
import yaml

from ..common.config_check import ConfigError
from .ft_model import DIM, GaussianFtModel, is_symmetric_positive_definite
from .hmm import transition_matrix, validate_transition_matrix

CONTROLLER_TYPES = ("hold", "ibvs", "ball_servo", "impedance")
WRENCH_AXES = ("fx", "fy", "fz", "tx", "ty", "tz")

_COMMON_CONTROLLER_KEYS = {"name", "type", "hand_inflation"}
_CONTROLLER_KEYS = {
    "hold": {"reason"},
    "ibvs": {"target_view", "servo_gain"},
    "ball_servo": {"speed", "target_offset", "desired_wrench", "servo_axes", "stiffness"},
    "impedance": {
        "motion_direction",
        "speed",
        "motion_delay",
        "desired_wrench",
        "servo_axes",
        "stiffness",
        "center_on_ball",
        "center_on_contact",
    },
}
_REQUIRED_CONTROLLER_KEYS = {
    "hold": set(),
    "ibvs": {"target_view"},
    "ball_servo": {"speed"},
    "impedance": {"motion_direction", "speed"},
}
_TOP_KEYS = {
    "task",
    "description",
    "frame_convention",
    "transition",
    "initial_state",
    "ft",
    "vision",
    "views_dir",
    "states",
}
_REQUIRED_TOP_KEYS = {"task", "transition", "ft", "states"}


class TaskFileError(ConfigError):
    """A task file that must not be run. str() is one line: file, key, value, problem."""


@dataclass(frozen=True)
class ControllerSpec:
    name: str
    type: str
    hand_inflation: float = 0.0
    target_view: str = ""
    servo_gain: float = 0.0
    motion_direction: tuple = (0.0, 0.0, 0.0)
    speed: float = 0.0
    motion_delay: float = 0.0  # impedance: s after activation before the motion starts
    # ball_servo: tool origin relative to the closest ball, tool frame (m; horizontal part used)
    target_offset: tuple = (0.0, 0.0, 0.0)
    # impedance: tool y follows the detected ball ahead of the hand (msg/ControllerCommand.msg)
    center_on_ball: bool = False
    # impedance: tool y centres a contact pressing back along tool x, by its torque about tool z
    center_on_contact: bool = False
    desired_wrench: tuple = (0.0,) * DIM
    servo_axes: tuple = (False,) * DIM
    stiffness: tuple = (0.0,) * DIM
    reason: str = ""


@dataclass(frozen=True)
class StateSpec:
    name: str
    ft_mean: np.ndarray
    ft_covariance: np.ndarray
    vision_class: str | None
    controller: ControllerSpec


@dataclass
class TaskSpec:
    path: str
    task: str
    states: list
    transition: np.ndarray
    initial: np.ndarray
    vision_model: str | None = None
    vision_classes: list = field(default_factory=list)
    views_dir: str | None = None
    description: str = ""

    @property
    def state_names(self) -> list:
        return [s.name for s in self.states]

    def ft_model(self) -> GaussianFtModel:
        return GaussianFtModel(
            np.stack([s.ft_mean for s in self.states]),
            np.stack([s.ft_covariance for s in self.states]),
        )

    def vision_class_of_states(self) -> list:
        return [s.vision_class for s in self.states]


class _Ctx:
    """Carries the file name so that every error names it."""

    def __init__(self, path):
        self.path = str(path)

    def fail(self, key, value, problem):
        shown = repr(value)
        if len(shown) > 80:
            shown = shown[:77] + "..."
        raise TaskFileError(f"{self.path}: {key}: {problem} (got {shown})")

    def mapping(self, key, value, allowed, required=()):
        if not isinstance(value, dict):
            self.fail(key, value, "must be a mapping")
        for k in value:
            if k not in allowed:
                self.fail(
                    f"{key}.{k}" if key else k, value[k], f"unknown key; allowed: {sorted(allowed)}"
                )
        for k in sorted(required):
            if k not in value:
                self.fail(f"{key}.{k}" if key else k, None, "missing required key")
        return value

    def number(self, key, value, lo=-math.inf, hi=math.inf):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            self.fail(key, value, "must be a number")
        if not math.isfinite(value) or not lo <= value <= hi:
            self.fail(key, value, f"must be finite and in [{lo}, {hi}]")
        return float(value)

    def vector(self, key, value, n, lo=-math.inf, hi=math.inf):
        if not isinstance(value, (list, tuple)) or len(value) != n:
            self.fail(key, value, f"must be a list of {n} numbers")
        return tuple(self.number(f"{key}[{i}]", v, lo, hi) for i, v in enumerate(value))

    def name(self, key, value):
        if not isinstance(value, str) or not value or not value.replace("_", "").isalnum():
            self.fail(key, value, "must be a non-empty name of letters, digits and '_'")
        return value


def load_task(path) -> TaskSpec:
    """Read and validate a task file; raises TaskFileError (one line) on any problem."""
    path = pathlib.Path(path)
    ctx = _Ctx(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise TaskFileError(f"{path}: cannot read task file ({exc.strerror})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark else "?"
        raise TaskFileError(f"{path}: not valid YAML ({where})") from None
    return parse_task(data, ctx)


def parse_task(data, ctx) -> TaskSpec:
    if not isinstance(ctx, _Ctx):
        ctx = _Ctx(ctx)
    ctx.mapping("", data, _TOP_KEYS, _REQUIRED_TOP_KEYS)
    task = ctx.name("task", data["task"])

    ft = ctx.mapping(
        "ft", data["ft"], {"default_covariance_diagonal"}, {"default_covariance_diagonal"}
    )
    default_cov = np.diag(
        ctx.vector("ft.default_covariance_diagonal", ft["default_covariance_diagonal"], DIM, 1e-12)
    )

    raw_states = data["states"]
    if not isinstance(raw_states, list) or len(raw_states) < 2:
        ctx.fail("states", raw_states, "must be a list of at least 2 states")
    states = []
    seen = set()
    for i, raw in enumerate(raw_states):
        key = f"states[{i}]"
        ctx.mapping(key, raw, {"name", "ft", "vision_class", "controller"}, {"name", "ft"})
        name = ctx.name(f"{key}.name", raw["name"])
        if name in seen:
            ctx.fail(f"{key}.name", name, "duplicate state name")
        seen.add(name)
        key = f"states.{name}"
        ft_raw = ctx.mapping(
            f"{key}.ft", raw["ft"], {"mean", "covariance_diagonal", "covariance"}, {"mean"}
        )
        mean = np.array(ctx.vector(f"{key}.ft.mean", ft_raw["mean"], DIM))
        if "covariance" in ft_raw and "covariance_diagonal" in ft_raw:
            ctx.fail(f"{key}.ft", ft_raw, "give covariance or covariance_diagonal, not both")
        if "covariance" in ft_raw:
            rows = ft_raw["covariance"]
            if not isinstance(rows, list) or len(rows) != DIM:
                ctx.fail(f"{key}.ft.covariance", rows, "must be 6 rows of 6 numbers")
            cov = np.array(
                [ctx.vector(f"{key}.ft.covariance[{r}]", row, DIM) for r, row in enumerate(rows)]
            )
        elif "covariance_diagonal" in ft_raw:
            cov = np.diag(
                ctx.vector(f"{key}.ft.covariance_diagonal", ft_raw["covariance_diagonal"], DIM)
            )
        else:
            cov = default_cov.copy()
        if not is_symmetric_positive_definite(cov):
            ctx.fail(f"{key}.ft.covariance", cov.tolist(), "must be symmetric positive definite")
        vision_class = raw.get("vision_class")
        if vision_class is not None:
            vision_class = ctx.name(f"{key}.vision_class", vision_class)
        if "controller" not in raw:
            ctx.fail(f"{key}.controller", None, "every state needs a controller")
        controller = parse_controller(raw["controller"], f"{key}.controller", ctx)
        states.append(StateSpec(name, mean, cov, vision_class, controller))

    names = [s.name for s in states]
    k = len(states)
    A = parse_transition(data["transition"], k, ctx)

    initial = np.full(k, 1.0 / k)
    if data.get("initial_state") is not None:
        init = data["initial_state"]
        if init not in names:
            ctx.fail("initial_state", init, f"not a state; states: {names}")
        # most of the mass on the named state, the rest spread like the transition model's
        initial = A[:, names.index(init)].copy()

    vision_model = None
    vision_classes = []
    if data.get("vision") is not None:
        vis = ctx.mapping("vision", data["vision"], {"model", "classes"})
        vision_model = vis.get("model")
        if vision_model is not None and (not isinstance(vision_model, str) or not vision_model):
            ctx.fail("vision.model", vision_model, "must be a file path or null")
        if vis.get("classes") is not None:
            cls = vis["classes"]
            if not isinstance(cls, list) or not cls:
                ctx.fail("vision.classes", cls, "must be a non-empty list of class names")
            vision_classes = [ctx.name(f"vision.classes[{i}]", c) for i, c in enumerate(cls)]
            for s in states:
                if s.vision_class is not None and s.vision_class not in vision_classes:
                    ctx.fail(
                        f"states.{s.name}.vision_class",
                        s.vision_class,
                        f"not in vision.classes {vision_classes}",
                    )
    if vision_model is not None and not vision_classes:
        ctx.fail("vision.classes", None, "required when vision.model is set")
    if vision_classes and any(s.vision_class is None for s in states):
        missing = [s.name for s in states if s.vision_class is None]
        ctx.fail("states", missing, "with vision classes configured every state needs vision_class")

    views_dir = data.get("views_dir")
    if views_dir is not None and (not isinstance(views_dir, str) or not views_dir):
        ctx.fail("views_dir", views_dir, "must be a directory path")
    for s in states:
        if s.controller.type == "ibvs" and views_dir is None:
            ctx.fail(
                f"states.{s.name}.controller.target_view",
                s.controller.target_view,
                "ibvs controllers need a top-level views_dir",
            )
    description = data.get("description", "")
    if not isinstance(description, str):
        ctx.fail("description", description, "must be text")
    return TaskSpec(
        path=ctx.path,
        task=task,
        states=states,
        transition=A,
        initial=initial,
        vision_model=vision_model,
        vision_classes=vision_classes,
        views_dir=views_dir,
        description=description.strip(),
    )


def parse_transition(raw, k, ctx) -> np.ndarray:
    ctx.mapping("transition", raw, {"self_probability", "matrix"})
    if ("self_probability" in raw) == ("matrix" in raw):
        ctx.fail("transition", raw, "give exactly one of self_probability or matrix")
    if "self_probability" in raw:
        p = ctx.number("transition.self_probability", raw["self_probability"], 0.0, 1.0)
        if p == 0.0:
            ctx.fail("transition.self_probability", p, "must be > 0")
        return transition_matrix(k, p)
    rows = raw["matrix"]
    if not isinstance(rows, list) or len(rows) != k:
        ctx.fail("transition.matrix", rows, f"must be {k} rows of {k} numbers (one per state)")
    A = np.array(
        [ctx.vector(f"transition.matrix[{r}]", row, k, 0.0, 1.0) for r, row in enumerate(rows)]
    )
    try:
        return validate_transition_matrix(A, k)
    except ValueError as exc:
        ctx.fail("transition.matrix", A.tolist(), str(exc))


def parse_controller(raw, key, ctx) -> ControllerSpec:
    if not isinstance(raw, dict):
        ctx.fail(key, raw, "must be a mapping with name and type")
    ctype = raw.get("type")
    if ctype not in CONTROLLER_TYPES:
        ctx.fail(f"{key}.type", ctype, f"unknown controller type; known: {list(CONTROLLER_TYPES)}")
    allowed = _COMMON_CONTROLLER_KEYS | _CONTROLLER_KEYS[ctype]
    ctx.mapping(key, raw, allowed, {"name", "type"} | _REQUIRED_CONTROLLER_KEYS[ctype])
    fields = {
        "name": ctx.name(f"{key}.name", raw["name"]),
        "type": ctype,
        "hand_inflation": ctx.number(f"{key}.hand_inflation", raw.get("hand_inflation", 0.0), 0, 1),
    }
    if "target_view" in raw:
        fields["target_view"] = ctx.name(f"{key}.target_view", raw["target_view"])
    if "servo_gain" in raw:
        fields["servo_gain"] = ctx.number(f"{key}.servo_gain", raw["servo_gain"], 0.0, 100.0)
    if "speed" in raw:
        fields["speed"] = ctx.number(f"{key}.speed", raw["speed"], 0.0, 0.5)
    if "motion_delay" in raw:
        fields["motion_delay"] = ctx.number(f"{key}.motion_delay", raw["motion_delay"], 0.0, 30.0)
    if "motion_direction" in raw:
        d = np.array(ctx.vector(f"{key}.motion_direction", raw["motion_direction"], 3))
        n = np.linalg.norm(d)
        if abs(n - 1.0) > 1e-6:
            ctx.fail(f"{key}.motion_direction", raw["motion_direction"], "must be a unit vector")
        fields["motion_direction"] = tuple(d)
    if "target_offset" in raw:
        # beyond 0.5 m the hand would not reach the ball it servos on
        offset = ctx.vector(f"{key}.target_offset", raw["target_offset"], 3, -0.5, 0.5)
        fields["target_offset"] = tuple(offset)
    for flag in ("center_on_ball", "center_on_contact"):
        if flag in raw:
            if not isinstance(raw[flag], bool):
                ctx.fail(f"{key}.{flag}", raw[flag], "must be true or false")
            fields[flag] = raw[flag]
    if "desired_wrench" in raw:
        fields["desired_wrench"] = ctx.vector(
            f"{key}.desired_wrench", raw["desired_wrench"], DIM, -50, 50
        )
    if "stiffness" in raw:
        fields["stiffness"] = ctx.vector(f"{key}.stiffness", raw["stiffness"], DIM, 0.0)
    if "servo_axes" in raw:
        axes = raw["servo_axes"]
        if not isinstance(axes, list) or any(a not in WRENCH_AXES for a in axes):
            ctx.fail(
                f"{key}.servo_axes", axes, f"must be a list of axis names from {list(WRENCH_AXES)}"
            )
        if len(set(axes)) != len(axes):
            ctx.fail(f"{key}.servo_axes", axes, "lists an axis twice")
        fields["servo_axes"] = tuple(a in axes for a in WRENCH_AXES)
        if "desired_wrench" not in raw:
            ctx.fail(f"{key}.desired_wrench", None, "required when servo_axes is given")
    if "reason" in raw:
        if not isinstance(raw["reason"], str):
            ctx.fail(f"{key}.reason", raw["reason"], "must be text")
        fields["reason"] = raw["reason"]
    return ControllerSpec(**fields)


def check_task_main(argv=None):
    """`check_task FILE...`: validate task files without ROS; one line per file; exits."""
    raise SystemExit(_check_task(argv))


def _check_task(argv) -> int:
    import sys

    files = sys.argv[1:] if argv is None else argv
    if not files:
        print("usage: check_task TASK_FILE [TASK_FILE ...]", file=sys.stderr)
        return 2
    status = 0
    for f in files:
        try:
            t = load_task(f)
        except TaskFileError as exc:
            print(f"error: {exc}", file=sys.stderr)
            status = 1
        else:
            print(f"{f}: ok, task {t.task}, states {', '.join(t.state_names)}")
    return status
