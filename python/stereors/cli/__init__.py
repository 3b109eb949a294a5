"""The ``stereors`` command line: one module per subcommand, one shared runner.

Each module in :data:`SUBCOMMANDS` has ``add_parser(sub)``, which registers its subcommand
with a ``func(args) -> exit code``; :func:`stereors.cli.runner.run` turns user mistakes into
one line on stderr and exit code 2. :data:`EXTRA_COMMANDS` holds ``add_*(sub)`` registrars of
modules outside this package (e.g. ``stereors run``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence
from typing import Any

from . import runner
from .runner import CommandParser

__all__ = ["main", "build_parser", "SUBCOMMANDS", "EXTRA_COMMANDS"]

# In the order `stereors --help` lists them.
SUBCOMMANDS: list[str] = [
    "demo",
    "calibrate",
    "rectify",
    "ged",
    "occupancy",
    "lidar",
    "gap",
    "objects",
    "terrain",
    "run",
    "live",
    "serve",
]

# Registrars (callables taking the subparsers) of subcommands that live elsewhere, e.g.
# ``stereors run``'s ``add_run_command``: append them here and they run through the same runner.
EXTRA_COMMANDS: list[Callable[[Any], None]] = []


def build_parser() -> argparse.ArgumentParser:
    parser = CommandParser(
        prog="stereors",
        description="Stereo vision for low-cost robots. Distances are in "
        "metres and angles in degrees on the command line; see `stereors COMMAND --help`.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    for register in EXTRA_COMMANDS:
        register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``stereors`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    return runner.run(build_parser(), argv)  # (the name `run` is the `stereors run` module)


if __name__ == "__main__":
    sys.exit(main())
