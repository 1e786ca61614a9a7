"""Every number the paper publishes, next to what the model gives.

Pure computation: :func:`reproduction_table` returns a DataFrame; the CLI
writes it. Claims whose paper value was used to calibrate a preset are marked
``fitted``: they agree by construction and are not evidence for the model.

This is the paper's reproduction, so it names the paper's parts (RP2, P1, P2) and joints
(theta1, theta2): it applies to the paper presets only (:data:`PAPER_PRESETS`).

Two wrapping conventions (:data:`tendon_model.model.gripper.WRAPPINGS`): the ``model`` column and
every verdict are the paper's convention (``wrapping = "paper"``: every element always wrapped),
which is how the paper's numbers were computed and gives the first version's numbers exactly
(tests/data/release_sample.npz); the
``taut`` column is the same claim under the default, lift-off-aware ``wrapping = "taut"``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..model.contact import in_contact
from ..model.evaluation import evaluate
from ..model.gripper import STROKE_GRID_POINTS, Gripper, stroke_grid
from ..model.printing import fmt
from ..specs.grippers import paper_gripper
from .calibration import CALIBRATION_SETUP, PUBLISHED_FTE, format_residual

__all__ = [
    "reproduction_table",
    "reproduction_markdown",
    "configuration_name",
    "FIGURE_TOLERANCE",
    "PAPER_PRESETS",
    "check_paper_gripper",
    "is_paper_finger",
    "TAUT_HEADER",
    "WRAPPING_HEADING",
]

PAPER_PRESETS = ("paper", "p1-on-axis")
"""The presets the reproduction applies to: the paper's finger under its two readings."""

# the paper's two designs, as the gripper files name them, and as the report names them
_DESIGNS = {"initial_design": "initial", "paper_optimum": "paper-optimum"}

FIGURE_TOLERANCE = 0.01
"""Values read off the paper's colour-scaled surface plots (Figs. 7-8) and its two-decimal
captions: agreement within 0.01."""


def is_paper_finger(gripper: Gripper, name: str) -> bool:
    """Whether ``gripper`` is the paper preset ``name``, unchanged but for its ``wrapping``: the
    wrapping convention is how the finger is modelled, not which finger it is (the reproduction
    evaluates both conventions whatever the gripper holds)."""
    reference = paper_gripper(name)
    return gripper.replace(wrapping=reference.wrapping) == reference


def check_paper_gripper(gripper: Gripper) -> None:
    """ValueError unless ``gripper`` is one of the paper presets, unchanged but perhaps for its
    ``wrapping`` (the reproduction compares the paper's numbers with the paper's finger, and
    nothing else)."""
    if gripper.name not in PAPER_PRESETS or not is_paper_finger(gripper, gripper.name):
        raise ValueError(
            f"the reproduction applies to the paper's presets only ({', '.join(PAPER_PRESETS)}): it compares the "
            f"paper's published numbers with its finger; got gripper {gripper.name!r}"
        )


def configuration_name(theta1: float, theta2: float, gripper: Gripper | None = None) -> str:
    """'stretched', 'folded' or the angles, for a configuration of the paper's finger (joint
    ranges from ``gripper``, the paper preset by default)."""
    gripper = gripper or paper_gripper()
    lo, hi = gripper.joints[0].lower, gripper.joints[0].upper
    if not (gripper.joints[1].lower == lo and gripper.joints[1].upper == hi):
        raise ValueError("configuration_name expects the paper's finger: both joints over one range")
    if np.isclose(theta1, hi) and np.isclose(theta2, lo):
        return "stretched (theta1=pi/2, theta2=0)"
    if np.isclose(theta1, lo) and np.isclose(theta2, hi):
        return "folded (theta1=0, theta2=pi/2)"
    return f"theta1={theta1:.4f}, theta2={theta2:.4f} rad"


def _row(preset, claim, source, paper, model, tolerance=None, unit="", verdict=None, note=""):
    numeric = isinstance(paper, (int, float)) and isinstance(model, (int, float)) and not isinstance(paper, bool)
    difference = float(model) - float(paper) if numeric else np.nan
    if verdict is None:
        if numeric:
            verdict = "agrees" if abs(difference) <= tolerance else "disagrees"
        else:
            verdict = "agrees" if paper == model else "disagrees"
    return {
        "preset": preset,
        "claim": claim,
        "source": source,
        "paper": _fmt(paper),
        "model": _fmt(model),
        "paper_value": float(paper) if numeric else np.nan,
        "model_value": float(model) if numeric else np.nan,
        "difference": difference,
        "tolerance": np.nan if tolerance is None else float(tolerance),
        "unit": unit,
        "verdict": verdict,
        "note": note,
    }


def _fmt(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return fmt(value, ".4f")
    return str(value)


def _claims_for(gripper: Gripper) -> list[dict]:
    """The claims under the paper's wrapping (``model``, verdicts), each with its value under
    taut wrapping beside it (``taut``, ``taut_value``, and ``taut_note``: which elements the taut
    tendon leaves over the stroke, on each design's contact claim)."""
    check_paper_gripper(gripper)
    rows, _ = _claims_under(gripper.replace(wrapping="paper"))
    taut_rows, left = _claims_under(gripper.replace(wrapping="taut"))
    out = []
    for row, taut in zip(rows, taut_rows, strict=True):
        if row["claim"] != taut["claim"]:  # both lists come from one function: a bug if they differ
            raise AssertionError(f"claims out of step: {row['claim']!r} != {taut['claim']!r}")
        design = next((k for k, name in _LABEL.items() if row["claim"].startswith(f"the {name} keeps contact")), None)
        note = left[design] if design else ""
        # column order: each value beside its paper-convention twin
        out.append(
            {k: row[k] for k in ("preset", "claim", "source", "paper", "model")}
            | {"taut": taut["model"]}
            | {k: row[k] for k in ("paper_value", "model_value")}
            | {"taut_value": taut["model_value"]}
            | {k: row[k] for k in ("difference", "tolerance", "unit", "verdict", "note")}
            | {"taut_note": note}
        )
    return out


_LABEL = {"initial_design": "initial design", "paper_optimum": "optimised design"}


def _left(at_design, over_stroke) -> str:
    """Which elements the tendon does not touch at the design configuration and over the
    stroke grid (:class:`~tendon_model.model.evaluation.Evaluation` of each), as text."""

    def untouched(result):
        counts = (~result.touched & result.valid[..., None]).reshape(-1, len(result.names)).sum(axis=0)
        return [(name, int(c)) for name, c in zip(result.names, counts, strict=True) if c]

    here = untouched(at_design)
    text = "not touched at pi/4: " + ", ".join(n for n, _ in here) if here else "every element touched at pi/4"
    left = untouched(over_stroke)
    size = over_stroke.fte.size
    if left:
        grid = f"the stroke grid ({size} configurations)"
        return f"{text}; over {grid}: " + ", ".join(f"{n} not touched at {c}" for n, c in left)
    return f"{text} and at every configuration of the stroke grid"


def _claims_under(gripper: Gripper) -> tuple[list[dict], dict[str, str]]:
    """The claims' rows for ``gripper`` as its ``wrapping`` has it, and per design which elements
    the tendon leaves over the stroke grid (text)."""
    preset = gripper.name
    fitted = {key for key, name in _DESIGNS.items() if name in CALIBRATION_SETUP.get(preset, ((), (), ()))[2]}
    designs = {key: gripper.design(name) for key, name in _DESIGNS.items()}
    published = {key: PUBLISHED_FTE[name] for key, name in _DESIGNS.items()}
    label = _LABEL
    at_design = {k: float(evaluate(gripper, d, gripper.design_q).fte) for k, d in designs.items()}
    rows = []
    for key in designs:
        is_fitted = key in fitted
        rows.append(
            _row(
                preset,
                f"FTE of the {label[key]} at theta1 = theta2 = pi/4",
                "Sec. IV",
                published[key],
                at_design[key],
                5e-5,
                verdict="fitted" if is_fitted else None,
                note="calibration target: agrees by construction" if is_fitted else "independent of the calibration",
            )
        )
    paper_gain = 100 * (published["paper_optimum"] / published["initial_design"] - 1)
    model_gain = 100 * (at_design["paper_optimum"] / at_design["initial_design"] - 1)
    rows.append(
        _row(
            preset,
            "improvement of the optimised over the initial design at pi/4",
            "Sec. IV, V-1",
            25.0,
            model_gain,
            0.5,
            unit="%",
            note=f"the paper's own two FTEs give {paper_gain:.2f} %",
        )
    )

    q = stroke_grid(gripper, STROKE_GRID_POINTS)  # (21, 21, 2): axis 0 theta1, axis 1 theta2
    t1, t2 = q[..., 0], q[..., 1]
    left = {}
    extremes = {
        # design: (figure, lowest (caption), highest (caption), highest (text), text's lowest location)
        "initial_design": ("Fig. 7", 0.61, 0.66, 0.65),
        "paper_optimum": ("Fig. 8", 0.76, 0.83, 0.79),
    }
    for key, (fig, low, high_caption, high_text) in extremes.items():
        result = evaluate(gripper, designs[key], q)
        left[key] = _left(evaluate(gripper, designs[key], gripper.design_q), result)
        fte = result.fte
        i_low, i_high = np.unravel_index(np.nanargmin(fte), fte.shape), np.unravel_index(np.nanargmax(fte), fte.shape)
        where_low = configuration_name(t1[i_low], t2[i_low], gripper)
        where_high = configuration_name(t1[i_high], t2[i_high], gripper)
        name = label[key]
        rows += [
            _row(
                preset,
                f"lowest FTE of the {name} over the stroke",
                f"{fig} caption, Sec. IV",
                low,
                float(fte[i_low]),
                FIGURE_TOLERANCE,
            ),
            _row(
                preset,
                f"where the {name}'s FTE is lowest",
                f"{fig} caption",
                "stretched (theta1=pi/2, theta2=0)",
                where_low,
                note="Sec. IV's text says the initial design's lowest is at the most folded position"
                if key == "initial_design"
                else "",
            ),
            _row(
                preset,
                f"highest FTE of the {name} over the stroke",
                f"{fig} caption",
                high_caption,
                float(fte[i_high]),
                FIGURE_TOLERANCE,
            ),
            _row(
                preset,
                f"highest FTE of the {name} over the stroke (text)",
                "Sec. IV text",
                high_text,
                float(fte[i_high]),
                FIGURE_TOLERANCE,
                note=f"the text contradicts the {fig} caption ({high_caption})",
            ),
            _row(
                preset,
                f"where the {name}'s FTE is highest",
                f"{fig} caption",
                "folded (theta1=0, theta2=pi/2)",
                where_high,
            ),
        ]
        contact = result.contact  # (21, 21, 2)
        i_c = np.unravel_index(np.nanargmin(contact), contact.shape)
        pulley = result.pulley_names[i_c[2]]
        keeps = bool(in_contact(np.nanmin(contact)))
        where_c = f"{pulley}, smallest at {configuration_name(t1[i_c[:2]], t2[i_c[:2]], gripper)} (first of ties)"
        paper_claim = True if key == "paper_optimum" else "not stated"
        rows.append(
            _row(
                preset,
                f"the {name} keeps contact with both pulleys over the whole stroke",
                "Sec. VI",
                paper_claim,
                keeps,
                verdict=None if key == "paper_optimum" else ("n/a"),
                note=f"smallest contact distance over the 21 x 21 grid: {fmt(np.nanmin(contact), '.3f')} mm, {where_c}",
            )
        )
        rows.append(
            _row(
                preset,
                f"smallest contact distance of the {name} over the stroke",
                "model only",
                "n/a",
                f"{fmt(np.nanmin(contact), '.3f')} mm ({where_c})",
                verdict="n/a",
                note="positive: the tendon touches the pulley",
            )
        )

    wrap = evaluate(gripper, designs["paper_optimum"], gripper.design_q).wrap[..., gripper.route.names.index("RP2")]
    rows.append(
        _row(
            preset,
            "RP2's wrap in the optimised design (RP2 redundant)",
            "Sec. V-2",
            0.0,
            float(wrap),
            FIGURE_TOLERANCE,
            unit="rad",
            note="the paper calls RP2 possibly redundant; a wrap near 0 means it carries no load",
        )
    )
    for row in rows:
        if not row["unit"] and row["claim"].startswith(("FTE", "lowest", "highest")):
            row["unit"] = "-"
    return rows, left


def reproduction_table(presets=PAPER_PRESETS) -> pd.DataFrame:
    """One row per published claim and preset (paper presets only: :data:`PAPER_PRESETS`).

    Columns: preset, claim, source, paper, model (as text, under ``wrapping = "paper"``), taut
    (the same under the default ``wrapping = "taut"``), paper_value, model_value, taut_value,
    difference (model - paper), tolerance, unit, verdict (agrees / disagrees / fitted / n/a: the
    ``model`` column's), note, taut_note (on each design's contact claim: the elements the taut
    tendon leaves over the stroke grid).
    """
    rows = []
    for preset in presets:
        if preset not in PAPER_PRESETS:
            raise ValueError(f"the reproduction applies to the paper's presets only {PAPER_PRESETS}; got {preset!r}")
        rows += _claims_for(paper_gripper(preset))
    return pd.DataFrame(rows)


def _markdown_table(frame: pd.DataFrame, columns: list[str], headers=None) -> str:
    headers = headers or {}
    lines = ["| " + " | ".join(headers.get(c, c) for c in columns) + " |", "|" + "---|" * len(columns)]
    for _, row in frame.iterrows():
        cells = []
        for c in columns:
            v = row[c]
            if isinstance(v, float):
                v = "" if np.isnan(v) else fmt(v, "+.4f") if c == "difference" else f"{v:g}"
            cells.append(str(v).replace("|", "\\|"))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


TAUT_HEADER = "model (taut)"
"""The markdown report's header of the ``taut`` column."""

WRAPPING_HEADING = "## Two wrapping conventions"
"""The heading of the report's section on the ``taut`` column."""


def _wrapping_section(table: pd.DataFrame) -> list[str]:
    out = [
        WRAPPING_HEADING,
        "",
        'The `model` column and every verdict use `wrapping = "paper"`, the paper\'s convention: every '
        "element of the route is always wrapped, its wrap in [0, 2 pi) (Eq. 8). That is how the published "
        "numbers were computed, and it gives the first version's numbers exactly. "
        f'`{TAUT_HEADER}` is the same claim under the default `wrapping = "taut"`: an element the taut '
        "tendon does not press against is not touched (wrap 0, efficiency 1, its neighbours joined by one "
        "tangent), where the paper's convention counts a wrap near 2 pi on it. "
        "Where a design touches every element (listed below), the two "
        "conventions are the same path: its FTE there, and the calibration fitted to it, do not change. "
        "Over the stroke they differ where a design leaves an element; a pulley the tendon leaves has a "
        "negative contact distance under both (under `taut` it is minus the distance by which the straight "
        "tendon misses the pulley).",
        "",
    ]
    for preset, part in table.groupby("preset", sort=False):
        for _, row in part[part["taut_note"] != ""].iterrows():
            design = row["claim"].removeprefix("the ").partition(" keeps contact")[0]
            out.append(f"- Preset `{preset}`, {design}, `taut`: {row['taut_note']}.")
        differ = part[part["model"] != part["taut"]]
        if len(differ):
            for _, row in differ.iterrows():
                published = "" if row["paper"] == "n/a" else f" (the paper: {row['paper']})"
                out.append(
                    f"- Preset `{preset}`, {row['claim']}: {row['model']} under `paper`, {row['taut']} under "
                    f"`taut`{published}."
                )
        else:
            out.append(f"- Preset `{preset}`: every claim the same under both.")
    out.append("")
    return out


def reproduction_markdown(table: pd.DataFrame, calibrations=()) -> str:
    """The reproduction report as markdown: one table per preset, the discrepancy spelt out, and
    each claim's value under taut wrapping beside the paper-convention one (column
    :data:`TAUT_HEADER`, section :data:`WRAPPING_HEADING`)."""
    out = [
        "# Reproduction of the paper's published numbers",
        "",
        "Every number the paper publishes about its gripper, next to what this model gives. "
        "Verdicts: `agrees` within the tolerance (half a unit of the last printed digit for the text's "
        f"numbers, {FIGURE_TOLERANCE} for values read off the figures and their two-decimal captions), "
        "`fitted` where the preset was calibrated to that very number (agreement by construction, not "
        "evidence), `disagrees` otherwise, `n/a` where the paper states nothing to compare.",
        "",
    ]
    for cal in calibrations:
        params = ", ".join(f"{k} = {v:.6f} mm" for k, v in cal.parameters.items())
        report_name = {name: key for key, name in _DESIGNS.items()}
        res = ", ".join(f"{report_name.get(k, k)}: {format_residual(v)}" for k, v in cal.residuals.items())
        out.append(f"- Preset `{cal.preset}`: {params} (least squares; residuals {res}).")
    out.append("")
    out += _wrapping_section(table)
    for preset, part in table.groupby("preset", sort=False):
        n_dis = int((part["verdict"] == "disagrees").sum())
        out += [f"## Preset `{preset}`", "", f"{len(part)} claims, {n_dis} disagree.", ""]
        columns = ["claim", "source", "paper", "model", "taut", "difference", "tolerance", "verdict", "note"]
        out.append(_markdown_table(part, columns, {"taut": TAUT_HEADER}))
        out.append("")
    cal = table[(table["preset"] == "paper") & table["claim"].str.contains("optimised design keeps contact")]
    alt = table[(table["preset"] == "p1-on-axis") & table["claim"].str.startswith("FTE of the optimised")]
    if len(cal) and len(alt):
        out += [
            "## The discrepancy",
            "",
            "No reading of the paper's undisclosed parameters satisfies all of its claims at once:",
            "",
            f"- Calibrated to both published efficiencies (`paper`), the paper's optimised design "
            f"**loses contact with P1** near the folded end of the stroke ({cal['note'].iloc[0]}), "
            "although the paper says contact is kept over the full stroke.",
            f"- With P1 on the base's axis (`p1-on-axis`), that contact is kept, but the optimised design's "
            f"FTE at pi/4 is {alt['model'].iloc[0]}, not the published {alt['paper'].iloc[0]}.",
            "",
            "The `paper` preset is the default; studies report contact over the stroke for every optimum.",
            "",
        ]
    return "\n".join(out)
