"""Fuzzing the supervisor's cores with hypothesis (fixed budget, derandomised for CI).

Task files: any YAML-ish structure is either a valid task or a one-line TaskFileError — never
another exception. Wrenches and poses: whatever comes in, the belief stays a distribution and
the decision names one state.
"""

import copy
import pathlib

import numpy as np
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from online_behavior_selection.common.geometry import quaternion_to_matrix
from online_behavior_selection.supervisor.core import SupervisorCore
from online_behavior_selection.supervisor.task_spec import TaskFileError, _Ctx, parse_task
from online_behavior_selection.supervisor.wrench_processing import WrenchPreprocessor

TASKS = pathlib.Path(__file__).resolve().parents[3] / "config" / "tasks"
BASE = yaml.safe_load((TASKS / "drawer_opening.yaml").read_text())
FUZZ = settings(
    max_examples=300, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)

scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-10, 10),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=8),
)
values = st.recursive(
    scalars,
    lambda inner: st.one_of(
        st.lists(inner, max_size=7), st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=20,
)


def _paths(node, prefix=()):
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*prefix, i))


ALL_PATHS = [p for p in _paths(BASE) if p]


@FUZZ
@given(st.lists(st.tuples(st.sampled_from(ALL_PATHS), values), min_size=1, max_size=3))
def test_mutated_task_files_are_valid_or_refused_in_one_line(mutations):
    data = copy.deepcopy(BASE)
    for path, value in mutations:
        node = data
        try:
            for key in path[:-1]:
                node = node[key]
            node[path[-1]] = value
        except (KeyError, IndexError, TypeError):
            continue
    try:
        task = parse_task(data, _Ctx("fuzz.yaml"))
    except TaskFileError as exc:
        msg = str(exc)
        assert msg.startswith("fuzz.yaml: ") and "\n" not in msg
        return
    # accepted: it must be usable
    core = SupervisorCore(task, "reactive")
    d = core.update(np.zeros(6), 0.0)
    assert np.isclose(d.belief.sum(), 1.0)


@FUZZ
@given(values)
def test_arbitrary_documents_never_crash_the_parser(doc):
    try:
        parse_task(doc, _Ctx("doc.yaml"))
    except TaskFileError:
        pass


finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=64)


@FUZZ
@given(
    st.lists(
        st.tuples(
            st.lists(finite_or_not, min_size=6, max_size=6),
            st.lists(finite_or_not, min_size=4, max_size=4),
        ),
        min_size=1,
        max_size=30,
    ),
    st.sampled_from(["reactive", "linear"]),
)
def test_any_wrench_and_pose_stream_keeps_belief_a_distribution(samples, method):
    task = parse_task(copy.deepcopy(BASE), _Ctx("drawer"))
    core = SupervisorCore(
        task, method, vision_classes=["drawer_far", "pregrasp_view", "front_plate_view"]
    )
    proc = WrenchPreprocessor(0.5, (0, 0, 0.08), (0, 0, 0.1), 25.0, tare_samples=1)
    t = 0.0
    for wrench, quat in samples:
        t += 0.002
        q = np.nan_to_num(np.array(quat), nan=0.0, posinf=1.0, neginf=-1.0)
        n = np.linalg.norm(q)
        # zero, or a norm overflowing to inf: no direction, so the identity
        R = np.eye(3) if not 1e-9 <= n < np.inf else quaternion_to_matrix(*(q / n))
        env = proc.process(wrench, R, t)
        if env is None:
            continue
        assert np.all(np.isfinite(env))
        core.add_vision_evidence(np.log(np.abs(np.nan_to_num(quat[:3])) + 1e-12))
        d = core.update(env, t)
        assert np.all(np.isfinite(d.belief)) and np.isclose(d.belief.sum(), 1.0)
        assert 0 <= d.selected_index < len(task.states)
