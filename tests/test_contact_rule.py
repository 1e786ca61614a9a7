"""One contact rule: every tool gives the same contact verdict, also at a contact margin of exactly 0.

The whole-stroke optimisers push the contact margin to its bound, so every whole-stroke optimum
has a pulley at margin 0 at an end of the stroke, where the contact distance is +-1e-15 or -0.0
by rounding alone. Two designs are asked here, through every tool (the study's constraint and its
runs row, ``compare.md``, ``tendon check``, ``tendon draw``, the explorer's data, ``tendon export``
and ``tendon evaluate``):

- the best design of a small whole-stroke study (DE on the paper's finger, worst FTE over the
  stroke with contact over the whole stroke as a hard constraint: ``studies/stroke.toml``'s
  problem), which lands on margin 0;
- a design bisected onto the edge: the clipped initial design with pin RP0's x moved until the
  smallest contact margin over the stroke is 0 within rounding, taken on its negative side (the
  margin a rounding error below 0), where the old rules disagreed.

And what a contact margin costs (``compare.md``'s table), and that no negative zero prints.
"""

from __future__ import annotations

import re

import numpy as np
import pandas as pd
import pytest

import tendon_model as tm
from tendon_model.analysis.objectives import Constraint, ProblemSpec, problem_values
from tendon_model.cli.app import main
from tendon_model.cli.model import evaluation_table
from tendon_model.explorer.state import Explorer
from tendon_model.model.contact import CONTACT_TOLERANCE_MM, constraint_kept, in_contact
from tendon_model.model.printing import fmt
from tendon_model.reports.export import ExportSource, element_table
from tendon_model.reports.tables import margin_cost_table
from tendon_model.review.lint import lint_gripper
from tendon_model.specs.grippers import write_gripper
from tendon_model.specs.study import load_study
from tendon_model.studies.bounds import MARGINS_MM, margin_costs
from tendon_model.studies.records import initial_point
from tendon_model.studies.runner import run_study
from tendon_model.studies.sample import write_sample_results
from tendon_model.studies.task import _design_summary

WHOLE_STROKE = ProblemSpec(("fte_min_stroke",), (Constraint("contact_stroke"),))
"""studies/stroke.toml's problem."""

ROUNDING_MM = 1e-12
"""How far from 0 a contact distance bisected onto the edge may lie: rounding of lengths of tens of mm."""

COST_TOLERANCE = 1e-6
"""How far a margin's cost may fall below 0 or below a smaller margin's: each cost is its own SLSQP
run (ftol 1e-12), so their differences carry the solver's convergence (~1e-10), far below this and
far below the costs themselves (about 0.03 FTE per mm on the paper's finger)."""

STUDY = """
name = "edge"
description = "A small whole-stroke study: worst FTE over the stroke, contact kept over the whole stroke"
gripper = "paper"
objectives = ["fte_min_stroke"]
constraints = [{ kind = "contact_stroke", margin_mm = 0.0 }]
budget = 1500

[seeds]
root = 7
count = 2

[[run]]
algorithm = "de"
options = { pop_size = 20, CR = 0.9 }
"""


def stroke_margin(gripper, x) -> float:
    return float(tm.stroke_metrics(gripper, x).contact_min)


def edge_design(gripper) -> np.ndarray:
    """The clipped initial design with x_RP0 bisected onto the contact edge, on its negative side.

    The margin is positive at x_RP0's lower bound and negative a fifth of the way up (checked);
    plain float comparisons here: this constructs the edge, it does not judge contact."""
    x, _ = initial_point(gripper)
    i = list(gripper.variable_names).index("x_RP0")
    lo, hi = float(gripper.lower[i]), float(gripper.lower[i] + 0.2 * (gripper.upper[i] - gripper.lower[i]))

    def at(v):
        y = x.copy()
        y[i] = v
        return y

    assert stroke_margin(gripper, at(lo)) > 0 > stroke_margin(gripper, at(hi))
    while True:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if stroke_margin(gripper, at(mid)) >= 0.0:
            lo = mid
        else:
            hi = mid
    return at(hi)


def worst_configuration(gripper, x) -> np.ndarray:
    """The stroke-grid configuration where the smallest contact distance occurs."""
    q = tm.stroke_grid(gripper).reshape(-1, gripper.n_joints)
    contact = tm.evaluate(gripper, x, q).contact.min(axis=-1)
    return q[int(np.argmin(contact))]


def _untouched(gripper, x, q) -> set[str]:
    """``tendon evaluate``'s untouched column at design ``x`` and configuration ``q``."""
    designs = pd.DataFrame([x], columns=list(gripper.variable_names))
    designs.insert(0, "label", ["x"])
    cell = evaluation_table(gripper, designs, np.asarray(q)[None])["untouched"].iloc[0]
    return set(str(cell).split(",")) - {""}


def verdicts(gripper, x) -> dict[str, bool]:
    """Every tool's answer to "does the tendon keep contact with (touch) every pulley", for design
    ``x``: over the stroke where the tool looks at the stroke, at the configuration of the smallest
    margin where it looks at one configuration."""
    edge = gripper.with_design(x)  # a gripper whose initial design is x, as `tendon export` writes it
    q = worst_configuration(gripper, x)
    pulleys = list(gripper.route.pulley_names)
    out = {
        "study constraint": bool(problem_values(gripper, x, WHOLE_STROKE).feasible),
        "runs row (feasible)": _design_summary(gripper, x, WHOLE_STROKE)["feasible"],
        "runs row (in contact)": _design_summary(gripper, x, WHOLE_STROKE)["in_contact_stroke"],
        "lint": not any(f.code == "pulley-contact" for f in lint_gripper(edge)),
        "evaluate": bool(tm.evaluate(gripper, x, q).in_contact) and not set(pulleys) & _untouched(gripper, x, q),
    }
    view = Explorer(gripper).view(x, q)
    at = [view.elements["name"].index(p) for p in pulleys]
    labels = [t for t in view.drawing["labels"]["text"] if t.split(" ")[0] in pulleys]
    out["explorer"] = all(view.elements["touched"][k] == "yes" for k in at) and not any(
        "not touched" in t or "contact lost" in t for t in labels
    )
    table = element_table(ExportSource(gripper, x, "edge", {}, q)).set_index("element")
    out["export"] = bool(table.loc[pulleys, "touched"].all())
    return out


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    folder = tmp_path_factory.mktemp("study")
    (folder / "edge.toml").write_text(STUDY)
    run_study(load_study(folder / "edge.toml"), folder / "results", jobs=1, progress=False)
    assert main(["compare", "--results", str(folder / "results")]) == 0
    return folder / "results"


@pytest.fixture(scope="module")
def best(study):
    runs = pd.read_parquet(study / "edge" / "runs.parquet")
    return runs.loc[runs["fte_min_stroke"].idxmax()]


def cli_verdicts(gripper, x, folder, capsys) -> dict[str, bool]:
    """``tendon check`` and ``tendon draw`` on a gripper file whose initial design is ``x``."""
    path = write_gripper(gripper.with_design(x), folder / "cli.toml")
    capsys.readouterr()
    main(["check", str(path)])
    check = capsys.readouterr().out
    q = worst_configuration(gripper, x)
    assert main(["draw", "--gripper", str(path), "--q", *map(repr, map(float, q)), "--output", str(folder / "d")]) == 0
    draw = capsys.readouterr().out
    notes = re.findall(r"\((.*)\)", draw.splitlines()[0])
    pulleys = gripper.route.pulley_names
    return {
        "tendon check": "[pulley-contact]" not in check and "out of contact" not in check,
        "tendon draw": not set(pulleys) & {w for n in notes for w in re.findall(r"[\w.-]+", n)},
        "output": check + draw,
    }


def test_the_rule_and_its_tolerance():
    # the tolerance is far above rounding (1e-15 mm here) and far below a micrometre
    assert ROUNDING_MM < CONTACT_TOLERANCE_MM < 1e-3
    assert in_contact([0.0, -0.0, -ROUNDING_MM, -CONTACT_TOLERANCE_MM]).all()
    assert not in_contact([-2 * CONTACT_TOLERANCE_MM, np.nan, -np.inf]).any()
    # the study constraint's columns G = margin - D: kept where D >= margin - tolerance
    assert constraint_kept([ROUNDING_MM, -1.0]).all() and not constraint_kept([2 * CONTACT_TOLERANCE_MM]).any()


def test_the_bisected_edge_is_at_margin_zero():
    g = tm.paper_gripper()
    x = edge_design(g)
    margin = stroke_margin(g, x)
    assert -ROUNDING_MM < margin < 0.0  # on the negative side of 0, by rounding only


@pytest.mark.parametrize("which", ["bisected edge", "study optimum"])
def test_every_tool_gives_the_same_contact_verdict(which, study, best, tmp_path, capsys):
    g = tm.paper_gripper()
    if which == "bisected edge":
        x = edge_design(g)
    else:
        x = best[list(g.variable_names)].to_numpy(dtype=float)
        # the optimiser pushed the margin onto its bound: 0 within far less than a micrometre
        assert abs(stroke_margin(g, x)) < 1e-6
        assert bool(best["feasible"]) and bool(best["in_contact_stroke"])
    got = verdicts(g, x)
    cli = cli_verdicts(g, x, tmp_path, capsys)
    got["tendon check"], got["tendon draw"] = cli["tendon check"], cli["tendon draw"]
    # every tool: in contact, touched (the margin is 0: a tangent tendon touches the pulley)
    assert all(got.values()), f"{which}: {got}\n{cli['output']}"
    assert not re.search(r"-0\.0+\b", cli["output"])


def test_compare_says_in_contact_and_prints_no_negative_zero(study, best):
    md = (study / "compare.md").read_text()
    block = md[md.index(f"run {best['task_id']}") :] if f"run {best['task_id']}" in md else md
    assert "keeps contact over the whole stroke" in block
    assert not re.search(r"-0\.0+(?![0-9])", md), "a negative zero printed in compare.md"


def test_compare_states_a_design_at_margin_zero_feasible(tmp_path):
    """compare's reference designs, re-evaluated by the model: the bisected edge design is one."""
    g = tm.paper_gripper()
    x = edge_design(g)
    edge = g.replace(designs={"edge": tuple(x)})
    write_sample_results(tmp_path, "sample", algorithms=("de",), seeds=(1,), generations=2, population=4, gripper=edge)
    assert main(["compare", "--results", str(tmp_path)]) == 0
    md = (tmp_path / "compare.md").read_text()
    line = next(s for s in md.splitlines() if s.startswith("- **Design `edge`.**"))
    assert "Feasible: it keeps contact over the whole stroke" in line and "0.000 mm" in line, line
    assert not re.search(r"-0\.0+(?![0-9])", md)


def test_negative_zero_never_prints():
    from tendon_model.explorer.app import _fmt as explorer_fmt
    from tendon_model.reports.compare import _fmt as compare_fmt

    for value in (-0.0, -1e-15, -ROUNDING_MM):
        assert fmt(value, ".3f") == "0.000" and fmt(value, "+.4f") == "+0.0000" and fmt(value, ".3g") != "-0"
        assert compare_fmt(value, 3) == "0.000" and explorer_fmt(value, 3) == "0.000"
    # anything that is not a zero keeps its sign and digits
    assert fmt(-0.0005, ".3f") == "-0.001" and fmt(-1e-15, ".3g") == "-1e-15" and fmt(float("-inf"), ".2f") == "-inf"


def test_margin_costs_table(study):
    md = (study / "compare.md").read_text()
    assert "## What a contact margin costs" in md
    section = md[md.index("## What a contact margin costs") :]
    head = next(s for s in section.splitlines() if s.startswith("| problem |"))
    for m in MARGINS_MM:
        assert f"cost of {m:g} mm" in head
    runs = {"edge": pd.read_parquet(study / "edge" / "runs.parquet")}
    table = margin_cost_table(tm.paper_gripper(), runs)
    assert list(table["margin_mm"]) == list(MARGINS_MM)
    assert table["feasible"].all()
    # the re-optimised designs keep the margin asked, by the one rule
    assert in_contact(table["contact_margin_mm"] - table["margin_mm"]).all()
    cost = table["cost"].to_numpy()
    assert np.all(cost >= -COST_TOLERANCE), cost
    assert np.all(np.diff(cost) >= -COST_TOLERANCE), cost
    assert cost[-1] > 0  # a margin of 1 mm is not free
    # compare.md prints these costs (4 decimals)
    row = next(s for s in section.splitlines() if s.startswith("| fte_min_stroke s.t. contact_stroke"))
    printed = [float(c) for c in row.split("|")[5:8]]
    np.testing.assert_allclose(printed, cost, rtol=0, atol=5e-5)


def test_margin_costs_refuse_bad_arguments():
    g = tm.paper_gripper()
    x, _ = initial_point(g)
    with pytest.raises(ValueError, match="contact_stroke"):
        margin_costs(g, x, ProblemSpec(("fte_min_stroke",)))
    with pytest.raises(ValueError, match="`margins`"):
        margin_costs(g, x, WHOLE_STROKE, margins=(0.5, 0.25))
    with pytest.raises(ValueError, match="`margins`"):
        margin_costs(g, x, WHOLE_STROKE, margins=(0.0,))
    with pytest.raises(ValueError, match="`design`"):
        margin_costs(g, x[:3], WHOLE_STROKE)
