"""Per-trial records: one JSON file per trial, written atomically, so that an interrupted
evaluation loses nothing already finished and resumes without repeating it.

A finished run can keep its records as one compressed pack (TRIALS_PACK, an xz tar of the
trials/ files, made by pack_trials); load_records reads trials/ when it exists and the pack
otherwise. Runs resume into trials/ only: `tar -xJf trials.tar.xz -C DIR` gives it back."""

from __future__ import annotations

import io
import json
import lzma
import pathlib
import tarfile

from ..common.atomic_write import atomic_write_bytes, atomic_write_text

RECORD_VERSION = 1

# Relative to a run folder: the records' files, and the pack that can replace them.
RECORD_GLOB = "trials/*/*/*/seed_*.json"
TRIALS_PACK = "trials.tar.xz"


def json_text(obj) -> str:
    """A result file's JSON text, as atomic_write_json writes it."""
    return json.dumps(obj, indent=1, sort_keys=True, allow_nan=False) + "\n"


def atomic_write_json(path, obj) -> None:
    atomic_write_text(path, json_text(obj))


def record_revision(record) -> str:
    """The revision that wrote a record; "unknown" for records from before revisions were kept."""
    return record.get("source_revision") or "unknown"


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


def parse_record(data: bytes):
    """A finished or errored trial's record from a record file's bytes; None if truncated or
    not a record of this version."""
    try:
        rec = json.loads(data)
    except ValueError:
        return None
    if not isinstance(rec, dict) or rec.get("record_version") != RECORD_VERSION:
        return None
    if rec.get("status") not in ("finished", "error"):
        return None
    return rec


def read_record(path):
    """A finished trial's record, or None if the file is missing, truncated or from elsewhere."""
    try:
        data = pathlib.Path(path).read_bytes()
    except OSError:
        return None
    return parse_record(data)


def _is_record_path(relative: pathlib.PurePosixPath) -> bool:
    return len(relative.parts) == 5 and relative.match(RECORD_GLOB)


def load_records(out_dir) -> list:
    """The run's records, ordered by path: from out_dir/trials/ if it exists, else from the
    pack out_dir/trials.tar.xz, else none."""
    out_dir = pathlib.Path(out_dir)
    if packed_only(out_dir):
        return load_pack(out_dir / TRIALS_PACK)
    out = []
    for path in sorted(out_dir.glob(RECORD_GLOB)):
        rec = read_record(path)
        if rec is not None:
            out.append(rec)
    return out


def load_pack(pack) -> list:
    """The records in a trials pack, in the order load_records reads them from trials/ (the
    order of the summaries' sums)."""
    try:
        with tarfile.open(pack, "r:xz") as tar:
            files = {}
            for member in tar:
                name = pathlib.PurePosixPath(member.name)
                if member.isfile() and _is_record_path(name):
                    files[name] = tar.extractfile(member).read()
    except (OSError, tarfile.TarError, lzma.LZMAError, EOFError) as e:
        raise ValueError(f"{pack}: not a readable trials pack ({e})") from None
    out = []
    for name in sorted(files):
        rec = parse_record(files[name])
        if rec is not None:
            out.append(rec)
    return out


def packed_only(out_dir) -> bool:
    """True when the run's records are only in its pack: a run resumed there would not see
    them, repeat every trial and write its summary over the packed run's."""
    out_dir = pathlib.Path(out_dir)
    return (out_dir / TRIALS_PACK).is_file() and not (out_dir / "trials").is_dir()


def pack_trials(out_dir) -> tuple:
    """Write out_dir/trials.tar.xz from the record files of out_dir/trials/ (nothing else:
    no bags, no logs), byte-reproducible (sorted, no times or owners). Returns (records packed,
    files under trials/ left out). A file that is not a finished or errored record is refused:
    the pack would lose it silently."""
    out_dir = pathlib.Path(out_dir)
    trials = out_dir / "trials"
    if not trials.is_dir():
        raise ValueError(f"{trials}: no such directory")
    paths = sorted(out_dir.glob(RECORD_GLOB))
    for path in paths:
        if read_record(path) is None:
            raise ValueError(
                f"{path}: not a finished or errored record of version {RECORD_VERSION}"
            )
    packed = set(paths)
    left_out = sorted(p for p in trials.rglob("*") if p.is_file() and p not in packed)
    buffer = io.BytesIO()
    xz = lzma.LZMAFile(buffer, "wb", preset=9 | lzma.PRESET_EXTREME)
    with tarfile.open(fileobj=xz, mode="w", format=tarfile.PAX_FORMAT) as tar:
        for path in paths:
            data = path.read_bytes()
            info = tarfile.TarInfo(path.relative_to(out_dir).as_posix())
            info.size, info.mode, info.mtime = len(data), 0o644, 0
            tar.addfile(info, io.BytesIO(data))
    xz.close()
    atomic_write_bytes(out_dir / TRIALS_PACK, buffer.getvalue())
    return len(paths), left_out
