"""The finger and its tendon drawn to scale (paper Figs. 1 and 5).

Outlines (a choice, the paper gives no drawing dimensions): every link is a
rectangle of width 2W centred on its axis. The base spans x = -L0/2 .. L0/2,
y = -W .. W in frame A (frame A is the middle of the base); phalanx 1 spans
x = -W .. W, y = 0 .. L1 in frame B (from P1's centre along +y of B);
phalanx 2 the same with L2 in frame C (from P2's centre). These are the
rectangles the paper's bounds on the routing points (Sec. III-B) refer to.

The tendon is the model's own path (:func:`tendon_model.evaluate`): a straight
tangent from each element's departure point to the next one's arrival point,
and an arc on each element from its arrival to its departure point, swept in
the element's wrap sense (counter-clockwise for CCW, clockwise for CW). A
pulley whose contact distance is negative has lost the tendon: its arc is
drawn the short way back (the model's wrap minus 2 pi, a negative wrap) and
both of its tangents in the warning colour, labelled "contact lost".
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon

from ..evaluation import Evaluation, evaluate, frame_poses
from ..frames import rotate
from ..gripper import Gripper
from .style import WARNING_COLOUR, new_figure, save_figure, styled

__all__ = ["RoutingDrawing", "CONFIGURATIONS", "draw_routing", "routing_figure", "link_outlines"]

CONFIGURATIONS = (
    ("stretched", np.pi / 2, 0.0),
    ("both joints pi/4", np.pi / 4, np.pi / 4),
    ("folded", 0.0, np.pi / 2),
)
"""(label, theta1, theta2) of the three rows of the routing figure (rad)."""

TENDON_COLOUR = "#111111"
TWO_PI = 2 * np.pi


@dataclass
class RoutingDrawing:
    """What :func:`draw_routing` drew, so tests and callers can check coordinates.

    Attributes
    ----------
    evaluation : Evaluation
        The model's evaluation at this configuration (scalar shape).
    segments : list of ndarray (2, 2)
        Straight tangents in route order, ``[departure[i], arrival[i + 1]]`` (frame A, mm).
    arcs : dict of str to ndarray (n, 2)
        The arc drawn on each wrapped element, from its arrival to its departure point.
    lost_contact : tuple of str
        Pulleys whose contact distance is negative.
    artists : dict of str to list
        Matplotlib artists by role (``"tendon"``, ``"lost"``, ``"links"``, ``"circles"``, ``"labels"``).
    """

    evaluation: Evaluation
    segments: list[np.ndarray] = field(default_factory=list)
    arcs: dict[str, np.ndarray] = field(default_factory=dict)
    lost_contact: tuple[str, ...] = ()
    artists: dict[str, list] = field(default_factory=dict)


def _unit(v) -> np.ndarray:
    """``v`` scaled to length 1 (``(1, 0)`` for a zero vector)."""
    norm = float(np.hypot(*v))
    return np.asarray(v) / norm if norm > 1e-12 else np.array([1.0, 0.0])


def link_outlines(gripper: Gripper, theta1: float, theta2: float) -> dict[str, np.ndarray]:
    """Corner points (4, 2) in frame A (mm) of the base and the two phalanges (see module notes)."""
    w = gripper.width
    frames = frame_poses(gripper, theta1, theta2)
    half = gripper.base_length / 2
    base = np.array([[-half, -w], [half, -w], [half, w], [-half, w]])

    def rect(length, frame):
        origin, angle = frames[frame]
        local = np.array([[-w, 0.0], [w, 0.0], [w, length], [-w, length]])
        return origin + rotate(angle, local)

    return {
        "base": base,
        "phalanx 1": rect(gripper.phalanx1_length, "B"),
        "phalanx 2": rect(gripper.phalanx2_length, "C"),
    }


def _arc(centre, radius, start_point, sweep, n=None) -> np.ndarray:
    """Points of an arc about ``centre`` from ``start_point``, sweeping ``sweep`` rad (CCW positive)."""
    n = n or max(8, int(abs(sweep) / (np.pi / 90)) + 2)
    start = np.arctan2(start_point[1] - centre[1], start_point[0] - centre[0])
    angles = start + np.linspace(0.0, sweep, n)
    return centre + radius * np.stack([np.cos(angles), np.sin(angles)], axis=-1)


def _draw_frame(ax, origin, angle, name, length):
    """A small pair of axes (x, y) at ``origin`` rotated by ``angle``, labelled with the frame's name."""
    artists = []
    for axis, colour in ((np.array([1.0, 0.0]), "#c44e52"), (np.array([0.0, 1.0]), "#55a868")):
        tip = rotate(angle, axis * length)
        artists.append(
            ax.annotate(
                "",
                xy=origin + tip,
                xytext=origin,
                arrowprops={"arrowstyle": "-|>", "color": colour, "lw": 1.0, "shrinkA": 0, "shrinkB": 0},
                zorder=6,
            )
        )
    # The letter sits in the quadrant between -x and -y of its frame, clear of both arrows.
    offset = rotate(angle, np.array([-0.4, -0.4]) * length)
    artists.append(
        ax.text(*(origin + offset), name, fontsize=8, ha="center", va="center", color="#333333", zorder=6, clip_on=True)
    )
    return artists


def draw_routing(
    ax,
    gripper: Gripper,
    design,
    theta1: float,
    theta2: float,
    *,
    title: str | None = None,
    label_wraps: bool = True,
    show_frames: bool = True,
) -> RoutingDrawing:
    """Draw the finger, its pins and pulleys and the tendon at one joint configuration.

    Parameters
    ----------
    ax : matplotlib Axes
        Drawn with equal aspect, in mm of frame A.
    gripper : Gripper
    design : array_like, shape (8,)
        Routing-point positions (mm), in the order of ``tendon_model.VARIABLES``.
    theta1, theta2 : float
        Joint angles (rad).
    title : str, optional
    label_wraps : bool
        Write each element's wrap angle next to it.
    show_frames : bool
        Draw frames A, B and C as small axes.

    Returns
    -------
    RoutingDrawing
        The evaluation, the straight segments and arcs drawn (mm, frame A) and the artists.
    """
    design = np.asarray(design, dtype=float)
    ev = evaluate(gripper, design, float(theta1), float(theta2))
    elements = gripper.route.elements
    drawing = RoutingDrawing(evaluation=ev, artists={k: [] for k in ("tendon", "lost", "links", "circles", "labels")})

    for corners in link_outlines(gripper, theta1, theta2).values():
        patch = Polygon(corners, closed=True, facecolor="#e8e8e8", edgecolor="#555555", lw=0.8, zorder=1)
        ax.add_patch(patch)
        drawing.artists["links"].append(patch)

    centres = ev.centres
    for element, centre in zip(elements, centres, strict=True):
        is_pulley = element.kind == "pulley"
        circle = Circle(
            centre,
            element.radius,
            facecolor="#cfe0f3" if is_pulley else "#f3e3c3",
            edgecolor="#2f4f6f" if is_pulley else "#7a5a1a",
            lw=0.8,
            zorder=2,
        )
        ax.add_patch(circle)
        drawing.artists["circles"].append(circle)

    if not bool(ev.valid):
        # No tangent path exists (a pin overlaps its neighbour): say so instead of drawing nonsense.
        drawing.artists["labels"].append(
            ax.text(
                0.5,
                0.5,
                "no tendon path\n(pins overlap)",
                transform=ax.transAxes,
                ha="center",
                color=WARNING_COLOUR,
                fontsize=10,
                zorder=8,
            )
        )
        _finish(ax, title)
        return drawing

    pulleys = gripper.route.pulley_indices
    lost = {pulleys[k] for k in range(len(pulleys)) if ev.contact[k] < 0}
    drawing.lost_contact = tuple(elements[i].name for i in sorted(lost))

    # Lead from the actuator: the tendon enters RP0 travelling in +y of frame A (route's entry angle 0).
    entry = ev.arrival[0]
    lead = np.array([entry - np.array([0.0, 2.5 * gripper.width]), entry])
    (line,) = ax.plot(lead[:, 0], lead[:, 1], color=TENDON_COLOUR, lw=1.4, ls=(0, (4, 2)), zorder=4)
    drawing.artists["tendon"].append(line)

    n = len(elements)
    for i, element in enumerate(elements):
        centre, radius = centres[i], element.radius
        wrap = float(ev.wrap[i])
        is_lost = i in lost
        if i < n - 1:
            # Arc on element i: arrival -> departure in the element's sense. A lost pulley's wrap is
            # just below 2 pi; the tendon really runs the short way back (wrap - 2 pi) off the pulley.
            sweep = element.sense * (wrap - TWO_PI if is_lost else wrap)
            if radius > 0 and abs(sweep) > 1e-9:
                pts = _arc(centre, radius, ev.arrival[i], sweep)
                drawing.arcs[element.name] = pts
                (line,) = ax.plot(
                    pts[:, 0],
                    pts[:, 1],
                    color=WARNING_COLOUR if is_lost else TENDON_COLOUR,
                    lw=2.2 if is_lost else 1.6,
                    ls=(0, (2, 1)) if is_lost else "-",
                    zorder=5,
                )
                drawing.artists["lost" if is_lost else "tendon"].append(line)
            seg = np.array([ev.departure[i], ev.arrival[i + 1]])
            drawing.segments.append(seg)
            seg_lost = is_lost or (i + 1) in lost
            (line,) = ax.plot(
                seg[:, 0], seg[:, 1], color=WARNING_COLOUR if seg_lost else TENDON_COLOUR, lw=1.6, zorder=4
            )
            drawing.artists["lost" if seg_lost else "tendon"].append(line)

        # Labels outside the circle, on the side away from where the tendon wraps and from the
        # nearest pulley, so the text covers neither the tendon nor the big circles.
        arc = drawing.arcs.get(element.name)
        if arc is not None:
            away = _unit(centre - arc[len(arc) // 2])
        elif i == n - 1:
            away = _unit(centre - ev.arrival[i])
        else:
            away = np.array([1.0, 0.0])
        if element.kind == "pin":
            others = [centres[j] for j in pulleys]
            nearest = min(others, key=lambda p: np.hypot(*(p - centre)))
            away = _unit(away + _unit(centre - nearest))
        shown = wrap - TWO_PI if is_lost else wrap
        text = element.name
        if i == n - 1:
            text += " (end)"
        elif label_wraps and not is_lost:
            text += f" {shown:.2f}" + (" rad" if element.kind == "pulley" else "")
        if text and not is_lost:  # a lost pulley's name goes with its warning below
            drawing.artists["labels"].append(
                ax.annotate(
                    text,
                    xy=centre + away * radius,
                    xytext=away * 5,
                    textcoords="offset points",
                    ha="left" if away[0] > 0.35 else ("right" if away[0] < -0.35 else "center"),
                    va="bottom" if away[1] > 0.35 else ("top" if away[1] < -0.35 else "center"),
                    fontsize=7,
                    zorder=7,
                    annotation_clip=True,
                    color=WARNING_COLOUR if is_lost else "black",
                )
            )
        if is_lost:
            k = pulleys.index(i)
            drawing.artists["labels"].append(
                ax.annotate(
                    f"{element.name}: contact lost\n(D = {ev.contact[k]:.2f} mm,\nwrap {shown:.2f} rad)",
                    xy=centre + np.array([radius, 0.0]),
                    # In the lower-right corner, over the base: inside the axes whatever the pose.
                    xytext=(0.97, 0.03),
                    textcoords="axes fraction",
                    ha="right",
                    va="bottom",
                    fontsize=7.5,
                    color=WARNING_COLOUR,
                    fontweight="bold",
                    zorder=8,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": WARNING_COLOUR, "lw": 0.6},
                    arrowprops={"arrowstyle": "-", "color": WARNING_COLOUR, "lw": 0.8},
                )
            )

    if show_frames:
        for name, (origin, angle) in frame_poses(gripper, theta1, theta2).items():
            drawing.artists["labels"].extend(_draw_frame(ax, origin, angle, name, 0.8 * gripper.width))

    _finish(ax, title)
    return drawing


def _finish(ax, title):
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x in frame A (mm)")
    ax.set_ylabel("y in frame A (mm)")
    if title:
        ax.set_title(title)


@styled
def routing_figure(gripper: Gripper, designs: dict[str, np.ndarray], path_stem, *, configurations=CONFIGURATIONS):
    """Designs side by side (columns) at the stretched, pi/4 and folded configurations (rows).

    Parameters
    ----------
    gripper : Gripper
    designs : dict of str to ndarray (8,)
        Column title -> design (mm), e.g. initial, paper's optimum, our best.
    path_stem : path
        Written as ``<stem>.png`` and ``<stem>.svg``.
    configurations : sequence of (label, theta1, theta2)

    Returns
    -------
    files : list of Path
    drawings : list of list of RoutingDrawing
        ``drawings[row][column]``.
    """
    nrows, ncols = len(configurations), len(designs)
    # Each row (one configuration) gets its own box, shared by its designs so they compare at one
    # scale; row heights follow the boxes' aspect so no panel is mostly empty.
    boxes = []
    for _, t1, t2 in configurations:
        corners = np.concatenate(list(link_outlines(gripper, t1, t2).values()))
        lo, hi = corners.min(axis=0) - 8.0, corners.max(axis=0) + 8.0
        # A stretched finger is long and flat: give its row room for the labels above and below.
        pad = max(0.0, 0.5 * (hi[0] - lo[0]) - (hi[1] - lo[1])) / 2
        boxes.append((lo - np.array([0.0, pad]), hi + np.array([0.0, pad])))
    ratios = [(hi[1] - lo[1]) / (hi[0] - lo[0]) for lo, hi in boxes]
    panel_width = 4.3
    # Height: the axes' own width (the panel less its tick labels) times the box aspect, plus titles.
    fig, axes = new_figure(
        panel_width * ncols,
        sum((panel_width - 0.7) * r + 1.0 for r in ratios) + 0.5,
        nrows,
        ncols,
        gridspec_kw={"height_ratios": ratios},
    )
    drawings = []
    for r, (label, t1, t2) in enumerate(configurations):
        row = []
        lo, hi = boxes[r]
        for c, (name, design) in enumerate(designs.items()):
            ax = axes[r, c]
            d = draw_routing(ax, gripper, design, t1, t2, label_wraps=True)
            fte = float(d.evaluation.fte)
            ax.set_title(
                f"{name}\n{label} (theta1 = {np.degrees(t1):.0f}, theta2 = {np.degrees(t2):.0f} deg): FTE = {fte:.3f}",
                fontsize=8.5,
            )
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[1], hi[1])
            ax.set_aspect("equal", adjustable="box")
            row.append(d)
        drawings.append(row)
    handles = [
        Line2D([], [], color=TENDON_COLOUR, lw=1.6, label="tendon (tangents and wraps)"),
        Line2D([], [], color=WARNING_COLOUR, lw=2.0, ls=(0, (2, 1)), label="contact lost (D < 0)"),
        Line2D([], [], marker="o", ls="", mfc="#cfe0f3", mec="#2f4f6f", ms=9, label="pulley (wrap in rad)"),
        Line2D([], [], marker="o", ls="", mfc="#f3e3c3", mec="#7a5a1a", ms=5, label="routing pin (wrap in rad)"),
        Line2D([], [], color="#c44e52", lw=1, label="frame x axis"),
        Line2D([], [], color="#55a868", lw=1, label="frame y axis"),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=6, frameon=False)
    fig.suptitle("Tendon routing drawn to scale (frame A, mm; one scale per row) at three joint configurations")
    files = save_figure(fig, Path(path_stem))
    return files, drawings
