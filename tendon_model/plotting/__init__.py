"""Figures and the report, drawn from stored results only.

Every figure function reads the parquet files a study wrote (see
``results/README.md``) and, where it needs geometry or a surface, re-evaluates
the model on the stored designs with the gripper stored in those files; no
optimisation is re-run here.

Modules
-------
stored : the study layer's readers of stored results (the one seam with it).
style : colours, sizes, atomic saving of PNG + SVG.
data : loading and checking stored results, and the gripper they carry.
routing : the finger and its tendon drawn to scale, any number of phalanges (paper Figs. 1 and 5).
convergence : best cost / FTE against model evaluations (Fig. 6).
surfaces : FTE over two joints at a time as heat maps (Figs. 7 and 8).
pareto : FTE against stroke-contact margin (NSGA-II).
runtime : share of runs reaching FTE targets against evaluations (ECDF).
report : ``results/report.md``.
commands : the ``tendon plot`` and ``tendon report`` subcommands.
"""

import importlib

# Loaded on first use (PEP 562), so that the command line starts without matplotlib.
_WHERE = {
    "convergence_figure": "convergence",
    "result_columns": "data",
    "ResultsError": "data",
    "StudyResults": "data",
    "default_studies": "data",
    "load_results": "data",
    "pareto_figure": "pareto",
    "write_report": "report",
    "RoutingDrawing": "routing",
    "draw_routing": "routing",
    "routing_figure": "routing",
    "runtime_figure": "runtime",
    "fte_surface_figure": "surfaces",
}


def __getattr__(name):
    if name in _WHERE:
        return getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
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
