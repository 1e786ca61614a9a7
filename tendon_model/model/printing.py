"""Numbers as the tools print them for users: one helper, so that no table, message or label
shows a negative zero (``-0.000 mm``) for a value that only rounding made negative.
"""

from __future__ import annotations

import re

__all__ = ["fmt"]

_NONZERO = re.compile(r"[1-9]")


def fmt(value, spec: str = ".4f") -> str:
    """``format(value, spec)`` without the sign of a zero: a value that prints as zero (``-0.0``,
    or ``-1e-15`` at three decimals) prints unsigned, also with an explicit ``+`` sign in ``spec``
    (``+0.000``). Anything else prints exactly as ``format`` prints it.

    >>> fmt(-1e-15, ".3f"), fmt(-0.0, ".3g"), fmt(-2e-4, "+.3f"), fmt(-0.25, ".2f"), fmt(-1e-15, ".3g")
    ('0.000', '0', '+0.000', '-0.25', '-1e-15')
    >>> fmt(float("-inf"), ".3f"), fmt(-0.0, ".0%")
    ('-inf', '0%')
    """
    text = format(value, spec)
    mantissa = re.split(r"[eE]", text, maxsplit=1)[0]
    if text[:1] in "-+" and re.search(r"\d", mantissa) and not _NONZERO.search(mantissa):
        body = text[1:]
        return ("+" + body) if "+" in spec.split(".")[0] else body
    return text
