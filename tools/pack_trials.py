#!/usr/bin/env python3
"""Pack a finished run's trial records into DIR/trials.tar.xz (evaluation/records.py).

  python tools/pack_trials.py DIR [--remove-trials]

The pack holds the record files of DIR/trials/ only (no bags or logs) and is byte-reproducible.
It is checked before anything is removed: the records read back from it must equal those read
from trials/. With --remove-trials, trials/ is then deleted, so load_records reads the pack.
"""

from __future__ import annotations

import argparse
import pathlib
import shutil
import sys

from online_behavior_selection.evaluation.records import (
    TRIALS_PACK,
    load_pack,
    load_records,
    pack_trials,
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", help="a run folder with trials/")
    ap.add_argument("--remove-trials", action="store_true", help="delete trials/ once checked")
    a = ap.parse_args(argv)
    run_dir = pathlib.Path(a.run_dir)
    try:
        count, left_out = pack_trials(run_dir)
    except ValueError as e:
        print(f"pack_trials: error: {e}", file=sys.stderr)
        return 2
    pack = run_dir / TRIALS_PACK
    if load_pack(pack) != load_records(run_dir):
        print(f"pack_trials: error: {pack}: its records differ from trials/'s", file=sys.stderr)
        return 1
    raw = sum(p.stat().st_size for p in (run_dir / "trials").rglob("*") if p.is_file())
    print(
        f"pack_trials: {pack}: {count} records, {pack.stat().st_size} bytes "
        f"(trials/: {raw} bytes); left out: {len(left_out)} files"
    )
    for path in left_out:
        print(f"  left out: {path}")
    if a.remove_trials:
        shutil.rmtree(run_dir / "trials")
    return 0


if __name__ == "__main__":
    sys.exit(main())
