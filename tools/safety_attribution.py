#!/usr/bin/env python3
"""Safety-envelope violations of an evaluation run, split by whether a disturbance caused them.

  tools/safety_attribution.py RESULTS_DIR [--after 2.0]

The summary of every run carries the same split at 2 s; this script varies --after.
The envelope monitor counts every entry outside the envelope, including the tool speed a person's
push gives the arm. Per task x method x condition this prints the violations by kind and, of
those with a start time (records' `safety_events`), how many began within --after seconds after
a scripted disturbance began (records' timeline.disturbances): those the arm did not command.
No ROS; run with the package's interpreter (`source tools/env.sh`).
"""

import argparse
import collections
import sys

from online_behavior_selection.evaluation.records import load_records
from online_behavior_selection.evaluation.summary import disturbance_starts, split_safety_events


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results_dir")
    ap.add_argument("--after", type=float, default=2.0, help="s after a disturbance began")
    args = ap.parse_args(argv)
    records = load_records(args.results_dir)
    if not records:
        sys.exit(f"{args.results_dir}: no trial records")
    cells = collections.defaultdict(list)
    for r in records:
        cells[(r["task"], r["method"], r["condition"])].append(r)
    print(
        "task method condition | trials | violations by kind (all) | with start times: "
        f"within {args.after:g} s after a disturbance / otherwise"
    )
    for key in sorted(cells):
        totals = collections.Counter()
        caused, other = collections.Counter(), collections.Counter()
        timed = 0
        for r in cells[key]:
            totals.update(r.get("safety_violations_by_kind") or {})
            if r.get("safety_events") is not None:
                timed += 1
                c, o = split_safety_events(r["safety_events"], disturbance_starts(r), args.after)
                caused.update(c)
                other.update(o)
        print(
            f"{' '.join(key)} | {len(cells[key])} | {dict(totals)} | "
            f"{timed} trials: {dict(caused)} / {dict(other)}"
        )


if __name__ == "__main__":
    main()
