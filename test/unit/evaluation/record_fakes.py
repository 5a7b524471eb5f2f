"""A finished trial record of the current version, for the evaluation tests."""

from online_behavior_selection.evaluation.records import RECORD_VERSION


def fake_record(task, method, condition, seed, outcome=None, **extra):
    """The fields every reader checks, an outcome (default: a 10 s success) and `extra`."""
    return {
        "record_version": RECORD_VERSION,
        "status": "finished",
        "task": task,
        "method": method,
        "condition": condition,
        "seed": seed,
        "outcome": {"success": True, "sim_duration_s": 10.0} if outcome is None else outcome,
        **extra,
    }
