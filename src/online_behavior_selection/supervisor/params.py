"""The supervisor node's parameters: read and validated in one place.

`read_parameters(get, namespace)` takes a getter (rospy.get_param in the node, a dict in tests)
and returns a frozen SupervisorParams or raises ParameterError naming the parameter.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import dataclass

from ..common.config_check import Checker, ConfigError

PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[3]
TASK_DIR = PACKAGE_ROOT / "config" / "tasks"


class ParameterError(ConfigError):
    pass


@dataclass(frozen=True)
class SupervisorParams:
    task_file: str
    method: str
    wrench_topic: str
    wrench_type: str  # "wrench" (geometry_msgs/Wrench, unstamped) | "stamped" (WrenchStamped)
    image_topic: str
    pose_topic: str
    vision_model: str | None
    tool_mass: float
    tool_com: tuple
    sensor_to_tool: tuple
    lowpass_cutoff_hz: float
    filter_rate: float
    tare_samples: int
    ft_max_abs_reading: float
    wrench_timeout: float
    pose_timeout: float
    image_timeout: float
    command_rate: float
    reactive_margin: float
    reactive_min_dwell: float
    linear_confirmations: int
    linear_window: float
    self_probability: float  # 0 = the task file's transition model
    autonomy: str  # full | confirm (operator.py)
    confirm_timeout: float
    lockstep: bool
    tool_frame: str


# The parameters an operator may change while the node runs: name -> (dynamic_reconfigure
# group, description). Their type, default and range are read_parameters' (`declarations()`),
# which cfg/Supervisor.cfg builds its config from, so each is declared once. The others name
# topics, files and the sensor set-up, which the graph is wired by.
LIVE = {
    "self_probability": (
        "filter",
        "HMM transition A_ii for every state, the rest spread evenly; 0 = as the task file says",
    ),
    "filter_rate": ("filter", "Hz of HMM updates on the cycle-mean wrench; 0 = every FT sample"),
    "lowpass_cutoff_hz": ("filter", "first-order low-pass on the compensated wrench; 0 = off"),
    "reactive_margin": ("selection", "hysteresis: probability a new MAP state must lead by"),
    "reactive_min_dwell": ("selection", "hysteresis: s a state runs before another takes over"),
    "linear_confirmations": ("selection", "linear baseline: comparisons in a row to advance"),
    "linear_window": ("selection", "linear baseline: s of sample time per comparison; 0 = each"),
    "wrench_timeout": ("inputs", "s without FT before the arm holds"),
    "pose_timeout": ("inputs", "s without the tool pose before the arm holds"),
    "image_timeout": ("inputs", "s without images before vision gives no evidence"),
    "command_rate": ("inputs", "Hz of the steady repeat of the current ControllerCommand"),
    "autonomy": ("operator", "full: the selected controller runs; confirm: a change waits"),
    "confirm_timeout": ("operator", "s a change waits for ~confirm before the supervisor pauses"),
}
RECONFIGURABLE = tuple(LIVE)


@dataclass(frozen=True)
class Declaration:
    """One parameter as read_parameters reads it."""

    name: str
    kind: str  # str | double | int | bool | vector3
    default: object
    lo: float | None = None
    hi: float | None = None
    choices: tuple = ()


def declarations() -> dict:
    """name -> Declaration of every parameter, from read_parameters itself."""
    found = {}
    read_parameters(lambda _key, default: default, declare=lambda d: found.setdefault(d.name, d))
    return found


def resolve_task_file(value: str) -> pathlib.Path:
    """A task name (config/tasks/<name>.yaml) or a path to a task file."""
    p = pathlib.Path(value)
    if p.suffix in (".yaml", ".yml"):
        return p if p.is_absolute() else (pathlib.Path.cwd() / p)
    return TASK_DIR / f"{value}.yaml"


def resolve_package_path(value: str) -> pathlib.Path:
    """Relative paths in task files are relative to the package root."""
    p = pathlib.Path(value)
    return p if p.is_absolute() else PACKAGE_ROOT / p


def read_parameters(get, namespace: str = "~", declare=None) -> SupervisorParams:
    """`declare(Declaration)`, if given, is told each parameter's type, default and range."""
    declare = declare or (lambda _declaration: None)

    # the package's one checker; each error names the parameter with its namespace
    check = Checker("parameter", {}, prefix=namespace, error=ParameterError)
    fail = check.fail

    def text(name, default, choices=None):
        declare(Declaration(name, "str", default, choices=tuple(choices or ())))
        v = get(name, default)
        if not isinstance(v, str) or not v:
            fail(name, v, "must be a non-empty string")
        if choices and v not in choices:
            fail(name, v, f"must be one of {list(choices)}")
        return v

    def number(name, default, lo=-math.inf, hi=math.inf, integer=False):
        declare(Declaration(name, "int" if integer else "double", default, lo, hi))
        v = get(name, default)
        if integer and isinstance(v, float) and v.is_integer():
            v = int(v)  # 50.0 from a YAML file or a tool is the integer 50
        return check.check_number(name, v, lo, hi, integer)

    def vector3(name, default):
        declare(Declaration(name, "vector3", list(default)))
        return tuple(check.check_vector(name, get(name, default), 3))

    def flag(name, default):
        declare(Declaration(name, "bool", default))
        v = get(name, default)
        if not isinstance(v, bool):
            fail(name, v, "must be true or false")
        return v

    task_value = text("task", "drawer_opening")
    task_file = resolve_task_file(task_value)
    if not task_file.is_file():
        fail("task", task_value, f"no task file {task_file}")
    declare(Declaration("vision_model", "str", ""))
    vision_model = get("vision_model", "")
    if not isinstance(vision_model, str):
        fail("vision_model", vision_model, "must be a path string ('' = as the task file says)")
    return SupervisorParams(
        task_file=str(task_file),
        method=text("method", "reactive", ("reactive", "linear")),
        wrench_topic=text("wrench_topic", "/fts/fts_states"),
        wrench_type=text("wrench_type", "wrench", ("wrench", "stamped")),
        image_topic=text("image_topic", "/camera/color/image_raw"),
        pose_topic=text("pose_topic", "/wam/pose"),
        vision_model=vision_model or None,
        tool_mass=number("tool_mass", 0.0, 0.0, 20.0),
        tool_com=vector3("tool_com", [0.0, 0.0, 0.0]),
        sensor_to_tool=vector3("sensor_to_tool", [0.0, 0.0, 0.0]),
        lowpass_cutoff_hz=number("lowpass_cutoff_hz", 25.0, 0.0, 1000.0),
        filter_rate=number("filter_rate", 0.0, 0.0, 10000.0),
        tare_samples=number("tare_samples", 50, 1, 100000, integer=True),
        ft_max_abs_reading=number("ft_max_abs_reading", 1000.0, 1e-3, 1e6),
        wrench_timeout=number("wrench_timeout", 0.1, 1e-3, 10.0),
        pose_timeout=number("pose_timeout", 0.2, 1e-3, 10.0),
        image_timeout=number("image_timeout", 0.5, 1e-3, 10.0),
        command_rate=number("command_rate", 10.0, 0.1, 1000.0),
        reactive_margin=number("reactive_margin", 0.0, 0.0, 0.99),
        reactive_min_dwell=number("reactive_min_dwell", 0.0, 0.0, 60.0),
        linear_confirmations=number("linear_confirmations", 1, 1, 10000, integer=True),
        linear_window=number("linear_window", 0.0, 0.0, 10.0),
        self_probability=number("self_probability", 0.0, 0.0, 1.0),
        autonomy=text("autonomy", "full", ("full", "confirm")),
        confirm_timeout=number("confirm_timeout", 30.0, 0.1, 3600.0),
        lockstep=flag("lockstep", False),
        tool_frame=text("tool_frame", "wam/tool"),
    )


def check_self_probability(value: float, n_states: int, namespace: str = "~") -> None:
    """A_ii below 1/K would make staying less likely than moving to some one other state:
    the filter would forget every state within an update. 0 keeps the task file's A."""
    if value != 0.0 and n_states > 1 and value < 1.0 / n_states:
        Checker("parameter", {}, prefix=namespace, error=ParameterError).fail(
            "self_probability",
            value,
            f"must be 0 (the task file's) or in [1/{n_states}, 1] for {n_states} states",
        )


def reconfigured(
    current: SupervisorParams, changes: dict, n_states: int, namespace: str = "~"
) -> SupervisorParams:
    """`current` with the RECONFIGURABLE values of `changes`, validated exactly as at start-up;
    ParameterError names the first bad one and nothing is changed."""
    values = {name: getattr(current, name) for name in SupervisorParams.__dataclass_fields__}
    values["task"] = values.pop("task_file")
    values["vision_model"] = values["vision_model"] or ""
    values.update({k: changes[k] for k in RECONFIGURABLE if k in changes})
    new = read_parameters(lambda key, default: values.get(key, default), namespace)
    check_self_probability(new.self_probability, n_states, namespace)
    return new
