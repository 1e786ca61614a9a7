"""What every ``tendon`` subcommand's arguments share: the parser class, negative values, integer bounds."""

from __future__ import annotations

import argparse
import re

__all__ = ["int_at_least", "NUMBER", "NEGATIVE_VALUE", "TendonParser"]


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


NUMBER = r"(?:\d+(?:\.\d*)?|\.\d+)(?:e[+-]?\d+)?"
"""An unsigned decimal number, as a regular expression (no groups): ``2``, ``1.5``, ``.5``, ``1e-3``."""
NEGATIVE_VALUE = re.compile(rf"-(?:{NUMBER}|inf(?:inity)?|nan|(?:{NUMBER}\*?)?pi(?:/{NUMBER})?)", re.IGNORECASE)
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
