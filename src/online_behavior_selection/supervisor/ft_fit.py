"""Fit the task states' FT models to recorded wrenches (no ROS runtime; bags read with rosbags).

The paper chose each state's FT model from what the sensor reads in that state. This does the
same from recordings: every raw sample of the wrist sensor in the bags is compensated exactly as
the supervisor compensates it (supervisor/wrench_processing.py WrenchPreprocessor, built from
config/supervisor.yaml: tare over the first samples, the tool's weight from the pose, torque at
the tool origin, the low-pass), labelled with the simulator's true phase at its time (mapped to
task states as evaluation/switching.py maps them, then changed by the label rules of
LabelRules), and each state's mean and covariance is the sample mean and covariance of its
samples, pooled over the bags.

    python -m online_behavior_selection.supervisor.ft_fit --task drawer_opening BAG [BAG ...]
        [--covariance diagonal|full] [--settle S] [--min-std ... | --min-std-from-task]
        [--relabel ...] [--lead ...] [--persist ...] [--skip-after ...] [--pool ...]
        [--agreement] [--write] [--json OUT]

`--min-std` (or the task's free-space covariance, `--min-std-from-task`) floors each axis's
standard deviation: a state held still in simulation reads a spread far below any real
sensor's noise, and a density that narrow lets one odd sample decide the state. `--write` puts
the fitted `ft:` entry of every fitted state into the task file, in place, and the command in a
comment above `states:`; without it the entries are printed. States without samples keep their
models. `--agreement` also reports, per bag, how often the MAP state the recorded supervisor
published (/supervisor/belief) was the true phase and the fit label.

Bags: `run_episode ... --bag` or launch/record_bag.launch; they need the raw wrench
(`/fts/wrench_stamped`, geometry_msgs/WrenchStamped), the tool pose (`/wam/pose`) and the true
phase (`/sim/ground_truth/phase`, std_msgs/String). Scripted disturbances are read from the
bag's `/sim/disturbances` and from the episode record beside it (seed_N.json next to
seed_N.bag). On a real robot, where no simulator says the phase, any String topic that labels
the phase (e.g. one published by hand while recording) does (`--phase-topic`).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import re
import sys
import textwrap
from dataclasses import dataclass, field

import numpy as np
import yaml

from .params import PACKAGE_ROOT, read_parameters, resolve_task_file
from .task_spec import load_task
from .wrench_processing import WrenchPreprocessor, quaternion_to_matrix

AXES = ("fx", "fy", "fz", "tx", "ty", "tz")
FORCE_NORM = 6  # relabel axis "f": |(Fx, Fy, Fz)|
DEFAULT_SUPERVISOR_CONFIG = PACKAGE_ROOT / "config" / "supervisor.yaml"
DEFAULT_MIN_STD = (0.1, 0.1, 0.1, 0.01, 0.01, 0.01)  # N, N, N, N m, N m, N m


@dataclass
class LabelledWrenches:
    """Compensated wrenches of one bag: stamps (s), (N, 6) wrenches, and the state of each."""

    bag: str
    stamps: np.ndarray
    wrenches: np.ndarray
    states: list
    since_change: np.ndarray  # s since the true phase last changed (inf before any change)
    onsets: list = field(default_factory=list)  # [(t, state)]: where each true phase began
    disturbances: list = field(default_factory=list)  # [(t, text)] of the disturbance topic
    values: dict = field(default_factory=dict)  # topic -> (N,) its last value at each sample
    skipped: dict = field(default_factory=dict)  # reason -> samples


@dataclass
class StateFit:
    name: str
    samples: int
    mean: np.ndarray
    covariance: np.ndarray  # as shipped: diagonal or full, floored

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.diag(self.covariance))


def supervisor_preprocessor(config_path=DEFAULT_SUPERVISOR_CONFIG) -> WrenchPreprocessor:
    """The supervisor's WrenchPreprocessor, from its parameter file (as the node builds it)."""
    data = yaml.safe_load(pathlib.Path(config_path).read_text()) or {}
    p = read_parameters(lambda key, default: data.get(key, default), "")
    return WrenchPreprocessor(
        p.tool_mass,
        p.tool_com,
        p.sensor_to_tool,
        p.lowpass_cutoff_hz,
        p.tare_samples,
        p.ft_max_abs_reading,
    )


def _stamp(msg) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def record_disturbances(bag) -> list:
    """[(t, text)] of the disturbances of the episode record next to the bag (run_episode
    --bag writes seed_N.bag beside seed_N.json, whose timeline.disturbances has them; the
    episode's bag has no disturbance topic). [] without such a record."""
    record = pathlib.Path(bag).with_suffix(".json")
    if not record.is_file():
        return []
    try:
        data = json.loads(record.read_text())
    except (OSError, ValueError):
        return []
    rows = ((data.get("timeline") or {}).get("disturbances")) or []
    return [(float(t), str(text)) for t, text, *_ in rows]


def read_bag(
    bag,
    preprocessor: WrenchPreprocessor,
    phase_to_state: dict,
    wrench_topic="/fts/wrench_stamped",
    pose_topic="/wam/pose",
    phase_topic="/sim/ground_truth/phase",
    disturbance_topic="/sim/disturbances",
    value_topics=(),
) -> LabelledWrenches:
    """Replay one bag's wrenches through `preprocessor` (fresh tare at the bag's start), as the
    supervisor filters them: each sample stamp once (the simulator repeats its t = 0 samples),
    the pose of the same stamp or the latest before it, and the true phase last received."""
    from rosbags.highlevel import AnyReader

    stamps, wrenches, states, since, onsets, disturbances = [], [], [], [], [], []
    skipped = {"no pose yet": 0, "no phase yet": 0, "repeated stamp": 0, "taring": 0}
    rejected = 0
    R, phase, phase_t, last_stamp = None, None, None, None
    current = {topic: np.nan for topic in value_topics}
    values = {topic: [] for topic in value_topics}
    preprocessor.request_tare()
    with AnyReader([pathlib.Path(bag)]) as reader:
        topics = (wrench_topic, pose_topic, phase_topic, disturbance_topic, *value_topics)
        wanted = [c for c in reader.connections if c.topic in topics]
        found = {c.topic for c in wanted}
        missing = [t for t in (wrench_topic, pose_topic, phase_topic) if t not in found]
        if missing:
            raise ValueError(f"{bag}: no {', '.join(missing)} in the bag")
        for conn, t_bag, raw in reader.messages(connections=wanted):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == pose_topic:
                q = msg.pose.orientation
                R = quaternion_to_matrix(q.x, q.y, q.z, q.w)
            elif conn.topic == phase_topic:
                label = phase_to_state.get(msg.data, msg.data)
                if label != phase:
                    phase, phase_t = label, (t_bag / 1e9 if phase is not None else None)
                    onsets.append((t_bag / 1e9, label))
            elif conn.topic == disturbance_topic:
                disturbances.append((t_bag / 1e9, str(msg.data)))
            elif conn.topic in current:
                current[conn.topic] = float(msg.data)
            else:
                stamp_ns = _stamp(msg) or t_bag
                if last_stamp is not None and stamp_ns <= last_stamp:
                    skipped["repeated stamp"] += 1
                    continue
                if R is None:
                    skipped["no pose yet"] += 1
                    continue
                last_stamp = stamp_ns
                w = msg.wrench
                reading = [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]
                env = preprocessor.process(reading, R, stamp_ns / 1e9)
                if preprocessor.last_rejection is not None:
                    rejected += 1
                    continue
                if env is None:
                    skipped["taring"] += 1
                    continue
                if phase is None:
                    skipped["no phase yet"] += 1
                    continue
                stamps.append(stamp_ns / 1e9)
                wrenches.append(np.array(env, dtype=float))
                states.append(phase)
                since.append(np.inf if phase_t is None else stamp_ns / 1e9 - phase_t)
                for topic in value_topics:
                    values[topic].append(current[topic])
    skipped["rejected by the preprocessor"] = rejected
    disturbances += record_disturbances(bag)
    return LabelledWrenches(
        str(bag),
        np.asarray(stamps),
        np.asarray(wrenches).reshape(-1, 6),
        states,
        np.asarray(since),
        onsets,
        disturbances,
        {topic: np.asarray(v) for topic, v in values.items()},
        {k: v for k, v in skipped.items() if v},
    )


@dataclass(frozen=True)
class LabelRules:
    """How the true phase becomes the state a sample is fitted to (all empty: the true phase).

    Applied in this order:
    - above {state: (topic, value)}: a sample at which the last value on `topic` (a
      std_msgs/Float64 topic of the bag) is >= `value` is that state's, e.g. the drawer's
      drawer_open at the opening where the drawer stops; no later rule changes it.
    - relabel ((from, axis, op, bound, to), ...): a sample labelled `from` whose wrench
      component `axis` (0-5: Fx ... Tz; FORCE_NORM: |F|) is `op` ("<=" or ">=") `bound` is
      `to`'s (None: left out): a state the truth cannot mark but the wrench does, e.g. the
      drawer's fingers pressed on the bar by the blocked slide (Fx beyond what sliding on the
      plate reads) while the truth, which needs the grasp's inflation, still says contact.
    - lead {state: s}: the s seconds before each onset of the state's true phase count as the
      state (a truth that needs the state's own controller to have acted begins that late).
    - persist {state: (other, ...)}: once a sample is the state's, later samples of the other
      states stay the state's until one of any further state comes (a truth that chatters out
      of the state while the hand still does what the state means).
    - skip_after {disturbance kind: s}: the s seconds after each message on the disturbance
      topic that names the kind are left out (a push on the hand is no state's reading).
    - settle s: the first s seconds after every change of the label are left out.
    - pool ((state, ...), ...): the states of a group get one model, fitted to all their
      samples (states the sensor cannot tell apart, told apart by vision).
    """

    above: dict = field(default_factory=dict)
    relabel: tuple = ()
    lead: dict = field(default_factory=dict)
    persist: dict = field(default_factory=dict)
    skip_after: dict = field(default_factory=dict)
    settle: float = 0.0
    pool: tuple = ()

    def value_topics(self) -> tuple:
        return tuple(sorted({topic for topic, _ in self.above.values()}))


def fit_labels(rec: LabelledWrenches, rules: LabelRules = LabelRules()) -> list:
    """Each sample's state for fitting, or None (left out); see LabelRules."""
    labels = list(rec.states)
    t = rec.stamps
    fixed = np.zeros(len(labels), dtype=bool)  # set by `above`: no later rule changes them
    for state, (topic, value) in rules.above.items():
        v = rec.values.get(topic)
        if v is None:
            raise ValueError(f"{rec.bag}: no values of {topic} read")
        for i in np.flatnonzero(v >= value):
            labels[i] = state
            fixed[i] = True
    dropped = np.zeros(len(labels), dtype=bool)  # relabelled to None: left out
    for source, axis, op, bound, target in rules.relabel:
        w = rec.wrenches.reshape(-1, 6)
        x = np.linalg.norm(w[:, :3], axis=1) if axis == FORCE_NORM else w[:, axis]
        hit = x <= bound if op == "<=" else x >= bound
        for i in np.flatnonzero(hit & ~fixed):
            if labels[i] == source:
                if target is None:
                    dropped[i] = True
                else:
                    labels[i] = target
    for state, seconds in rules.lead.items():
        for onset, name in rec.onsets:
            if name == state:
                for i in np.flatnonzero((t >= onset - seconds) & (t < onset) & ~fixed):
                    labels[i] = state
    for state, others in rules.persist.items():
        holding = False
        for i, lab in enumerate(labels):
            if lab == state:
                holding = True
            elif holding and lab in others and not fixed[i]:
                labels[i] = state
            else:
                holding = False
    keep = ~dropped
    for kind, seconds in rules.skip_after.items():
        for start, text in rec.disturbances:
            if kind in text:
                keep &= ~((t >= start) & (t <= start + seconds))
    if rules.settle > 0.0:
        last_change = -np.inf
        for i in range(len(labels)):
            if i and labels[i] != labels[i - 1]:
                last_change = t[i]
            if t[i] - last_change < rules.settle:
                keep[i] = False
    return [lab if k else None for lab, k in zip(labels, keep, strict=True)]


def fit_states(
    recordings,
    state_names,
    covariance="diagonal",
    rules: LabelRules = LabelRules(),
    min_std=DEFAULT_MIN_STD,
) -> tuple[list, dict]:
    """([StateFit] for the states with samples, {state: samples} of all states).

    Pools the samples of every recording by their fit_labels() (and the states of a
    `rules.pool` group together). covariance "diagonal": per-axis variances; "full": the sample
    covariance. Either way each axis's std is floored at `min_std` (full: the floor is added to
    the diagonal where the variance falls short, which keeps the matrix positive definite)."""
    if covariance not in ("diagonal", "full"):
        raise ValueError(f"covariance must be diagonal or full, got {covariance!r}")
    floor = np.asarray(min_std, dtype=float).reshape(6) ** 2
    group_of = {name: (name,) for name in state_names}
    for group in rules.pool:
        for name in group:
            group_of[name] = tuple(group)
    pooled = {name: [] for name in state_names}
    for rec in recordings:
        labels = fit_labels(rec, rules)
        for name in state_names:
            mask = np.array([lab == name for lab in labels], dtype=bool)
            if mask.any():
                pooled[name].append(rec.wrenches[mask])
    counts = {name: int(sum(len(x) for x in pooled[name])) for name in state_names}
    fits = []
    for name in state_names:
        samples = [x for member in group_of[name] for x in pooled.get(member, [])]
        n = int(sum(len(x) for x in samples))
        if n < 2:
            continue
        x = np.vstack(samples)
        mean = x.mean(axis=0)
        if covariance == "diagonal":
            cov = np.diag(np.maximum(x.var(axis=0, ddof=1), floor))
        else:
            cov = np.cov(x, rowvar=False)
            cov = 0.5 * (cov + cov.T)
            cov[np.diag_indices(6)] += np.maximum(floor - np.diag(cov), 0.0)
        fits.append(StateFit(name, n, mean, cov))
    return fits, counts


def ft_confusion(recordings, fits, rules: LabelRules = LabelRules()) -> dict:
    """{fit label: {state whose fitted model is the most likely: samples}}: how well the fitted
    models alone name each sample (no filter, no vision; pooled states name their group)."""
    from .ft_model import GaussianFtModel

    model = GaussianFtModel(
        np.stack([f.mean for f in fits]), np.stack([f.covariance for f in fits])
    )
    names = [f.name for f in fits]
    out = {}
    for rec in recordings:
        for lab, w in zip(fit_labels(rec, rules), rec.wrenches, strict=True):
            if lab is None:
                continue
            best = names[int(np.argmax(model.log_likelihood(w)))]
            out.setdefault(lab, {}).setdefault(best, 0)
            out[lab][best] += 1
    return out


def recorded_map_agreement(
    rec: LabelledWrenches, rules: LabelRules, belief_topic="/supervisor/belief"
):
    """The MAP state the recorded supervisor published (its Belief, at each sample's stamp)
    against the true phase and against the fit labels, per sample (500 Hz, so time-weighted):
    {"truth": fraction, "labels": fraction, "map_changes": n, "samples": n}; None if the bag
    has no Belief. The MAP of a sample is the last Belief at or before its stamp."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS1_NOETIC)
    msg_def = PACKAGE_ROOT / "msg" / "Belief.msg"
    store.register(get_types_from_msg(msg_def.read_text(), "online_behavior_selection/msg/Belief"))
    stamps, states = [], []
    with AnyReader([pathlib.Path(rec.bag)], default_typestore=store) as reader:
        conns = [c for c in reader.connections if c.topic == belief_topic]
        if not conns:
            return None
        for conn, _t, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            stamps.append(_stamp(msg) / 1e9)
            states.append(msg.map_state)
    idx = np.searchsorted(np.asarray(stamps), rec.stamps + 1e-6, side="right") - 1
    valid = idx >= 0
    maps = [states[i] if ok else None for i, ok in zip(idx, valid, strict=True)]
    labels = fit_labels(
        rec, LabelRules(rules.above, rules.relabel, rules.lead, rules.persist)
    )  # every sample, none left out
    n = int(valid.sum())
    truth_hits = sum(1 for m, s, ok in zip(maps, rec.states, valid, strict=True) if ok and m == s)
    label_hits = sum(1 for m, s, ok in zip(maps, labels, valid, strict=True) if ok and m == s)
    changes = sum(1 for a, b in zip(states, states[1:], strict=False) if a != b)
    return {
        "truth": truth_hits / n if n else None,
        "labels": label_hits / n if n else None,
        "map_changes": changes,
        "samples": n,
    }


def _num(v, digits) -> str:
    s = f"{v:.{digits}f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def ft_entry(fit: StateFit) -> str:
    """The state's `ft:` value as one flow-style YAML mapping (3 decimals for means and stds)."""
    mean = ", ".join(_num(v, 2) for v in fit.mean)
    if np.count_nonzero(fit.covariance - np.diag(np.diag(fit.covariance))) == 0:
        diag = ", ".join(_num(v, 4) for v in np.diag(fit.covariance))
        return f"{{mean: [{mean}], covariance_diagonal: [{diag}]}}"
    rows = ", ".join("[" + ", ".join(_num(v, 4) for v in row) + "]" for row in fit.covariance)
    return f"{{mean: [{mean}], covariance: [{rows}]}}"


def describe(fits, counts, recordings) -> str:
    lines = []
    for rec in recordings:
        extra = ", ".join(f"{k} {v}" for k, v in rec.skipped.items())
        lines.append(
            f"{rec.bag}: {len(rec.stamps)} samples" + (f" ({extra} left out)" if extra else "")
        )
    for f in fits:
        lines.append(
            f"{f.name}: n {f.samples}, mean "
            + " ".join(_num(v, 2) for v in f.mean)
            + ", std "
            + " ".join(_num(v, 3) for v in f.std)
        )
    fitted = {f.name for f in fits}
    for name, n in counts.items():
        if n < 2 and name not in fitted:
            lines.append(f"{name}: not fitted ({n} samples)")
    return "\n".join(lines)


_STATE_RE = re.compile(r"^(\s*)- name:\s*([A-Za-z0-9_]+)\s*$")
FIT_BLOCK = "# FT models fitted to recorded wrenches (each marked below with its samples), by"
FIT_MARK = "# fitted:"


def write_task_file(path, fits, command) -> str:
    """The task file's text with each fitted state's `ft:` entry (a one-line flow mapping or a
    block mapping under `ft:`) replaced by the fitted one, marked by a `# fitted:` line above
    it, and `command` in a comment block above `states:`. Marks and block of an earlier fit
    are replaced. The caller validates the result (load_task)."""
    lines = pathlib.Path(path).read_text().splitlines()
    # drop an earlier fit's block above `states:`
    cleaned, skipping = [], False
    for line in lines:
        if line.startswith(FIT_BLOCK):
            skipping = True
            continue
        if skipping and line.startswith("#   "):
            continue
        skipping = False
        cleaned.append(line)
    by_name = {f.name: f for f in fits}
    out, i, current, indent = [], 0, None, None
    while i < len(cleaned):
        line = cleaned[i]
        if line.startswith("states:"):
            out.append(FIT_BLOCK)
            out.extend("#   " + w for w in textwrap.wrap(command, 92, break_on_hyphens=False))
            out.append(line)
            i += 1
            continue
        m = _STATE_RE.match(line)
        if m:
            current, indent = m.group(2), len(m.group(1)) + 2
            out.append(line)
            i += 1
            continue
        key_indent = len(line) - len(line.lstrip(" "))
        if current in by_name and key_indent == indent and line.lstrip().startswith("ft:"):
            while out and out[-1].strip().startswith(FIT_MARK):
                out.pop()
            fit = by_name[current]
            out.append(
                f"{' ' * indent}{FIT_MARK} {fit.samples} samples; std "
                + " ".join(_num(v, 3) for v in fit.std)
            )
            out.append(f"{' ' * indent}ft: {ft_entry(fit)}")
            i += 1
            # a block mapping: skip its deeper-indented lines
            while i < len(cleaned):
                nxt = cleaned[i]
                if not nxt.strip() or len(nxt) - len(nxt.lstrip(" ")) <= indent:
                    break
                i += 1
            current = None
            continue
        out.append(line)
        i += 1
    return "\n".join(out) + "\n"


def _parse_rules(ap, a) -> LabelRules:
    def seconds(option, values):
        out = {}
        for v in values:
            key, sep, num = v.partition("=")
            try:
                out[key] = float(num)
            except ValueError:
                sep = ""
            if not sep or not key or out[key] < 0:
                ap.error(f"{option} wants NAME=SECONDS, got {v!r}")
        return out

    above = {}
    for v in a.above:
        state, sep, rest = v.partition("=")
        topic, sep2, num = rest.rpartition(":")
        try:
            above[state] = (topic, float(num))
        except ValueError:
            sep = ""
        if not (sep and sep2 and state and topic):
            ap.error(f"--above wants STATE=TOPIC:VALUE, got {v!r}")
    relabel = []
    for v in a.relabel:
        m = re.fullmatch(r"(\w+):(fx|fy|fz|tx|ty|tz|f)(<=|>=)(-?[0-9.]+)=(\w+)", v)
        if not m:
            ap.error(f"--relabel wants FROM:AXIS<=VALUE=TO (or >=), got {v!r}")
        source, axis, op, bound, target = m.groups()
        index = FORCE_NORM if axis == "f" else AXES.index(axis)
        relabel.append((source, index, op, float(bound), None if target == "none" else target))
    persist = {}
    for v in a.persist:
        state, sep, others = v.partition("=")
        if not sep or not state or not others:
            ap.error(f"--persist wants STATE=OTHER[,OTHER...], got {v!r}")
        persist[state] = tuple(o for o in others.split(",") if o)
    return LabelRules(
        above=above,
        relabel=tuple(relabel),
        lead=seconds("--lead", a.lead),
        persist=persist,
        skip_after=seconds("--skip-after", a.skip_after),
        settle=a.settle,
        pool=tuple(tuple(g.split(",")) for g in a.pool),
    )


def command_line(task, bags, a) -> str:
    """The fit's options as a command line (for the task file's comment)."""
    parts = [f"python -m online_behavior_selection.supervisor.ft_fit --task {task}"]
    parts += [f"--covariance {a.covariance}", f"--settle {a.settle:g}"]
    if a.min_std_from_task:
        parts += ["--min-std-from-task"]
    else:
        parts += [f"--min-std {' '.join(f'{x:g}' for x in a.min_std)}"]
    parts += [f"--above {v}" for v in a.above] + [f"--relabel {v}" for v in a.relabel]
    parts += [f"--lead {v}" for v in a.lead]
    parts += [f"--persist {v}" for v in a.persist] + [f"--skip-after {v}" for v in a.skip_after]
    parts += [f"--pool {v}" for v in a.pool]
    if a.states is not None:
        parts += ["--states " + " ".join(a.states)]
    # a bag by its last two path parts: run_episode names them <condition>/seed_N.bag
    return " ".join(parts) + " " + " ".join("/".join(pathlib.Path(b).parts[-2:]) for b in bags)


def main(argv=None) -> int:
    from ..evaluation.switching import TRUE_PHASE_TO_STATE

    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog="Label rules: see LabelRules in supervisor/ft_fit.py.",
    )
    ap.add_argument("--task", required=True, help="task name (config/tasks/<task>.yaml) or file")
    ap.add_argument("bags", nargs="+")
    ap.add_argument("--supervisor-config", default=str(DEFAULT_SUPERVISOR_CONFIG))
    ap.add_argument("--covariance", choices=["diagonal", "full"], default="diagonal")
    ap.add_argument("--settle", type=float, default=0.0, help="s left out after a label change")
    ap.add_argument("--min-std", type=float, nargs=6, default=list(DEFAULT_MIN_STD))
    ap.add_argument(
        "--min-std-from-task",
        action="store_true",
        help="floor each std at the task file's ft.default_covariance_diagonal (the paper's "
        "free-space noise) instead of --min-std",
    )
    ap.add_argument("--states", nargs="*", default=None, help="fit only these states")
    rule = {"action": "append", "default": []}
    ap.add_argument(
        "--above",
        **rule,
        metavar="STATE=TOPIC:VALUE",
        help="samples where the Float64 TOPIC is >= VALUE are STATE's",
    )
    ap.add_argument(
        "--relabel",
        **rule,
        metavar="FROM:AXIS<=VALUE=TO",
        help="samples of FROM whose AXIS (fx..tz, f = |F|) is <= VALUE (or >=) are "
        "TO's (none: left out)",
    )
    ap.add_argument(
        "--lead",
        **rule,
        metavar="STATE=S",
        help="the S s before each onset of STATE's true phase are STATE's",
    )
    ap.add_argument(
        "--persist",
        **rule,
        metavar="STATE=OTHER,...",
        help="after STATE, samples of the OTHER states stay STATE's",
    )
    ap.add_argument(
        "--skip-after",
        **rule,
        metavar="KIND=S",
        help="leave out S s after each disturbance message naming KIND",
    )
    ap.add_argument(
        "--pool",
        **rule,
        metavar="STATE,STATE,...",
        help="one model fitted to these states' samples together",
    )
    ap.add_argument("--wrench-topic", default="/fts/wrench_stamped")
    ap.add_argument("--pose-topic", default="/wam/pose")
    ap.add_argument("--phase-topic", default="/sim/ground_truth/phase")
    ap.add_argument("--disturbance-topic", default="/sim/disturbances")
    ap.add_argument(
        "--agreement",
        action="store_true",
        help="also: per bag, how often the recorded MAP (/supervisor/belief) is the true phase "
        "and the fit label",
    )
    ap.add_argument("--write", action="store_true", help="update the task file in place")
    ap.add_argument("--json", default=None, help="write the fit (and sample counts) here")
    a = ap.parse_args(argv)

    task_file = resolve_task_file(a.task)
    spec = load_task(task_file)
    names = spec.state_names if a.states is None else a.states
    rules = _parse_rules(ap, a)
    if a.min_std_from_task:
        default = yaml.safe_load(task_file.read_text())["ft"]["default_covariance_diagonal"]
        a.min_std = [float(np.sqrt(v)) for v in default]
    mentioned = set(names) | set(rules.above) | set(rules.lead) | set(rules.persist)
    mentioned |= {r[0] for r in rules.relabel} | {r[4] for r in rules.relabel if r[4]}
    mentioned |= {s for g in rules.pool for s in g}
    unknown = sorted(n for n in mentioned if n not in spec.state_names)
    if unknown:
        ap.error(f"not states of {spec.task}: {unknown}")
    phase_to_state = TRUE_PHASE_TO_STATE.get(spec.task, {})
    pre = supervisor_preprocessor(a.supervisor_config)
    recordings = [
        read_bag(
            b,
            pre,
            phase_to_state,
            a.wrench_topic,
            a.pose_topic,
            a.phase_topic,
            a.disturbance_topic,
            rules.value_topics(),
        )
        for b in a.bags
    ]
    fits, counts = fit_states(recordings, spec.state_names, a.covariance, rules, a.min_std)
    confusion = ft_confusion(recordings, fits, rules) if fits else {}
    fits = [f for f in fits if f.name in names]
    print(describe(fits, counts, recordings))
    print("FT alone, per sample (fit label -> most likely fitted model):")
    for lab, row in confusion.items():
        n = sum(row.values())
        print(f"  {lab}: " + ", ".join(f"{k} {v / n:.2f}" for k, v in sorted(row.items())))
    agreements = {}
    if a.agreement:
        print("recorded MAP against the true phase / the fit labels (per sample):")
        for rec in recordings:
            got = recorded_map_agreement(rec, rules)
            agreements[rec.bag] = got
            if got is None:
                print(f"  {rec.bag}: no /supervisor/belief")
            else:
                print(
                    f"  {rec.bag}: truth {got['truth']:.3f}, labels {got['labels']:.3f}, "
                    f"{got['map_changes']} MAP changes"
                )
    if a.json:
        pathlib.Path(a.json).write_text(
            json.dumps(
                {
                    "command": command_line(spec.task, a.bags, a),
                    "task_file": str(task_file),
                    "bags": [str(b) for b in a.bags],
                    "supervisor_config": a.supervisor_config,
                    "tool_mass": pre.tool_mass,
                    "tool_com": pre.tool_com.tolist(),
                    "samples": counts,
                    "ft_confusion": confusion,
                    "recorded_map_agreement": agreements,
                    "states": {
                        f.name: {
                            "samples": f.samples,
                            "mean": f.mean.tolist(),
                            "std": f.std.tolist(),
                            "covariance": f.covariance.tolist(),
                        }
                        for f in fits
                    },
                },
                indent=1,
            )
        )
    if not a.write:
        for f in fits:
            print(f"  - name: {f.name}\n    ft: {ft_entry(f)}")
        return 0
    backup = task_file.read_text()
    task_file.write_text(write_task_file(task_file, fits, command_line(spec.task, a.bags, a)))
    try:
        load_task(task_file)
    except Exception:
        task_file.write_text(backup)
        raise
    print(f"wrote {len(fits)} fitted states into {task_file}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
