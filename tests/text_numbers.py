"""Compare text that carries numbers: the words exactly, each number within one unit of its
last printed digit.

A report printed on another CPU or BLAS build may round a value that sits at a rounding
boundary the other way, so its last printed digit may differ by one unit (never compare
floating-point text at the last digits). Everything else (words, order, which numbers appear)
must be identical.
"""

from __future__ import annotations

import re

NUMBER = re.compile(r"(?<![A-Za-z_0-9.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


def last_digit_unit(text: str) -> float:
    """One unit of the last printed digit of a number as printed: '0.7906' -> 1e-4,
    '8.9e-16' -> 1e-17, '25' -> 1."""
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (-decimals + (int(exponent) if exponent else 0))


def split_numbers(text: str) -> tuple[list[str], list[str]]:
    """The text between numbers, and the numbers as printed."""
    return NUMBER.split(text), NUMBER.findall(text)


def assert_same_text(got: str, expected: str) -> None:
    """Words identical; each number within one unit of the expected one's last printed digit
    (plus 1e-12 of its size for binary-to-decimal noise)."""
    got_words, got_numbers = split_numbers(got)
    want_words, want_numbers = split_numbers(expected)
    for k, (a, b) in enumerate(zip(got_words, want_words, strict=False)):
        assert a == b, f"text differs at piece {k}: {a!r} != {b!r}"
    assert len(got_words) == len(want_words), "a different number of numbers"
    for a, b in zip(got_numbers, want_numbers, strict=True):
        tolerance = last_digit_unit(b) * (1 + 1e-9) + 1e-12 * abs(float(b))
        assert abs(float(a) - float(b)) <= tolerance, f"{a} differs from {b} by more than {tolerance:.1e}"
