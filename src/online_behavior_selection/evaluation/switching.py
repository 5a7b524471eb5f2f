"""Switching measured against the truth: how much of a trial the supervisor's state was the
simulator's true phase, where it was not, and how often each of them changed (pure, no ROS).

What is compared. A record (evaluation/monitor.py `timelines()`) keeps changes only:
`timeline.true_phase` [[t, phase]] (the simulator's `/sim/ground_truth/phase`, stamped when the
monitor received it), `timeline.map_state` [[t, state]] (the Belief's `map_state`, stamped with
the FT sample it was computed from), `timeline.controller` [[t, controller, sequence]] and
`outcome.sim_duration_s`. Each value holds from its time until the next change; the last one
until the end of the trial (the episode's start plus `sim_duration_s`). Time is weighted over
the span where both sides are known: from the later of their first entries to the end.

Which state is the supervisor's. The Belief's `map_state` is the argmax of the HMM filter for
both methods (supervisor/core.py: the filter runs whatever the selector; supervisor/node.py
publishes `names[map_index]`). The reactive selector runs the MAP state's controller (its
hysteresis is off in the shipped configuration), so for reactive the decision state is
`timeline.map_state`. The linear selector ignores the filter: its current node is the state
whose controller the supervisor commands, so for linear the decision state is
`timeline.controller` mapped to states by the task file (config/tasks/<task>.yaml: one
controller per state). A HOLD command (taring at the start, stale inputs) does not move the
linear node, so it keeps the node named last; before the first named node it is unknown. Both are
also compared for both methods: `map_agreement` (for linear, what the filter would have chosen)
and `controller_agreement` (for reactive, what ran, which differs from the MAP only with
hysteresis on or during holds).

True phases against task states. The simulator's phase names (simulation/ground_truth.py) are
the task files' state names in both tasks, and TRUE_PHASE_TO_STATE maps them one to one (a
different naming is mapped there). The simulator's rules do not all mark the moments the task's
states mean; where a record can tell the task's moment, `true_states` moves the boundary there
(TASK_MOMENTS, applied to every agreement and confusion figure; `phase_agreement` keeps the
comparison with the phases by name alone). Where it cannot, some disagreement is by definition:

Drawer opening
- free_space: none of the rules below; the task state is "sees the drawer from afar" (vision
  class drawer_far, no force), which its IBVS leaves only when the pre-grasp view matches.
- pregrasp: tool within 0.15 m in front of the plate, approach within 30 deg of its normal; the
  task state is the pre-grasp view (a 2.5 cm sphere around a view 0.12 m from the plate, no
  force), so the truth says pregrasp while the IBVS is still converging.
- front_plate_contact: any hand contact with the plate or the handle, from the first touch; the
  task state's FT model is the plate pushed by the slide, reached a moment later.
- handle_grasped: >= 2 finger links on the handle and inflation >= 0.5; the task state is the
  hand on the handle (pressing on it, then pulling) and its controller is the one that inflates
  the hand, so the task state begins as the fingers land on the bar, the truth only once the
  hand has inflated. Moved (TASK_MOMENTS): once the truth has said handle_grasped, its
  front_plate_contact counts as handle_grasped until the truth says free_space or pregrasp:
  while the hand pulls, its >= 2 finger links on the bar come and go, and the truth falls back
  to contact with the hand still holding the handle (the FT fit's `--persist` rule, the same
  reason).
- drawer_open: the simulator's rule is opening >= 0.20 m; the task state is the drawer open,
  whose FT model is the pull against the stop (Fz = +5, at 0.30 m), and the task is done at
  the success opening (evaluation/monitor.py: 0.9 of the travel, 0.27 m). Moved
  (TASK_MOMENTS): drawer_open before the record's success moment counts as handle_grasped (the
  hand is still pulling, which is what the task calls handle_grasped), from it on as
  drawer_open; a trial that never succeeds never reaches drawer_open.

Ball grasping
- view_front, view_high, view_steep, top_down: the tool's approach below horizontal (< 25,
  25-50, 50-70, >= 70 deg); the task states are the trained views (18, 46, 60, 74 deg, doc/
  vision_training_sim.md), so the truth changes at the thresholds between two views, the
  vision classes where the images look alike.
- pushing_down: the hand touches a ball or any drawer geom (not the plate), from the first
  touch; the task state's FT model is the slide on the floor (Fx = -4, Fz = -3). While a ball
  is carried out in the hand the truth is pushing_down too (the hand touches a ball), while
  the task is still in pushing_front_plate, lifting.
- pushing_front_plate: the hand touches the plate, or a ball that touches it; the task state's
  FT model is the plate reached (Fx = -8), some newtons after the first touch.
"""

from __future__ import annotations

import pathlib
import statistics

PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[3]
TASK_DIR = PACKAGE_ROOT / "config" / "tasks"

# The simulator's true phase -> the task state meaning the same thing (see the module's notes
# for where they are not the same moment). A phase missing here is compared under its own name.
TRUE_PHASE_TO_STATE = {
    "drawer_opening": {
        "free_space": "free_space",
        "pregrasp": "pregrasp",
        "front_plate_contact": "front_plate_contact",
        "handle_grasped": "handle_grasped",
        "drawer_open": "drawer_open",
    },
    "ball_grasping": {
        "view_front": "view_front",
        "view_high": "view_high",
        "view_steep": "view_steep",
        "top_down": "top_down",
        "pushing_down": "pushing_down",
        "pushing_front_plate": "pushing_front_plate",
    },
}

# Where the simulator's phase boundaries are moved to the task's moments (module notes):
# until_success {phase: state}: before the record's success moment the phase counts as state;
# persist {state: (phase, ...)}: after the state, these phases count as it until another comes.
TASK_MOMENTS = {
    "drawer_opening": {
        "until_success": {"drawer_open": "handle_grasped"},
        "persist": {"handle_grasped": ("front_plate_contact",)},
    },
}

HOLD_CONTROLLER = "hold"  # supervisor/core.py hold_fields: a HOLD command's controller name


def controller_states(task, task_dir=TASK_DIR) -> dict:
    """{controller name: state} of a task file (each state has exactly one controller)."""
    from ..supervisor.task_spec import load_task

    spec = load_task(pathlib.Path(task_dir) / f"{task}.yaml")
    return {s.controller.name: s.name for s in spec.states}


def _value_changes(changes) -> list:
    """[[t, value]] with consecutive repeats dropped (values may be None = unknown)."""
    out = []
    for t, value in changes:
        if not out or out[-1][1] != value:
            out.append([float(t), value])
    return out


def controller_node_changes(controller_timeline, states_of) -> list:
    """[[t, state]] of the state whose controller ran; a HOLD keeps the state named last (None
    before the first one); a controller the task file does not name is unknown (None)."""
    changes, current = [], None
    for t, name, *_seq in controller_timeline:
        if name == HOLD_CONTROLLER:
            value = current
        else:
            value = states_of.get(name)
            current = value
        changes.append([t, value])
    return _value_changes(changes)


def segments(changes, end) -> list:
    """[(t0, t1, value)] of a change list: each value holds until the next change, the last
    until `end`; segments of zero or negative length are dropped."""
    out = []
    for i, (t, value) in enumerate(changes):
        t1 = float(changes[i + 1][0]) if i + 1 < len(changes) else float(end)
        t1 = min(t1, float(end))
        if t1 > float(t):
            out.append((float(t), t1, value))
    return out


def overlap_seconds(truth_changes, decided_changes, end) -> dict:
    """{(true value, decided value): seconds} over the time both are known (not None)."""
    out = {}
    truth, decided = segments(truth_changes, end), segments(decided_changes, end)
    i = j = 0
    while i < len(truth) and j < len(decided):
        a0, a1, a = truth[i]
        b0, b1, b = decided[j]
        lo, hi = max(a0, b0), min(a1, b1)
        if hi > lo and a is not None and b is not None:
            out[(a, b)] = out.get((a, b), 0.0) + hi - lo
        if a1 <= b1:
            i += 1
        else:
            j += 1
    return out


def agreement(overlap) -> float | None:
    """Fraction of the known time in which both sides name the same state; None if no time."""
    total = sum(overlap.values())
    if total <= 0.0:
        return None
    return sum(s for (a, b), s in overlap.items() if a == b) / total


def episode_end(record) -> float | None:
    """The trial's end in the timelines' clock: the monitor's start (its first message, within
    milliseconds of the timelines' first entries) plus `outcome.sim_duration_s`."""
    tl = record.get("timeline") or {}
    duration = (record.get("outcome") or {}).get("sim_duration_s")
    firsts = [
        float(tl[k][0][0]) for k in ("controller", "true_phase", "map_state", "belief") if tl.get(k)
    ]
    if duration is None or not firsts:
        return None
    return min(firsts) + float(duration)


def success_moment(record) -> float | None:
    """The trial's success in the timelines' clock (the monitor's start, as in episode_end,
    plus `outcome.success_time_s`); None without success."""
    end = episode_end(record)
    outcome = record.get("outcome") or {}
    success_s, duration = outcome.get("success_time_s"), outcome.get("sim_duration_s")
    if end is None or success_s is None or duration is None:
        return None
    return end - float(duration) + float(success_s)


def true_states(record, phase_to_state=None, moments=None) -> list:
    """The true phase as task states, [[t, state]]: each phase by name (phase_to_state), with the
    boundaries the record can place at the task's moments moved there (`moments`, by default
    TASK_MOMENTS of the record's task; {} = by name only)."""
    tl = record.get("timeline") or {}
    if phase_to_state is None:
        phase_to_state = TRUE_PHASE_TO_STATE.get(record["task"], {})
    if moments is None:
        moments = TASK_MOMENTS.get(record["task"], {})
    named = [[float(t), phase_to_state.get(p, p)] for t, p in tl.get("true_phase") or []]
    until = moments.get("until_success") or {}
    if until:
        success = success_moment(record)
        out = [
            [t, until[state] if state in until and (success is None or t < success) else state]
            for t, state in named
        ]
        # the phase that was current at the success moment is itself from then on
        current = next((s for t, s in reversed(named) if t <= success), None) if success else None
        if current in until:
            out = sorted([*out, [success, current]], key=lambda row: row[0])
        named = out
    persist = moments.get("persist") or {}
    held, out = None, []
    for t, state in named:
        if state in persist:
            held = state
        elif held is not None and state in persist[held]:
            state = held
        else:
            held = None
        out.append([t, state])
    return _value_changes(out)


def trial_switching(record, states_of=None, phase_to_state=None) -> dict | None:
    """Per trial: agreement with the true phase of the decision state (reactive: MAP; linear:
    the node whose controller ran), of the filter's MAP and of the state whose controller ran
    (for reactive the MAP's, unless hysteresis is on), the seconds of each (true state, decided
    state) pair, and the changes of each. None without the timelines."""
    tl = record.get("timeline") or {}
    truth_raw, map_raw = tl.get("true_phase"), tl.get("map_state")
    end = episode_end(record)
    if truth_raw is None or map_raw is None or end is None:
        return None
    if phase_to_state is None:
        phase_to_state = TRUE_PHASE_TO_STATE.get(record["task"], {})
    truth = true_states(record, phase_to_state)
    by_name = true_states(record, phase_to_state, moments={})
    map_changes = _value_changes([[t, s] for t, s in map_raw])
    if states_of is None:
        states_of = controller_states(record["task"])
    commanded = controller_node_changes(tl.get("controller") or [], states_of)
    decided = commanded if record["method"] == "linear" else map_changes
    pairs = overlap_seconds(truth, decided, end)
    confusion = {}
    for (a, b), s in pairs.items():
        confusion.setdefault(a, {})[b] = s
    known_decided = [c for c in decided if c[1] is not None]
    return {
        "agreement": agreement(pairs),
        "map_agreement": agreement(overlap_seconds(truth, map_changes, end)),
        "controller_agreement": agreement(overlap_seconds(truth, commanded, end)),
        "phase_agreement": agreement(overlap_seconds(by_name, decided, end)),
        "known_s": sum(pairs.values()),
        "confusion_s": confusion,
        "true_phase_changes": max(0, len(truth) - 1),
        "map_changes": max(0, len(map_changes) - 1),
        "decision_changes": max(0, len(known_decided) - 1),
        "controller_switches": (record.get("outcome") or {}).get("controller_switches"),
    }


def _spread(values) -> dict | None:
    values = [v for v in values if v is not None]
    if not values:
        return None
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def confusion_matrix(per_trial, states) -> dict:
    """Seconds summed over trials, rows = true phase (as task state), columns = decided state;
    rows normalised (None for a phase that never occurred). Phases or states outside `states`
    get rows/columns of their own after the task's."""
    rows, cols = list(states), list(states)
    total = {}
    for trial in per_trial:
        for a, row in trial["confusion_s"].items():
            if a not in rows:
                rows.append(a)
            for b, s in row.items():
                if b not in cols:
                    cols.append(b)
                total[(a, b)] = total.get((a, b), 0.0) + s
    seconds = [[round(total.get((a, b), 0.0), 3) for b in cols] for a in rows]
    fractions = []
    for row in seconds:
        s = sum(row)
        fractions.append([round(x / s, 4) for x in row] if s > 0 else [None] * len(row))
    return {"rows": rows, "columns": cols, "seconds": seconds, "row_fractions": fractions}


def cell_switching(records, states_of=None, phase_to_state=None) -> dict | None:
    """The switching figures of one cell's finished records (median, min, max per trial, and
    the confusion matrix summed over its trials); None if no record has the timelines."""
    per_trial = [trial_switching(r, states_of, phase_to_state) for r in records]
    per_trial = [p for p in per_trial if p is not None]
    if not per_trial:
        return None
    states = []
    for r in records:
        states = list((r.get("timeline") or {}).get("states") or [])
        if states:
            break
    method = records[0]["method"]
    return {
        "decision_state": "linear node (controller timeline)"
        if method == "linear"
        else "MAP state",
        "trials": len(per_trial),
        **{
            key: _spread(p[key] for p in per_trial)
            for key in (
                "agreement",
                "map_agreement",
                "controller_agreement",
                "phase_agreement",
                "true_phase_changes",
                "map_changes",
                "decision_changes",
                "controller_switches",
            )
        },
        "confusion": confusion_matrix(per_trial, states),
    }
