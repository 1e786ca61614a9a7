"""The ``tendon`` command line.

Each subcommand lives next to what it drives: model commands here, study
commands in :mod:`tendon_model.studies.commands`, figures and the report in
:mod:`tendon_model.plotting.commands`. A subcommand raises :class:`CommandError`
(or ValueError, or an OSError such as FileNotFoundError) for bad input; :func:`main`
turns that into one line on stderr and exit status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

__all__ = ["main", "CommandError", "build_parser"]

# Modules that add subcommands: each has register(subparsers).
COMMAND_MODULES = (
    "tendon_model.model_commands",
    "tendon_model.studies.commands",
    "tendon_model.plotting.commands",
    "tendon_model.clean",
)


class CommandError(Exception):
    """Bad input on the command line: printed as one line, exit status 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tendon",
        description=(
            "Static friction model of a tendon-driven finger (two pulleys, four routing pins) "
            "and optimisation of its routing-point positions for force transmission efficiency (FTE). "
            "Lengths in mm, angles in rad. Run 'tendon COMMAND --help' for each command."
        ),
    )
    from . import __version__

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


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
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
