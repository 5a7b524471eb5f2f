"""Per-trial records: one JSON file per trial, written atomically, so that an interrupted
evaluation loses nothing already finished and resumes without repeating it."""

from __future__ import annotations

import json
import os
import pathlib
import tempfile

RECORD_VERSION = 1


def atomic_write_bytes(path, data: bytes) -> None:
    """Write to a temporary file in the same directory, fsync, then rename over `path`."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp makes 0600; records and results are ordinary files
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_text(path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def atomic_write_json(path, obj) -> None:
    atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=True, allow_nan=False) + "\n")


def condition_label(condition: str) -> str:
    """'none'|'light'|'strong' stay; a scenario file path becomes its stem."""
    p = pathlib.Path(condition)
    return p.stem if p.suffix in (".yaml", ".yml") else condition


def trial_path(out_dir, task, method, condition, seed) -> pathlib.Path:
    return (
        pathlib.Path(out_dir)
        / "trials"
        / task
        / method
        / condition_label(condition)
        / f"seed_{int(seed):05d}.json"
    )


def read_record(path):
    """A finished trial's record, or None if the file is missing, truncated or from elsewhere."""
    try:
        rec = json.loads(pathlib.Path(path).read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or rec.get("record_version") != RECORD_VERSION:
        return None
    if rec.get("status") not in ("finished", "error"):
        return None
    return rec


def load_records(out_dir) -> list:
    out = []
    for path in sorted(pathlib.Path(out_dir).glob("trials/*/*/*/seed_*.json")):
        rec = read_record(path)
        if rec is not None:
            out.append(rec)
    return out
