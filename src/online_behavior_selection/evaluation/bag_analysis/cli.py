"""`bag_analysis SUBCOMMAND BAG [options]`: the analyses of this package, one subcommand each."""

from __future__ import annotations

import argparse
import importlib
import pathlib
import sys

from ...common.bags import BagError
from . import __doc__ as package_doc

# subcommand -> module of this package with add_arguments(parser) and run(args)
SUBCOMMANDS = {
    "wrench-map": "wrench_map",
    "ball-attempts": "ball_attempts",
    "ball-detections": "ball_detections",
    "jacobian-conditioning": "jacobian_conditioning",
    "tool-speed": "tool_speed",
}


def _module(subcommand):
    return importlib.import_module(f"{__package__}.{SUBCOMMANDS[subcommand]}")


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="bag_analysis",
        description=package_doc.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = ap.add_subparsers(dest="subcommand", required=True, metavar="SUBCOMMAND")
    for name in SUBCOMMANDS:
        module = _module(name)
        doc = module.__doc__.strip()
        p = sub.add_parser(
            name,
            help=doc.splitlines()[0],
            description=doc,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        p.add_argument("bag", type=pathlib.Path, help="an episode bag")
        module.add_arguments(p)
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        _module(args.subcommand).run(args)
    except BagError as e:
        print(f"bag_analysis: error: {e}", file=sys.stderr)
        return 1
    return 0
