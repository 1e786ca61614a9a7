"""Figures, drawn from stored results only.

Every figure function reads the parquet files a study wrote (see
``results/README.md``) and, where it needs geometry or a surface, re-evaluates
the model on the stored designs with the gripper stored in those files; no
optimisation is re-run here. The stored results are read by :mod:`tendon_model.results`
and the report is written by :mod:`tendon_model.reports.report` (both below this package);
the ``tendon plot`` and ``tendon report`` commands are :mod:`tendon_model.cli.plot`. No
backend is chosen here: the command line chooses ``Agg`` before it draws.

Modules
-------
style : colours, sizes, atomic saving of PNG + SVG.
labels : how the figures name designs and joint configurations.
routing : the finger and its tendon drawn to scale, any number of phalanges (paper Figs. 1 and 5).
convergence : best cost / FTE against model evaluations (Fig. 6).
surfaces : FTE over two joints at a time as heat maps (Figs. 7 and 8).
pareto : Pareto fronts on the objectives the runs name; FTE against stroke-contact margin (NSGA-II).
runtime : share of runs reaching FTE targets against evaluations (ECDF).
sensitivity : Sobol indices of an analysis (``tendon sensitivity``).
"""

import importlib

# Loaded on first use (PEP 562), so that the command line starts without matplotlib. Besides the
# figures, the names this package has always offered: the readers and the report writer, at their homes.
_WHERE = {
    "convergence_figure": "tendon_model.plotting.convergence",
    "result_columns": "tendon_model.results.schema",
    "ResultsError": "tendon_model.errors",
    "StudyResults": "tendon_model.results.data",
    "default_studies": "tendon_model.results.read",
    "load_results": "tendon_model.results.data",
    "pareto_figure": "tendon_model.plotting.pareto",
    "write_report": "tendon_model.reports.report",
    "RoutingDrawing": "tendon_model.plotting.routing",
    "draw_routing": "tendon_model.plotting.routing",
    "routing_figure": "tendon_model.plotting.routing",
    "runtime_figure": "tendon_model.plotting.runtime",
    "fte_surface_figure": "tendon_model.plotting.surfaces",
}


def __getattr__(name):
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ResultsError",
    "RoutingDrawing",
    "StudyResults",
    "convergence_figure",
    "default_studies",
    "draw_routing",
    "fte_surface_figure",
    "load_results",
    "pareto_figure",
    "result_columns",
    "routing_figure",
    "runtime_figure",
    "write_report",
]
