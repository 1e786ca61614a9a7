"""The tolerant text comparison of tests/text_numbers.py can fail where it must."""

import pytest
from text_numbers import assert_same_text, last_digit_unit


def test_last_digit_unit():
    assert last_digit_unit("0.7906") == pytest.approx(1e-4)
    assert last_digit_unit("8.9e-16") == pytest.approx(1e-17)
    assert last_digit_unit("25") == 1.0
    assert last_digit_unit("-3.") == 1.0


def test_a_last_digit_off_by_one_unit_passes():
    assert_same_text("FTE 0.7906, margin -2.053 mm", "FTE 0.7905, margin -2.054 mm")


@pytest.mark.parametrize(
    "got",
    [
        "FTE 0.7908, margin -2.053 mm",  # two units off
        "FTE 0.7906, margin -2.053 cm",  # a word differs
        "FTE 0.7906, margin -2.053 mm, 3 more",  # an extra number
        "FTE 0.7906, margin 2.053 mm",  # the sign
    ],
)
def test_anything_else_fails(got):
    with pytest.raises(AssertionError):
        assert_same_text(got, "FTE 0.7906, margin -2.053 mm")
