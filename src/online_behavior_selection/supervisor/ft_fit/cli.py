"""The fit's command line: `python -m online_behavior_selection.supervisor.ft_fit` (see the
package's docstring)."""

from __future__ import annotations

import argparse
import json
import pathlib
import re

import numpy as np
import yaml

from ...common.atomic_write import atomic_write_text
from ...common.config_check import load_yaml
from ..params import resolve_task_file
from ..task_spec import load_task, parse_task
from .fitting import DEFAULT_MIN_STD, fit_states, ft_confusion, recorded_map_agreement
from .labels import LabelRules
from .recordings import (
    AXES,
    DEFAULT_SUPERVISOR_CONFIG,
    FORCE_NORM,
    read_bag,
    supervisor_preprocessor,
)
from .task_file import ft_entry, number_text, write_task_file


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
            + " ".join(number_text(v, 2) for v in f.mean)
            + ", std "
            + " ".join(number_text(v, 3) for v in f.std)
        )
    fitted = {f.name for f in fits}
    for name, n in counts.items():
        if n < 2 and name not in fitted:
            lines.append(f"{name}: not fitted ({n} samples)")
    return "\n".join(lines)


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
    from ...evaluation.switching import TRUE_PHASE_TO_STATE

    ap = argparse.ArgumentParser(
        description="Fit the task states' FT models to recorded wrenches.",
        epilog="Label rules: see LabelRules in supervisor/ft_fit/labels.py.",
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
        default = load_yaml(task_file)["ft"]["default_covariance_diagonal"]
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
        atomic_write_text(
            a.json,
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
            ),
        )
    if not a.write:
        for f in fits:
            print(f"  - name: {f.name}\n    ft: {ft_entry(f)}")
        return 0
    text = write_task_file(task_file, fits, command_line(spec.task, a.bags, a))
    parse_task(yaml.safe_load(text), task_file)  # a task file that does not load is not written
    atomic_write_text(task_file, text)
    print(f"wrote {len(fits)} fitted states into {task_file}")
    return 0
