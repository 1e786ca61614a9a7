"""FTE over the stroke as heat maps (paper Figs. 7 and 8).

The surfaces are re-evaluated from the stored designs on a grid of the
stroke (both joints in [0, pi/2]); no optimisation is re-run. One colour
scale serves every panel so the designs compare at a glance.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..evaluation import evaluate
from ..gripper import STROKE, Gripper
from .style import WARNING_COLOUR, new_figure, save_figure, styled

__all__ = ["fte_surface", "fte_surface_figure"]


def fte_surface(gripper: Gripper, design, n: int = 61):
    """FTE and contact over an ``n`` x ``n`` grid of the stroke.

    Returns
    -------
    theta1, theta2 : ndarray (n,)
        Grid (rad).
    fte : ndarray (n, n)
        ``fte[i, j]`` at ``theta2[i]``, ``theta1[j]`` (rows: theta2), NaN where no path exists.
    in_contact : ndarray of bool (n, n)
        The tendon touches both pulleys.
    """
    t = np.linspace(STROKE[0], STROKE[1], n)
    t1, t2 = np.meshgrid(t, t)
    ev = evaluate(gripper, np.asarray(design, dtype=float)[None, None, :], t1, t2)
    return t, t, np.where(ev.valid, ev.fte, np.nan), ev.in_contact


@styled
def fte_surface_figure(gripper: Gripper, designs: dict[str, np.ndarray], path_stem, *, n: int = 61):
    """FTE heat maps over (theta1, theta2), one panel per design, one shared colour scale.

    The lowest and highest FTE of each panel are marked and written; where the
    tendon has lost contact with a pulley the map is hatched.

    Parameters
    ----------
    gripper : Gripper
    designs : dict of str to ndarray (8,)
        Panel title -> design (mm).
    path_stem : path
        Written as ``<stem>.png`` and ``<stem>.svg``.
    n : int
        Grid points per joint.

    Returns
    -------
    files : list of Path
    extremes : dict of str to (float, float)
        Lowest and highest FTE of each design over the grid.
    """
    surfaces = {name: fte_surface(gripper, d, n) for name, d in designs.items()}
    values = np.concatenate([s[2].ravel() for s in surfaces.values()])
    values = values[np.isfinite(values)]
    vmin, vmax = (float(values.min()), float(values.max())) if values.size else (0.0, 1.0)
    fig, axes = new_figure(4.0 * len(designs) + 1.0, 4.3, 1, len(designs))
    extremes = {}
    image = None
    for ax, (name, (t1, t2, fte, contact)) in zip(axes[0], surfaces.items(), strict=True):
        deg1, deg2 = np.degrees(t1), np.degrees(t2)
        image = ax.pcolormesh(deg1, deg2, fte, vmin=vmin, vmax=vmax, cmap="viridis", shading="nearest", rasterized=True)
        lost = ~contact
        if lost.any():
            # Hatch the lost-contact region: contourf of a 0/1 mask with an invisible face.
            ax.contourf(deg1, deg2, lost.astype(float), levels=[0.5, 1.5], colors="none", hatches=["////"])
            ax.contour(deg1, deg2, lost.astype(float), levels=[0.5], colors=WARNING_COLOUR, linewidths=1.2)
        title = name
        if np.isfinite(fte).any():
            i_lo, i_hi = np.nanargmin(fte), np.nanargmax(fte)
            lo, hi = float(fte.flat[i_lo]), float(fte.flat[i_hi])
            extremes[name] = (lo, hi)
            for idx, marker, text in ((i_lo, "v", f"min {lo:.3f}"), (i_hi, "^", f"max {hi:.3f}")):
                r, c = np.unravel_index(idx, fte.shape)
                x, y = deg1[c], deg2[r]
                ax.plot(x, y, marker=marker, ms=9, mfc="white", mec="black", ls="", zorder=5, clip_on=False)
                ax.annotate(
                    text,
                    (x, y),
                    xytext=(8 if x < 45 else -8, 8 if y < 45 else -10),
                    textcoords="offset points",
                    ha="left" if x < 45 else "right",
                    fontsize=8,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "alpha": 0.8, "lw": 0},
                )
            title += f"\nFTE {lo:.3f} .. {hi:.3f}"
        if lost.any():
            title += " (hatched: contact lost)"
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("theta1, joint 1 (deg); stretched: (90, 0), folded: (0, 90)")
        ax.set_ylabel("theta2, joint 2 (deg)")
        ax.set_aspect("equal")
        ax.grid(False)
    fig.colorbar(image, ax=axes[0].tolist(), label="force transmission efficiency FTE", shrink=0.9)
    fig.suptitle("FTE over the stroke of both joints (one colour scale for all panels)")
    return save_figure(fig, Path(path_stem)), extremes
