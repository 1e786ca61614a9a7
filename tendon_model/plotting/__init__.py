"""Figures and the report, drawn from stored results only.

Every figure function reads the parquet files a study wrote (see
``results/README.md``) and, where it needs geometry or a surface, re-evaluates
the model on the stored designs; no optimisation is re-run here.

Modules
-------
style : colours, sizes, atomic saving of PNG + SVG.
data : loading and checking stored results.
routing : the finger and its tendon drawn to scale (paper Figs. 1 and 5).
convergence : best cost / FTE against model evaluations (Fig. 6).
surfaces : FTE over the stroke as heat maps (Figs. 7 and 8).
pareto : FTE against stroke-contact margin (NSGA-II).
runtime : share of runs reaching FTE targets against evaluations (ECDF).
report : ``results/report.md``.
commands : the ``tendon plot`` and ``tendon report`` subcommands.
"""

from .convergence import convergence_figure
from .data import REQUIRED_COLUMNS, ResultsError, StudyResults, default_studies, load_results
from .pareto import pareto_figure
from .report import write_report
from .routing import RoutingDrawing, draw_routing, routing_figure
from .runtime import runtime_figure
from .surfaces import fte_surface_figure

__all__ = [
    "REQUIRED_COLUMNS",
    "ResultsError",
    "RoutingDrawing",
    "StudyResults",
    "convergence_figure",
    "default_studies",
    "draw_routing",
    "fte_surface_figure",
    "load_results",
    "pareto_figure",
    "routing_figure",
    "runtime_figure",
    "write_report",
]
