"""Recorded wrenches of one bag, compensated as the supervisor compensates them and labelled
with the true phase (the extraction half of the fit; labels.py turns the phase into fit labels)."""

from __future__ import annotations

import json
import pathlib
from dataclasses import dataclass, field

import numpy as np

from ...common.bags import messages, open_bag
from ...common.bags import stamp_ns as stamp_ns_of
from ...common.config_check import load_yaml
from ...common.geometry import quaternion_to_matrix
from ..params import PACKAGE_ROOT, read_parameters
from ..wrench_processing import WrenchPreprocessor

AXES = ("fx", "fy", "fz", "tx", "ty", "tz")
FORCE_NORM = 6  # relabel axis "f": |(Fx, Fy, Fz)|
DEFAULT_SUPERVISOR_CONFIG = PACKAGE_ROOT / "config" / "supervisor.yaml"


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


def supervisor_preprocessor(config_path=DEFAULT_SUPERVISOR_CONFIG) -> WrenchPreprocessor:
    """The supervisor's WrenchPreprocessor, from its parameter file (as the node builds it)."""
    data = load_yaml(config_path)
    p = read_parameters(lambda key, default: data.get(key, default), "")
    return WrenchPreprocessor.from_params(p)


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
    stamps, wrenches, states, since, onsets, disturbances = [], [], [], [], [], []
    skipped = {"no pose yet": 0, "no phase yet": 0, "repeated stamp": 0, "taring": 0}
    rejected = 0
    R, phase, phase_t, last_stamp = None, None, None, None
    current = {topic: np.nan for topic in value_topics}
    values = {topic: [] for topic in value_topics}
    preprocessor.request_tare()
    topics = (wrench_topic, pose_topic, phase_topic, disturbance_topic, *value_topics)
    with open_bag(bag) as reader:
        for topic, t_bag, msg in messages(reader, topics, (wrench_topic, pose_topic, phase_topic)):
            if topic == pose_topic:
                q = msg.pose.orientation
                R = quaternion_to_matrix(q.x, q.y, q.z, q.w)
            elif topic == phase_topic:
                label = phase_to_state.get(msg.data, msg.data)
                if label != phase:
                    phase, phase_t = label, (t_bag / 1e9 if phase is not None else None)
                    onsets.append((t_bag / 1e9, label))
            elif topic == disturbance_topic:
                disturbances.append((t_bag / 1e9, str(msg.data)))
            elif topic in current:
                current[topic] = float(msg.data)
            else:
                stamp_ns = stamp_ns_of(msg) or t_bag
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
