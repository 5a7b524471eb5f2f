"""Time series read from bags, and the command-line options the analyses share."""

from __future__ import annotations

import bisect


def at(rows, t):
    """The value of the last row at or before t, as (t, value) rows sorted by t (the first row's
    before the series begins)."""
    i = bisect.bisect_right([r[0] for r in rows], t) - 1
    return rows[max(i, 0)][1]


def add_time_window(parser, stop_default=None):
    """--from / --to: the stretch of the bag to print, s of simulated time."""
    parser.add_argument("--from", dest="start", type=float, default=0.0, help="s from the start")
    parser.add_argument("--to", dest="stop", type=float, default=stop_default, help="s")
