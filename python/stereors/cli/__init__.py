"""The ``stereors`` command line."""

from __future__ import annotations

import argparse
import sys

__all__ = ["main"]


def _demo(args: argparse.Namespace) -> int:
    from .demo import format_summary, run_demo

    print(format_summary(run_demo(args.output, seed=args.seed)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .. import __version__

    parser = argparse.ArgumentParser(prog="stereors", description="Stereo vision for low-cost robots.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run the mapping steps on the built-in scene and write pictures")
    demo.add_argument("-o", "--output", default="stereors-demo", help="output folder (default: %(default)s)")
    demo.add_argument("--seed", type=int, default=0, help="scene seed (default: %(default)s)")
    demo.set_defaults(func=_demo)
    from .calibrate import add_calibration_commands

    add_calibration_commands(sub)
    from .measure import add_measure_commands

    add_measure_commands(sub)
    from .maps import add_map_commands

    add_map_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
