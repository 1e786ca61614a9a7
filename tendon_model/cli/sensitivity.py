"""``tendon sensitivity FILE.toml``: Sobol indices of an analysis file, written to the results folder and drawn."""

from __future__ import annotations

import argparse
import time

__all__ = ["register"]


def _command(args) -> int:
    from ..paths import ensure_results_dir, results_dir
    from ..specs.analysis import load_analysis
    from ..studies.sensitivity import run_analysis, write_result

    analysis = load_analysis(args.file)
    start = time.perf_counter()
    result = run_analysis(analysis)
    out = ensure_results_dir(results_dir(args.results))
    target = write_result(analysis, result, out)
    t = result.timings
    print(
        f"{target}: {len(analysis.design_names)} designs x {result.n_samples} samples "
        f"({len(analysis.spec)} parameters, n_base {result.n_base}) in {time.perf_counter() - start:.1f} s "
        f"(model {t['model']:.1f} s, SALib's sampling {t['sampling']:.1f} s, the indices {t['analysis']:.1f} s)"
    )
    if not args.no_figure:
        import matplotlib

        matplotlib.use("Agg")  # headless: the command line draws on machines without a display
        from ..plotting.sensitivity import sensitivity_figure

        for path in sensitivity_figure(target, out / "figures" / analysis.name):
            print(path)
    return 0


def register(sub) -> None:
    """Add ``tendon sensitivity`` to the ``tendon`` subparsers."""
    p = sub.add_parser(
        "sensitivity",
        help="Sobol indices (first order, total) of FTE, worst stroke FTE and contact margin to uncertain parameters",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Global sensitivity analysis of an analysis file (see analyses/sensitivity.toml): Saltelli's\n"
            "sampling on a scrambled Sobol sequence and SALib's Sobol estimators, seeded. Writes\n"
            "RESULTS/sensitivity/<name>.parquet (one row per design x output x parameter: S1, S1_conf,\n"
            "ST, ST_conf) and RESULTS/figures/<name>.png/.svg."
        ),
    )
    p.add_argument("file", metavar="FILE.toml", help="the analysis file")
    p.add_argument("--results", metavar="DIR", help="results folder (default: ./results or $TENDON_RESULTS)")
    p.add_argument("--no-figure", action="store_true", help="write the parquet only")
    p.set_defaults(func=_command)
