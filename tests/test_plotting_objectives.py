"""Figures of studies that state objectives and constraints as data.

Small stored results in the results schema: a constrained single-objective run (GA on
fte_min_stroke with contact over the stroke as a hard constraint), an unconstrained one (SLSQP on
paper_cost), NSGA-II on two whole-stroke objectives and NSGA-III on three. The checks read what
the figure functions drew (axes, labels, artist data) just before the figure is saved.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from tendon_model import paper_gripper
from tendon_model.analysis.objectives import Constraint, ProblemSpec
from tendon_model.cli.plot import make_figures
from tendon_model.io import write_parquet_atomic
from tendon_model.plotting import convergence, pareto
from tendon_model.reports.report import render_report
from tendon_model.results.schema import gripper_metadata, result_columns
from tendon_model.studies.sample import write_sample_results

PROBLEMS = {
    "ga": ProblemSpec(("fte_min_stroke",), (Constraint("contact_stroke", margin_mm=0.0),)),
    "slsqp": ProblemSpec(("paper_cost",)),
    "nsga2": ProblemSpec(("fte_min_stroke", "contact_margin_stroke")),
    "nsga3": ProblemSpec(("fte", "fte_min_stroke", "contact_margin_stroke")),
}
COLUMN = {
    "fte": "fte_design",
    "contact_margin_ends": "contact_margin",
    "fte_min_stroke": "fte_min_stroke",
    "contact_margin_stroke": "contact_margin_stroke",
}


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    results = tmp_path_factory.mktemp("results")
    folder = write_sample_results(
        results,
        "stroke",
        algorithms=tuple(PROBLEMS),
        seeds=(1, 2),
        generations=5,
        population=12,
        problems=PROBLEMS,
    )
    return {
        "results": results,
        "runs": pd.read_parquet(folder / "runs.parquet"),
        "generations": pd.read_parquet(folder / "generations.parquet"),
        "pareto": pd.read_parquet(folder / "pareto.parquet"),
    }


def capture(module, monkeypatch):
    """What each figure drew: its visible axes, labels and artists, recorded before saving."""
    drawn = []
    original = module.save_figure

    def keep(fig, stem):
        drawn.append(
            {
                "axes": [ax for ax in fig.axes if ax.get_visible()],
                "suptitle": fig.get_suptitle(),
                "grid": [(ax.get_subplotspec().rowspan.start, ax.get_subplotspec().colspan.start) for ax in fig.axes],
                "visible": [ax.get_visible() for ax in fig.axes],
            }
        )
        return original(fig, stem)

    monkeypatch.setattr(module, "save_figure", keep)
    return drawn


def artists(ax, prefix):
    """Artists of ``ax`` whose gid starts with ``prefix``, by gid."""
    found = {}
    for artist in [*ax.collections, *ax.lines]:
        gid = artist.get_gid()
        if gid and gid.startswith(prefix):
            found[gid] = artist
    return found


def xy(artist):
    if hasattr(artist, "get_offsets"):
        return np.asarray(artist.get_offsets(), dtype=float)
    return np.column_stack([artist.get_xdata(), artist.get_ydata()]).astype(float)


def dominated_by_any(values, goals):
    """Independent check: for each row, whether another row is at least as good everywhere and better once."""
    f = np.asarray(values, float) * np.array([-1.0 if g == "max" else 1.0 for g in goals])
    out = []
    for i in range(len(f)):
        others = np.delete(f, i, axis=0)
        out.append(bool(np.any(np.all(others <= f[i], axis=1) & np.any(others < f[i], axis=1))))
    return np.array(out)


# ---------------------------------------------------------------------------------------------
# Pareto figure


def test_sample_writes_the_schema(stored):
    runs, gens, front = stored["runs"], stored["generations"], stored["pareto"]
    assert list(runs.columns) == result_columns("runs", paper_gripper())
    assert list(front.columns) == result_columns("pareto", paper_gripper())
    problems = dict(zip(runs["algorithm"], runs["problem"], strict=False))
    assert problems == {"ga": "single", "slsqp": "single", "nsga2": "multi-2", "nsga3": "multi-3"}
    ga = json.loads(runs.loc[runs["algorithm"] == "ga", "objectives"].iloc[0])
    assert ga == {"objectives": ["fte_min_stroke"], "constraints": [{"kind": "contact_stroke", "margin_mm": 0.0}]}
    multi = gens[gens["algorithm"].isin(["nsga2", "nsga3"])]
    assert multi["best_objective"].isna().all()
    # cumulative and never more than the designs evaluated
    for _, t in gens.groupby("task_id"):
        assert np.all(np.diff(t["n_feasible"]) >= 0) and np.all(t["n_feasible"] <= t["n_evals"])
    assert set(front["algorithm"]) == {"nsga2", "nsga3"}


def test_pareto_one_row_per_objective_set_three_projections(stored, monkeypatch, tmp_path):
    drawn = capture(pareto, monkeypatch)
    files, front = pareto.pareto_figure(paper_gripper(), stored["pareto"], stored["runs"], tmp_path / "pareto")
    assert [f.suffix for f in files] == [".png", ".svg"] and all(f.stat().st_size > 0 for f in files)
    (figure,) = drawn
    # two rows (nsga2's pair, nsga3's three projections), three columns; row 0 has one panel
    grid = [g for g, v in zip(figure["grid"], figure["visible"], strict=True) if v]
    assert sorted(grid) == [(0, 0), (1, 0), (1, 1), (1, 2)]
    assert len(figure["axes"]) == 4
    axes = {g: ax for g, ax in zip(grid, figure["axes"], strict=True)}
    expected = {
        (0, 0): ("fte_min_stroke", "contact_margin_stroke"),
        (1, 0): ("fte", "fte_min_stroke"),
        (1, 1): ("fte", "contact_margin_stroke"),
        (1, 2): ("fte_min_stroke", "contact_margin_stroke"),
    }
    rows_of = {0: ("nsga2",), 1: ("nsga3",)}
    stored_rows = stored["pareto"]
    for (r, c), (y_name, x_name) in expected.items():
        ax = axes[r, c]
        xlabel, ylabel = ax.get_xlabel(), ax.get_ylabel()
        assert xlabel.startswith(x_name) and ylabel.startswith(y_name)
        for name, label, arrow in ((x_name, xlabel, "\u2192"), (y_name, ylabel, "\u2191")):
            assert f"maximised, better {arrow}" in label
            assert ("(mm)" in label) == name.startswith("contact_margin")
        assert "better" in [t.get_text() for t in ax.texts]
        # every stored front member of the row's runs is drawn, at its stored values
        members = artists(ax, "members:")
        assert {g.split(":")[1] for g in members} == set(rows_of[r])
        for gid, artist in members.items():
            _, algorithm, seed = gid.split(":")
            rows = stored_rows[(stored_rows["algorithm"] == algorithm) & (stored_rows["seed"] == int(seed))]
            np.testing.assert_array_equal(xy(artist), rows[[COLUMN[x_name], COLUMN[y_name]]].to_numpy(float))
    # the bold set is the non-dominated set over all the row's objectives and seeds
    for r, objectives in ((0, PROBLEMS["nsga2"].objectives), (1, PROBLEMS["nsga3"].objectives)):
        rows = stored_rows[stored_rows["algorithm"].isin(rows_of[r])]
        values = rows[[COLUMN[o] for o in objectives]].to_numpy(float)
        expected_front = values[~dominated_by_any(values, ["max"] * len(objectives))]
        got = front[front["objectives"] == ",".join(objectives)]
        assert len(got) == len(expected_front) >= 1
        ax = axes[r, len(objectives) - 2]  # (0, 0) and (1, 1): y = first objective, x = last
        drawn_front = xy(artists(ax, "front")["front"])
        want = expected_front[:, [len(objectives) - 1, 0]]
        order = np.lexsort(want.T[::-1])
        np.testing.assert_array_equal(drawn_front[np.lexsort(drawn_front.T[::-1])], want[order])


def test_pareto_skips_objectives_not_stored_per_member(stored, monkeypatch, tmp_path):
    runs = stored["runs"].copy()
    nsga3 = runs["algorithm"] == "nsga3"
    runs.loc[nsga3, "objectives"] = ProblemSpec(("fte", "fte_mean_stroke", "contact_margin_stroke")).to_json()
    rows = stored["pareto"][stored["pareto"]["algorithm"] == "nsga3"]
    drawn = capture(pareto, monkeypatch)
    pareto.pareto_figure(paper_gripper(), rows, runs, tmp_path / "pareto")
    (figure,) = drawn
    (ax,) = figure["axes"]
    assert ax.get_xlabel().startswith("contact_margin_stroke (mm)") and ax.get_ylabel().startswith("fte,")
    assert "fte_mean_stroke not stored per front member" in figure["suptitle"]


def test_pareto_keeps_the_old_figure_for_fte_and_contact_margin(monkeypatch, tmp_path):
    folder = write_sample_results(tmp_path, "all", algorithms=("ga", "nsga2"), seeds=(1,), generations=3)
    runs, rows = pd.read_parquet(folder / "runs.parquet"), pd.read_parquet(folder / "pareto.parquet")
    assert json.loads(runs.loc[runs["algorithm"] == "nsga2", "objectives"].iloc[0])["objectives"] == [
        "fte",
        "contact_margin_ends",
    ]
    drawn = capture(pareto, monkeypatch)
    pareto.pareto_figure(paper_gripper(), rows, runs, tmp_path / "pareto")
    (ax,) = drawn[0]["axes"]
    assert ax.get_xlabel().startswith("stroke-contact margin (mm)")
    assert ax.get_title() == "FTE against stroke-contact margin (both maximised)"


# ---------------------------------------------------------------------------------------------
# Convergence figure


def test_feasible_share_from_cumulative_counts():
    gens = pd.DataFrame(
        {
            "study": "s",
            "task_id": ["a"] * 4 + ["b"] * 2,
            "algorithm": ["ga"] * 4 + ["de"] * 2,
            "seed": 1,
            "generation": [1, 2, 3, 4, 2, 1],  # b out of order on purpose
            "n_evals": [10, 20, 20, 35, 8, 4],
            "n_feasible": [2, 7, 7, 22, 4, 0],
        }
    )
    share = convergence.feasible_share(gens)
    a = share[share["task_id"] == "a"]
    np.testing.assert_array_equal(a["share"].to_numpy(), [0.2, 0.5, np.nan, 1.0])
    np.testing.assert_array_equal(a["n_new"].to_numpy(), [10, 10, 0, 15])
    b = share[share["task_id"] == "b"]
    assert list(b["generation"]) == [1, 2]
    np.testing.assert_array_equal(b["share"].to_numpy(), [0.0, 1.0])


def test_convergence_shows_feasibility_under_constraints(stored, monkeypatch, tmp_path):
    drawn = capture(convergence, monkeypatch)
    gens, runs = stored["generations"], stored["runs"]
    convergence.convergence_figure(gens, tmp_path / "convergence", runs=runs)
    (figure,) = drawn
    # one panel per objective of the single-objective runs, then the feasible share
    ax_min, ax_cost, ax_share = figure["axes"]
    assert ax_min.get_ylabel().startswith("best feasible fte_min_stroke so far")
    assert "higher is better" in ax_min.get_ylabel()
    assert ax_cost.get_ylabel().startswith("best feasible paper_cost so far")
    assert "lower is better" in ax_cost.get_ylabel()
    assert "share" in ax_share.get_ylabel() and "contact_stroke" in ax_share.get_title()
    # best feasible objective: each run's stored values
    lines = artists(ax_min, "best:")
    assert set(lines) == {"best:ga-1", "best:ga-2"}
    for gid, line in lines.items():
        t = gens[gens["task_id"] == gid.split(":")[1]].sort_values("n_evals")
        np.testing.assert_array_equal(xy(line), t[["n_evals", "best_objective"]].to_numpy(float))
    assert set(artists(ax_cost, "best:")) == {"best:slsqp-1", "best:slsqp-2"}
    # feasible share: only the constrained runs, each generation's new feasible / new evaluations
    lines = artists(ax_share, "share:")
    assert set(lines) == {"share:ga-1", "share:ga-2"}
    for gid, line in lines.items():
        t = gens[gens["task_id"] == gid.split(":")[1]].sort_values("generation")
        n, feasible = t["n_evals"].to_numpy(float), t["n_feasible"].to_numpy(float)
        expected = np.diff(feasible, prepend=0) / np.diff(n, prepend=0)
        np.testing.assert_allclose(line.get_ydata(), expected, rtol=0, atol=0)
        np.testing.assert_array_equal(line.get_xdata(), n)
    # the sample's constrained runs do meet infeasible designs (a share of 1 would test nothing)
    share = convergence.feasible_share(gens[gens["algorithm"] == "ga"])["share"]
    assert 0 < share.min() < 1


def test_convergence_without_constraints_is_unchanged(stored, monkeypatch, tmp_path):
    runs = stored["runs"].copy()
    runs["objectives"] = ProblemSpec(("paper_cost",)).to_json()
    drawn = capture(convergence, monkeypatch)
    convergence.convergence_figure(stored["generations"], tmp_path / "convergence", runs=runs)
    ax_cost, ax_fte = drawn[0]["axes"]
    assert ax_cost.get_ylabel().startswith("best cost F(p) so far")
    assert ax_fte.get_ylabel() == "FTE of the best-cost design so far"


def test_best_feasible_objective_starts_when_a_feasible_design_is_found(monkeypatch, tmp_path):
    """Frames written directly: no feasible design in the first two generations."""
    gripper = paper_gripper()
    spec = ProblemSpec(("contact_margin_stroke",), (Constraint("contact_stroke", margin_mm=0.5),))
    key = {"study": "s", "task_id": "de-1", "algorithm": "de", "seed": 1}
    run = {c: np.nan for c in result_columns("runs", gripper)}
    run.update(key, problem="single", objectives=spec.to_json(), status="ok", gripper="paper", feasible=True)
    gens = pd.DataFrame(
        [
            {
                **key,
                "generation": g,
                "n_evals": 10 * g,
                "best_cost": 2.0,
                "best_fte": 0.6,
                "best_objective": v,
                "n_feasible": f,
            }
            for g, v, f in ((1, np.nan, 0), (2, np.nan, 0), (3, 0.7, 3), (4, 1.2, 9))
        ],
        columns=result_columns("generations", gripper),
    )
    write_parquet_atomic(tmp_path / "g.parquet", gens, gripper_metadata(gripper))
    gens = pd.read_parquet(tmp_path / "g.parquet")
    drawn = capture(convergence, monkeypatch)
    convergence.convergence_figure(gens, tmp_path / "convergence", runs=pd.DataFrame([run]))
    ax_best, ax_share = drawn[0]["axes"]
    assert ax_best.get_ylabel().startswith("best feasible contact_margin_stroke (mm) so far")
    np.testing.assert_array_equal(artists(ax_best, "best:")["best:de-1"].get_ydata(), [np.nan, np.nan, 0.7, 1.2])
    np.testing.assert_array_equal(artists(ax_share, "share:")["share:de-1"].get_ydata(), [0.0, 0.0, 0.3, 0.6])
    summary = convergence.feasibility_summary(gens, pd.DataFrame([run]))
    assert summary["feasible_share"] == {"de": [0.0, 0.6]}
    assert summary["best_objective"] == {"contact_margin_stroke": {"de": 1.2}}
    assert summary["constraints"] == ["contact_stroke (margin 0.5 mm)"]


# ---------------------------------------------------------------------------------------------
# Manifest and report


def test_report_says_what_the_figures_show(stored):
    results = stored["results"]
    entries = make_figures(results, ["stroke"], only=["convergence", "pareto"], log=lambda _: None)
    conv, front = entries["convergence"], entries["pareto"]
    assert conv["feasibility"] is True and conv["objectives"] == ["fte_min_stroke", "paper_cost"]
    shares = convergence.feasible_share(stored["generations"][stored["generations"]["algorithm"] == "ga"])
    last = shares.sort_values("generation").groupby("task_id")["share"].last()
    assert conv["feasible_share"]["ga"][1] == round(float(np.median(last)), 4)
    assert [s["objectives"] for s in front["objective_sets"]] == [
        ["fte_min_stroke", "contact_margin_stroke"],
        ["fte", "fte_min_stroke", "contact_margin_stroke"],
    ]
    assert [len(s["pairs"]) for s in front["objective_sets"]] == [1, 3]
    text = render_report(results)
    assert "### Convergence under hard constraints" in text
    assert "share of each generation's designs that satisfy every constraint" in text
    assert "Constraints: contact_stroke (margin 0 mm)." in text
    assert "### Pareto fronts on the objectives the study names" in text
    assert "three pairwise projections" in text
    assert "Row 2: nsga3 on (fte, fte_min_stroke, contact_margin_stroke)" in text
    assert "### FTE against stroke-contact margin" not in text
