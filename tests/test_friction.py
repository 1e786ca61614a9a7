"""tendon_model.model.friction: capstan pins (Eq. 9) and bushing-supported pulleys (Eqs. 10-11)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from tendon_model.model.friction import bushing_alpha, pin_efficiency, pulley_efficiency

FAST = settings(max_examples=150, deadline=None)
wraps = st.floats(0.0, 2 * math.pi, exclude_max=True)
half_wraps = st.floats(0.0, math.pi)
mus = st.floats(0.0, 1.0)
alphas = st.floats(1.5, 200.0)


def test_pin_efficiency_is_one_at_zero_wrap():
    assert pin_efficiency(0.0, 0.2) == 1.0  # exp(0) = 1 exactly


@FAST
@given(wraps, mus)
def test_pin_efficiency_is_capstan(theta, mu):
    # Eq. 9: exp(-mu theta); numpy's and math's exp agree to an ulp or two
    assert pin_efficiency(theta, mu) == pytest.approx(math.exp(-mu * theta), rel=1e-15, abs=0)


@FAST
@given(half_wraps, half_wraps, mus)
def test_pin_efficiency_composes(a, b, mu):
    # capstan: two wraps in a row multiply (closed form exp(-mu a) exp(-mu b) = exp(-mu (a + b)))
    assert pin_efficiency(a, mu) * pin_efficiency(b, mu) == pytest.approx(pin_efficiency(a + b, mu), rel=1e-14)


def test_pin_efficiency_shape():
    assert pin_efficiency(np.zeros((3, 4)), 0.2).shape == (3, 4)


def test_bushing_alpha_closed_form_and_calibrated_value():
    # under Eq. 10: alpha = r_p / (r_j mu_bushing)
    assert bushing_alpha(7.5, 2.5, 0.08) == pytest.approx(7.5 / (2.5 * 0.08), rel=1e-15)
    # docs/model.md: r_j = 2.81391 mm gives alpha = 33.31666 (printed to 5 decimals)
    assert bushing_alpha(7.5, 2.81390712, 0.08) == pytest.approx(33.31666, abs=5e-6)


@FAST
@given(alphas)
def test_pulley_efficiency_at_zero_wrap_is_one(alpha):
    # Eq. 11 with theta_t = pi: cos = -1, radicand 0: (a^2 - 1)/(a^2 - 1) = 1
    assert pulley_efficiency(0.0, alpha) == pytest.approx(1.0, abs=1e-15)


@FAST
@given(alphas)
def test_pulley_efficiency_at_half_turn(alpha):
    # Eq. 11 with theta_t = 0 reduces to (alpha - 1)/(alpha + 1) (docs/model.md check)
    assert pulley_efficiency(math.pi, alpha) == pytest.approx((alpha - 1) / (alpha + 1), rel=1e-13)


def _moment_balance(eta, wrap, alpha):
    """Journal bearing, tensions T1 = 1 in, T2 = eta out, strands at theta_t = pi - wrap (Eq. 10).

    Load on the journal N = |T1 + T2| (vectors): N^2 = 1 + eta^2 + 2 eta cos theta_t
    = (1 - eta)^2 + 4 eta sin^2(wrap / 2) (written so that it does not cancel at small wraps);
    moment balance r_p (T1 - T2) = mu r_j N, i.e. alpha (1 - eta) = N.
    """
    return alpha * (1.0 - eta) - math.sqrt((1.0 - eta) ** 2 + 4.0 * eta * math.sin(wrap / 2) ** 2)


@FAST
@given(half_wraps, alphas)
def test_pulley_efficiency_satisfies_moment_balance(wrap, alpha):
    """An independent derivation of Eq. 11: the root in (0, 1] of the journal moment balance."""
    eta = float(pulley_efficiency(wrap, alpha))
    # Eq. 11 takes 1 + cos(pi - wrap), which carries an absolute rounding error e_c <= 2 eps; near
    # zero wrap 1 - eta ~ sqrt(2 (1 + cos theta_t) / (alpha^2 - 1)), so eta can be off by
    # sqrt(2 e_c / (alpha^2 - 1)) there (sqrt is subadditive); elsewhere rounding is ~1e-15.
    tol = 1e-12 + math.sqrt(4 * np.finfo(float).eps / (alpha * alpha - 1))
    if wrap > 0:
        root = brentq(_moment_balance, 0.0, 1.0, args=(wrap, alpha), xtol=1e-16, rtol=1e-15)
        assert eta == pytest.approx(root, abs=tol)
    if wrap > 1e-3:  # away from the cancellation, the balance holds to rounding
        assert abs(_moment_balance(eta, wrap, alpha)) < 1e-12 * alpha


@FAST
@given(half_wraps, alphas)
def test_pulley_efficiency_in_unit_interval(wrap, alpha):
    eta = pulley_efficiency(wrap, alpha)
    assert 0.0 < eta <= 1.0


@pytest.mark.parametrize("alpha", [1.5, 33.31666, 200.0])
def test_pulley_efficiency_strictly_decreasing_on_0_pi(alpha):
    # more wrap -> larger journal load N -> more loss (moment balance above)
    eta = pulley_efficiency(np.linspace(0.0, math.pi, 2001), alpha)
    assert np.all(np.diff(eta) < 0)


def test_pulley_efficiency_shape():
    assert pulley_efficiency(np.zeros((2, 5)), 33.0).shape == (2, 5)
