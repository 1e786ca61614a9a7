"""Checks applied once, at the public boundary."""

from __future__ import annotations

import numpy as np

__all__ = ["as_designs", "as_angle", "ANGLE_LIMIT"]

ANGLE_LIMIT = 2 * np.pi
"""Joint angles beyond +-2 pi rad are taken for degrees given by mistake."""


def as_designs(designs, n: int = 8, name: str = "designs") -> np.ndarray:
    """Return ``designs`` as a float array of shape (..., n), finite, or raise ValueError."""
    try:
        arr = np.asarray(designs, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"`{name}` must be an array of numbers with shape (..., {n}); {exc}") from None
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ValueError(f"`{name}` must have shape (..., {n}); got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.argwhere(~np.isfinite(arr))[0]
        raise ValueError(f"`{name}` must be finite (mm); got {arr[tuple(bad)]} at index {tuple(int(i) for i in bad)}")
    return arr


def as_angle(value, name: str) -> np.ndarray:
    """Return a joint angle array in rad, finite and within [-2 pi, 2 pi], or raise ValueError."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"`{name}` must be a number or an array of numbers (rad); {exc}") from None
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"`{name}` must be finite (rad); got a NaN or infinite value")
    if arr.size and np.max(np.abs(arr)) > ANGLE_LIMIT:
        worst = arr.flat[np.argmax(np.abs(arr))]
        raise ValueError(f"`{name}` must be in radians within [-2 pi, 2 pi]; got {worst:g} (degrees given by mistake?)")
    return arr
