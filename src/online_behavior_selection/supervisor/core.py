"""The supervisor's core: filter, measurement models and selector, with no ROS in it.

One `update` per filter cycle (the mean processed wrench of its samples, see
wrench_processing.CycleAverager): predict with A, update with the FT likelihood and
with the vision evidence that arrived since the previous update (each image is used once),
then select. A decision names exactly one state, hence exactly one controller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .hmm import HmmFilter
from .selectors import make_selector
from .task_spec import WRENCH_AXES, ControllerSpec, TaskSpec


@dataclass(frozen=True)
class Decision:
    stamp: float
    belief: np.ndarray
    ft_log_likelihood: np.ndarray
    vision_log_likelihood: np.ndarray
    map_index: int
    selected_index: int
    changed: bool
    sequence: int


class SupervisorCore:
    def __init__(
        self, task: TaskSpec, method: str = "reactive", vision_classes=None, **selector_options
    ):
        self.task = task
        self.method = method
        self.ft_model = task.ft_model()
        self.filter = HmmFilter(task.transition, task.initial)
        self.selector = make_selector(method, len(task.states), **selector_options)
        self._state_class_index = None
        if vision_classes is not None:
            self.set_vision_classes(vision_classes)
        self._pending_vision = None
        self.sequence = 0
        self.selected = None

    @property
    def state_names(self):
        return self.task.state_names

    @property
    def uses_vision(self) -> bool:
        return self._state_class_index is not None

    def set_vision_classes(self, classes) -> None:
        """Map the classifier's class order onto states (several states may share a class)."""
        classes = list(classes)
        missing = [c for c in self.task.vision_class_of_states() if c not in classes]
        if missing:
            raise ValueError(f"vision classes {classes} lack {sorted(set(missing))}")
        self._state_class_index = np.array(
            [classes.index(c) for c in self.task.vision_class_of_states()]
        )

    def vision_log_likelihood(self, class_log_proba) -> np.ndarray:
        k = len(self.task.states)
        if class_log_proba is None or self._state_class_index is None:
            return np.full(k, np.nan)
        lp = np.asarray(class_log_proba, dtype=float).reshape(-1)
        if lp.size <= int(self._state_class_index.max()):
            return np.full(k, np.nan)
        return lp[self._state_class_index]

    def add_vision_evidence(self, class_log_proba) -> None:
        """Queue one image's class log-probabilities (None: that image gave no evidence)."""
        ll = self.vision_log_likelihood(class_log_proba)
        if not np.all(np.isnan(ll)):
            self._pending_vision = ll

    def update(self, wrench, stamp: float) -> Decision:
        ft_ll = self.ft_model.log_likelihood(wrench)
        vis_ll = self._pending_vision
        self._pending_vision = None
        if vis_ll is None:
            vis_ll = np.full(len(self.task.states), np.nan)
        belief = self.filter.step(ft_ll, vis_ll)
        map_index = int(np.argmax(belief))
        selected = self.selector.select(belief, ft_ll, vis_ll, stamp)
        changed = selected != self.selected
        if changed:
            self.sequence += 1
            self.selected = selected
        return Decision(stamp, belief, ft_ll, vis_ll, map_index, selected, changed, self.sequence)

    def reset(self) -> None:
        self.filter.reset()
        self.selector.reset()
        self._pending_vision = None
        self.selected = None
        self.sequence += 1


HOLD, IBVS, BALL_SERVO, IMPEDANCE = 0, 1, 2, 3  # ControllerCommand type constants
_TYPE_CODES = {"hold": HOLD, "ibvs": IBVS, "ball_servo": BALL_SERVO, "impedance": IMPEDANCE}


def command_fields(spec: ControllerSpec, state: str) -> dict:
    """ControllerCommand fields for one state's controller (plain Python, msg-agnostic)."""
    return {
        "state": state,
        "controller": spec.name,
        "type": _TYPE_CODES[spec.type],
        "target_view": spec.target_view,
        "servo_gain": spec.servo_gain,
        "motion_direction": tuple(spec.motion_direction),
        "speed": spec.speed,
        "motion_delay": spec.motion_delay,
        "target_offset": tuple(spec.target_offset),
        "center_on_ball": spec.center_on_ball,
        "center_on_contact": spec.center_on_contact,
        "desired_wrench": tuple(spec.desired_wrench),
        "wrench_servo_axes": tuple(spec.servo_axes),
        "stiffness": tuple(spec.stiffness),
        "hand_inflation": spec.hand_inflation,
        "reason": spec.reason,
    }


def hold_fields(reason: str) -> dict:
    return {
        "state": "",
        "controller": "hold",
        "type": HOLD,
        "target_view": "",
        "servo_gain": 0.0,
        "motion_direction": (0.0, 0.0, 0.0),
        "speed": 0.0,
        "motion_delay": 0.0,
        "target_offset": (0.0, 0.0, 0.0),
        "center_on_ball": False,
        "center_on_contact": False,
        "desired_wrench": (0.0,) * len(WRENCH_AXES),
        "wrench_servo_axes": (False,) * len(WRENCH_AXES),
        "stiffness": (0.0,) * len(WRENCH_AXES),
        "hand_inflation": -1.0,  # keep the hand as it is: holding must not drop a grasp
        "reason": reason,
    }
