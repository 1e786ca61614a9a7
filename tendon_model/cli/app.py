"""The ``tendon`` command line.

Each subcommand lives next to what it drives: model commands here, study
commands in :mod:`tendon_model.cli.study`, figures and the report in
:mod:`tendon_model.cli.plot`. A subcommand raises :class:`CommandError`
(or ValueError, or an OSError such as FileNotFoundError) for bad input; :func:`main`
turns that into one line on stderr and exit status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import signal
import sys
import threading

from ..errors import CommandError

__all__ = ["main", "CommandError", "build_parser", "int_at_least", "TendonParser", "NEGATIVE_VALUE"]

# Modules that add subcommands: each has register(subparsers).
COMMAND_MODULES = (
    "tendon_model.cli.model",
    "tendon_model.cli.check",
    "tendon_model.cli.study",
    "tendon_model.cli.plot",
    "tendon_model.cli.clean",
    "tendon_model.specs.analysis",
)


def int_at_least(minimum: int):
    """An argparse ``type``: an integer >= ``minimum``, else a one-line usage error."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or value < minimum:
            raise argparse.ArgumentTypeError(f"must be an integer >= {minimum}; got {text!r}")
        return value

    parse.__name__ = f"integer >= {minimum}"
    return parse


_NUMBER = r"(?:\d+(?:\.\d*)?|\.\d+)(?:e[+-]?\d+)?"
NEGATIVE_VALUE = re.compile(rf"-(?:{_NUMBER}|inf(?:inity)?|nan|(?:{_NUMBER}\*?)?pi(?:/{_NUMBER})?)", re.IGNORECASE)
"""What a negative number or angle looks like: ``-2``, ``-1.5e-3``, ``-.5``, ``-inf``, ``-nan``,
``-pi``, ``-pi/2``, ``-3pi/8``, ``-0.5*pi`` (full match; the value's own parser checks it)."""


class TendonParser(argparse.ArgumentParser):
    """argparse's parser with two changes, for ``tendon`` and every subparser (``add_subparsers``
    makes subparsers of its parser's class).

    * An argument that looks like a negative number or angle (:data:`NEGATIVE_VALUE`) is a
      value, never an option. argparse only spares ``-2`` and ``-1.5``; it took ``-pi/2`` (the
      help's own style), ``-1e-3``, ``-inf`` for unknown options, so ``--q -pi/2 0`` and
      ``--design -1e-3 ...`` failed with "expected one argument". No option of ours looks like
      a number, so nothing is lost. ``_parse_optional`` (classify one argument; None means a
      value) is argparse's private API: tests/test_cli.py checks it on every parser of the tree.
    * A usage error is one line on stderr and exit status 2, like every other bad input.
    * ``--option=--`` for a one-value option is a usage error: Python 3.11's argparse drops the
      ``--`` and hands the command an empty list (a TypeError traceback on a path option).
    """

    def _get_values(self, action, arg_strings):
        if action.nargs is None and action.option_strings and arg_strings == ["--"]:
            self.error(f"argument {'/'.join(action.option_strings)}: expected one value; got '--'")
        return super()._get_values(action, arg_strings)

    def _parse_optional(self, arg_string):
        if NEGATIVE_VALUE.fullmatch(arg_string):
            return None
        return super()._parse_optional(arg_string)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = TendonParser(
        prog="tendon",
        description=(
            "Static friction model of a tendon-driven finger (the paper's, with two pulleys and four routing "
            "pins, or any finger described in a gripper file) and optimisation of its design for force "
            "transmission efficiency (FTE). "
            "Lengths in mm, angles in rad. Run 'tendon COMMAND --help' for each command."
        ),
    )
    from .._version import __version__

    parser.add_argument("--version", action="version", version=f"tendon {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        module.register(sub)
    return parser


class Terminated(Exception):
    """SIGTERM arrived: unwind like an interruption, so that workers, locks and files are cleaned up."""


def _terminate(signum, frame):
    raise Terminated


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        # --help, --version, or a usage error (already printed): a status, not an exception
        if exc.code is None:
            return 0
        return exc.code if isinstance(exc.code, int) else 2
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main_thread else None
    try:
        return int(args.func(args) or 0)
    except Terminated:
        print(f"tendon {args.command}: terminated", file=sys.stderr)
        return 143
    except BrokenPipeError:
        # the reader went away (`tendon ... | head`): not an error of ours, and no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (CommandError, ValueError, OSError) as exc:
        # OSError: a results path that is a file, a folder we may not write, a full disk...
        print(f"tendon {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"tendon {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)
