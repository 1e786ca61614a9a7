"""Checks applied once, at the public boundary."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["as_designs", "as_angle", "as_q", "coordinate_problem", "ANGLE_LIMIT", "DESIGN_LIMIT_MM"]

ANGLE_LIMIT = 2 * np.pi
"""Joint angles beyond +-2 pi rad are taken for degrees given by mistake."""

DESIGN_LIMIT_MM = 1e4
"""Largest magnitude of a design coordinate (mm): 10 m. The paper's finger is about 100 mm
long and its bounds span tens of mm, so a larger value is a unit mistake or garbage; far
beyond it the model's squared distances overflow (~1e154 mm) into warnings and a wrong
"no tendon path"."""

_LIMIT_TEXT = f"within +-{DESIGN_LIMIT_MM:,.0f} mm (DESIGN_LIMIT_MM; the paper's finger is about 100 mm)"


def coordinate_problem(value: float) -> str | None:
    """Why a design coordinate (mm) is not accepted (``'must be finite (mm)'``, ...), or None."""
    if not math.isfinite(value):
        return "must be finite (mm)"
    if abs(value) > DESIGN_LIMIT_MM:
        return f"must be {_LIMIT_TEXT}"
    return None


def as_designs(designs, n: int = 8, name: str = "designs") -> np.ndarray:
    """Return ``designs`` as a float array of shape (..., n), finite, with every coordinate
    within +-``DESIGN_LIMIT_MM``, or raise ValueError naming ``name``, the value and its index."""
    try:
        arr = np.asarray(designs, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"`{name}` must be an array of numbers with shape (..., {n}); {exc}") from None
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ValueError(f"`{name}` must have shape (..., {n}); got {arr.shape}")
    # one pass for both checks: NaN compares False, so it fails `<=` like inf and 1e200
    ok = np.abs(arr) <= DESIGN_LIMIT_MM
    if not ok.all():
        bad = tuple(int(i) for i in np.argwhere(~ok)[0])
        value = float(arr[bad])
        raise ValueError(f"`{name}` {coordinate_problem(value)}; got {value!r} at index {bad}")
    return arr


def as_angle(value, name: str) -> np.ndarray:
    """Return a joint angle array in rad, finite and within [-2 pi, 2 pi], or raise ValueError."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"`{name}` must be a number or an array of numbers (rad); {exc}") from None
    # one pass for both checks (NaN fails `<=` like inf), then the message of the first that fails
    if arr.size and not np.abs(arr).max() <= ANGLE_LIMIT:
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"`{name}` must be finite (rad); got a NaN or infinite value")
        worst = arr.flat[np.argmax(np.abs(arr))]
        raise ValueError(f"`{name}` must be in radians within [-2 pi, 2 pi]; got {worst:g} (degrees given by mistake?)")
    return arr


def as_q(value, n_joints: int, name: str = "q") -> np.ndarray:
    """Joint angles of shape ``(..., n_joints)`` (rad), finite and within [-2 pi, 2 pi], or raise ValueError."""
    arr = as_angle(value, name)
    if arr.ndim == 0 or arr.shape[-1] != n_joints:
        raise ValueError(f"`{name}` must have shape (..., {n_joints}) (one angle per joint, rad); got {arr.shape}")
    return arr
