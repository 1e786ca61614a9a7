"""Each figure function on small stored results writes PNG + SVG of the expected pixel size."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from matplotlib.image import imread

from tendon_model import paper_gripper
from tendon_model.plotting import convergence, pareto, routing, runtime, surfaces
from tendon_model.plotting.style import DPI
from tendon_model.studies.sample import write_sample_results


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """A tiny study following results/README.md: 2 algorithms x 3 seeds, NSGA-II with a pareto file."""
    results = tmp_path_factory.mktemp("results")
    folder = write_sample_results(results, "all", algorithms=("ga", "nsga2"), seeds=(1, 2, 3), generations=6)
    return {
        "results": results,
        "runs": pd.read_parquet(folder / "runs.parquet"),
        "generations": pd.read_parquet(folder / "generations.parquet"),
        "pareto": pd.read_parquet(folder / "pareto.parquet"),
    }


@pytest.fixture
def sizes(monkeypatch):
    """Record each saved figure's size in inches (the functions close their figures)."""
    recorded = []
    for module in (routing, convergence, surfaces, pareto, runtime):
        original = module.save_figure

        def wrapper(fig, stem, _original=original):
            recorded.append(tuple(fig.get_size_inches()))
            return _original(fig, stem)

        monkeypatch.setattr(module, "save_figure", wrapper)
    return recorded


def check_files(files, size_inches):
    png = [f for f in files if f.suffix == ".png"]
    svg = [f for f in files if f.suffix == ".svg"]
    assert len(png) == 1 and len(svg) == 1
    assert svg[0].stat().st_size > 0
    image = imread(png[0])
    width, height = size_inches
    assert image.shape[:2] == (round(height * DPI), round(width * DPI))
    # Not a blank canvas.
    assert float(np.std(image[..., :3])) > 0.01
    # No temporary files left beside the figure.
    assert not [p for p in png[0].parent.iterdir() if p.name.endswith(".tmp")]


def test_routing_figure(stored, sizes, tmp_path):
    gripper = paper_gripper()
    designs = {"initial": gripper.initial_design, "paper": gripper.design("paper-optimum")}
    files, drawings = routing.routing_figure(gripper, designs, tmp_path / "routing")
    check_files(files, sizes[-1])
    assert len(drawings) == 3 and len(drawings[0]) == 2
    for row, (_, q) in zip(drawings, routing.routing_configurations(gripper), strict=True):
        for drawing in row:
            np.testing.assert_array_equal(drawing.q, q)
    # The paper's optimum loses P1 with the first joint at its lower end (0), never at its upper end.
    assert drawings[0][1].lost_contact == ("P1",) and drawings[2][1].lost_contact == ()


def test_convergence_figure(stored, sizes, tmp_path):
    files = convergence.convergence_figure(stored["generations"], tmp_path / "convergence")
    check_files(files, sizes[-1])


def test_convergence_clips_infeasible_costs(stored, sizes, tmp_path):
    gens = stored["generations"].copy()
    first = gens.groupby("task_id")["generation"].transform("min") == gens["generation"]
    gens.loc[first, "best_cost"] = 1e250  # the cost of a design with no tendon path
    files = convergence.convergence_figure(gens, tmp_path / "convergence")
    check_files(files, sizes[-1])
    lo, hi, log = convergence.cost_limits(gens["best_cost"])
    assert log and hi < 1e4


def test_surface_figure(stored, sizes, tmp_path):
    gripper = paper_gripper()
    designs = {"initial": gripper.initial_design, "paper": gripper.design("paper-optimum")}
    files, panels = surfaces.fte_surface_figure(gripper, designs, tmp_path / "surfaces", n=21)
    check_files(files, sizes[-1])
    # Two joints: one row (the only pair), one panel per design.
    assert [[p.design for p in row] for row in panels] == [["initial", "paper"]]
    extremes = surfaces.surface_extremes(p for row in panels for p in row)
    # The paper's Figs. 7 and 8: lowest FTE of the initial design ~0.61, of the optimum ~0.76.
    assert extremes["initial"][0] == pytest.approx(0.614, abs=0.01)
    assert extremes["paper"][0] == pytest.approx(0.760, abs=0.01)
    # Lost contact (the optimum's P1 near the first joint's lower end) is hatched; the initial design keeps it.
    initial, paper = panels[0]
    assert initial.in_contact.all() and initial.hatching is None
    assert not paper.in_contact.all() and paper.hatching is not None


def test_convergence_names_the_design_configuration(stored, sizes, tmp_path, monkeypatch):
    titles = []
    original = convergence.save_figure

    def keep_titles(fig, stem):
        titles.extend(ax.get_title() for ax in fig.axes)
        return original(fig, stem)

    monkeypatch.setattr(convergence, "save_figure", keep_titles)
    convergence.convergence_figure(
        stored["generations"], tmp_path / "convergence", configuration="(theta1, theta2) = (45, 45) deg"
    )
    assert "FTE at the design configuration (theta1, theta2) = (45, 45) deg" in titles


def test_pareto_figure(stored, sizes, tmp_path):
    files, front = pareto.pareto_figure(paper_gripper(), stored["pareto"], stored["runs"], tmp_path / "pareto")
    check_files(files, sizes[-1])
    assert len(front) >= 1
    # The combined set is non-dominated: no member beaten in both objectives by another.
    f, m = front["fte_design"].to_numpy(), front["contact_margin"].to_numpy()
    for i in range(len(front)):
        assert not np.any((f > f[i]) & (m > m[i]))


def test_runtime_figure(stored, sizes, tmp_path):
    files, targets = runtime.runtime_figure(stored["generations"], tmp_path / "runtime", targets=[0.6, 0.65, 0.7])
    check_files(files, sizes[-1])
    assert targets == [0.6, 0.65, 0.7]
