"""Friction of routing pins (capstan, Eq. 9) and bushing-supported pulleys (Eqs. 10-11), on arrays.

The laws themselves are the element kinds' (:mod:`tendon_model.model.elements`), the ones the
compiled kernels and the numpy engine call; these are their public, array-taking forms.
"""

from __future__ import annotations

import numpy as np

from .elements import bushing, bushing_alpha, capstan

__all__ = ["pin_efficiency", "pulley_efficiency", "pulley_efficiency_from_cos", "bushing_alpha"]


def pin_efficiency(wrap_angle, mu):
    """Capstan efficiency of a tendon slipping over a fixed pin, ``exp(-mu * wrap)`` (Eq. 9).

    ``wrap_angle`` in rad, any shape; ``mu`` the pin-tendon friction coefficient.
    """
    return capstan(np.asarray(wrap_angle, dtype=float), mu)


def pulley_efficiency(wrap_angle, alpha):
    """Efficiency of a bushing-supported pulley (Eqs. 10-11).

    With ``theta_t = pi - wrap`` the angle between the two tendon strands,

        eta = (alpha^2 + cos theta_t - sqrt((1 + cos theta_t)(2 alpha^2 + cos theta_t - 1)))
              / (alpha^2 - 1).

    It equals 1 at zero wrap and ``(alpha - 1) / (alpha + 1)`` at a wrap of pi.
    ``wrap_angle`` in rad, any shape; ``alpha`` > 1 (``bushing_alpha``).
    """
    return pulley_efficiency_from_cos(np.cos(np.pi - np.asarray(wrap_angle, dtype=float)), alpha)


def pulley_efficiency_from_cos(cos_t, alpha):
    """Eq. 11 given ``cos(theta_t)`` directly (the evaluator has it without a cosine call)."""
    return bushing(cos_t, alpha)
