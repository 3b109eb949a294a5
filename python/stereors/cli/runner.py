"""The one runner every subcommand goes through: a user's mistake becomes one line on stderr
and exit code 2, never a traceback.

User mistakes are argparse errors (raised as :class:`UsageError` by :class:`CommandParser`),
``TypeError`` / ``ValueError`` (``StereoError`` is one) raised by the checks of the library
and of the options, and ``OSError`` on the paths the user named (missing, unreadable or
unwritable files). Anything else is a bug of stereors and keeps its traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

__all__ = ["CommandParser", "HelpFormatter", "UsageError", "USER_ERRORS", "run", "warn"]

USER_ERRORS: tuple[type[BaseException], ...] = (TypeError, ValueError, OSError)


class UsageError(Exception):
    """A command-line mistake found by argparse (unknown option, missing or bad value)."""


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows ``(default: X)`` after every option's help, except where there is no default."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "%(default)" in text or not action.option_strings:
            return text
        return f"{text} (default: %(default)s)"


class CommandParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are raised instead of printed with a usage block."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(f"{self.prog}: error: {message} (see {self.prog} --help)")


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def warn(command: str, message: str) -> None:
    """Print ``stereors COMMAND: warning: MESSAGE`` on stderr (one line)."""
    print(f"stereors {command}: warning: {_one_line(message)}", file=sys.stderr)


def run(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    """Parse ``argv`` and run the chosen subcommand's ``func(args) -> exit code``."""
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        print(_one_line(str(exc)), file=sys.stderr)
        return 2
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return int(func(args))
    except USER_ERRORS as exc:
        print(f"stereors {args.command}: error: {_one_line(str(exc)) or type(exc).__name__}", file=sys.stderr)
        return 2
