"""Model subcommands of the ``tendon`` command line: evaluate, calibrate, reproduce."""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__
from .calibration import calibrate
from .evaluation import evaluate
from .gripper import PRESETS, VARIABLES, paper_gripper, stroke_grid
from .io import git_commit, write_parquet_atomic, write_text_atomic
from .paths import ensure_results_dir, results_dir

__all__ = ["register", "read_designs", "evaluation_table"]

NAMED_DESIGNS = {"initial": "initial_design", "paper-optimum": "paper_optimum"}
DESIGN_FILE_COLUMNS = (*VARIABLES, "label")


def _error(message: str):
    from .cli import CommandError

    return CommandError(message)


_PI_ANGLE = re.compile(r"^([+-]?(?:\d+\.?\d*|\.\d+)?)\*?pi(?:/(\d+\.?\d*))?$")


def _parse_angle(text: str, name: str) -> float:
    """A joint angle in rad: a number, or a multiple of pi such as 'pi/4', '3pi/8', '-pi/2'."""
    cleaned = text.strip().lower().replace(" ", "")
    match = _PI_ANGLE.match(cleaned)
    try:
        if match:
            factor = {"": 1.0, "+": 1.0, "-": -1.0}.get(match.group(1))
            factor = float(match.group(1)) if factor is None else factor
            return factor * math.pi / float(match.group(2) or 1.0)
        return float(cleaned)
    except ValueError:
        raise _error(f"--{name} must be an angle in rad such as 0.785 or pi/4; got {text!r}") from None


def read_designs(specs: list[list[str]], gripper) -> pd.DataFrame:
    """Designs from ``--design`` arguments: 8 numbers, a name, or a CSV / parquet file.

    Returns a frame with a ``label`` column and the eight design variables (mm).
    """
    frames = []
    for spec in specs:
        if len(spec) == 8:
            try:
                values = [float(v) for v in spec]
            except ValueError:
                raise _error(f"--design with 8 values needs 8 numbers (mm); got {' '.join(spec)!r}") from None
            frames.append(pd.DataFrame([values], columns=list(VARIABLES)).assign(label="design"))
        elif len(spec) == 1 and spec[0] in NAMED_DESIGNS:
            values = getattr(gripper, NAMED_DESIGNS[spec[0]])
            frames.append(pd.DataFrame([values], columns=list(VARIABLES)).assign(label=spec[0]))
        elif len(spec) == 1:
            frames.append(_read_design_file(Path(spec[0])))
        else:
            raise _error(
                f"--design takes 8 numbers (mm, order {', '.join(VARIABLES)}), 'initial', 'paper-optimum' "
                f"or a .csv/.parquet file; got {len(spec)} values: {' '.join(spec)!r}"
            )
    table = pd.concat(frames, ignore_index=True)
    return table[["label", *VARIABLES]]


def _read_design_file(path: Path) -> pd.DataFrame:
    if not path.exists():
        raise _error(f"design file {str(path)!r} does not exist (or give 8 numbers, 'initial' or 'paper-optimum')")
    try:
        if path.suffix.lower() == ".csv":
            frame = pd.read_csv(path)
        elif path.suffix.lower() in (".parquet", ".pq"):
            frame = pd.read_parquet(path)
        else:
            raise _error(f"design file {str(path)!r}: expected a .csv or .parquet file")
    except (OSError, ValueError, pd.errors.ParserError) as exc:
        raise _error(f"design file {str(path)!r} could not be read: {exc}") from None
    unknown = [c for c in frame.columns if c not in DESIGN_FILE_COLUMNS]
    missing = [c for c in VARIABLES if c not in frame.columns]
    if unknown or missing:
        parts = []
        if missing:
            parts.append(f"missing columns {missing}")
        if unknown:
            parts.append(f"unknown columns {unknown}")
        raise _error(
            f"design file {str(path)!r}: {'; '.join(parts)}; expected {list(VARIABLES)} and optionally 'label'"
        )
    if frame.empty:
        raise _error(f"design file {str(path)!r} has no rows")
    try:
        frame[list(VARIABLES)] = frame[list(VARIABLES)].astype(float)
    except ValueError as exc:
        raise _error(f"design file {str(path)!r}: design columns must be numbers (mm): {exc}") from None
    if "label" not in frame.columns:
        frame["label"] = [f"{path.stem}[{i}]" for i in range(len(frame))]
    return frame


def evaluation_table(gripper, designs: pd.DataFrame, theta1, theta2) -> pd.DataFrame:
    """One row per (design, configuration): FTE, wraps, contact distances, contact flag.

    ``theta1`` and ``theta2`` are 1-d arrays of equal length (the configurations).
    """
    x = designs[list(VARIABLES)].to_numpy(float)
    result = evaluate(gripper, x[:, None, :], np.asarray(theta1)[None, :], np.asarray(theta2)[None, :])
    n_d, n_c = result.fte.shape
    table = pd.DataFrame(
        {
            "label": np.repeat(designs["label"].to_numpy(), n_c),
            "theta1": np.tile(theta1, n_d),
            "theta2": np.tile(theta2, n_d),
            "fte": result.fte.ravel(),
        }
    )
    for k, name in enumerate(result.names):
        table[f"wrap_{name}"] = result.wrap[..., k].ravel()
    for k, i in enumerate(gripper.route.pulley_indices):
        table[f"contact_{result.names[i]}"] = result.contact[..., k].ravel()
    table["in_contact"] = result.in_contact.ravel()
    table["valid"] = result.valid.ravel()
    return table


def _write_table(table: pd.DataFrame, output: str | None) -> None:
    if output is None:
        with pd.option_context("display.width", 200, "display.max_columns", None, "display.max_rows", 500):
            print(table.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
        return
    path = Path(output)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        write_text_atomic(path, table.to_csv(index=False))
    elif suffix == ".parquet":
        write_parquet_atomic(path, table)
    else:
        raise _error(f"--output {output!r}: expected a .csv or .parquet file name")
    print(f"wrote {path} ({len(table)} rows)")


def _cmd_evaluate(args) -> int:
    gripper = paper_gripper(args.preset)
    designs = read_designs(args.design or [["initial"]], gripper)
    if args.grid is not None:
        if args.grid < 2:
            raise _error(f"--grid must be an integer >= 2; got {args.grid}")
        grid1, grid2 = np.broadcast_arrays(*stroke_grid(args.grid))
        theta1, theta2 = grid1.ravel(), grid2.ravel()
    else:
        theta1 = np.array([_parse_angle(args.theta1, "theta1")])
        theta2 = np.array([_parse_angle(args.theta2, "theta2")])
    table = evaluation_table(gripper, designs, theta1, theta2)
    if not table["valid"].all():
        bad = sorted(set(table.loc[~table["valid"], "label"]))
        print(
            f"tendon evaluate: warning: no tendon path (a pin inside or overlapping the next circle) "
            f"for {bad}: FTE and wraps are NaN there",
            file=sys.stderr,
        )
    _write_table(table, args.output)
    return 0


def _cmd_calibrate(args) -> int:
    presets = sorted(PRESETS) if args.preset == "all" else [args.preset]
    for preset in presets:
        cal = calibrate(preset)
        held = paper_gripper(preset)
        print(f"preset {preset!r}: least-squares fit to the paper's FTE at theta1 = theta2 = pi/4")
        for name, value in cal.parameters.items():
            print(f"  {name:<15} = {value:.8f} mm   (preset holds {getattr(held, name):.8f})")
        print(f"  alpha           = {cal.gripper.alpha:.5f}")
        for name in cal.targets:
            print(
                f"  FTE {name:<15} paper {cal.targets[name]:.4f}  model {cal.model[name]:.10f}  "
                f"residual {cal.residuals[name]:+.2e}"
            )
    return 0


def _cmd_reproduce(args) -> int:
    from .reproduction import reproduction_markdown, reproduction_table

    out = ensure_results_dir(results_dir(args.results))
    table = reproduction_table()
    calibrations = [calibrate(p) for p in ("paper", "p1-on-axis")]
    meta = {
        "tendon.version": __version__,
        "tendon.git_commit": git_commit(),
        "tendon.preset": json.dumps({c.preset: c.gripper.parameters() for c in calibrations}, sort_keys=True),
    }
    write_parquet_atomic(out / "reproduction.parquet", table, meta)
    write_text_atomic(out / "reproduction.md", reproduction_markdown(table, calibrations))
    counts = table["verdict"].value_counts().to_dict()
    print(
        f"wrote {out / 'reproduction.md'} and {out / 'reproduction.parquet'}: {len(table)} claims, "
        + ", ".join(f"{v} {k}" for k, v in counts.items())
    )
    return 0


def register(sub) -> None:
    """Add evaluate, calibrate and reproduce to the ``tendon`` subparsers."""
    presets = ", ".join(f"'{p}'" for p in PRESETS)
    p = sub.add_parser(
        "evaluate",
        help="FTE, wrap angles and contact distances of designs at joint angles",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Evaluate designs at one joint configuration or over a grid of the stroke.\n"
            f"A design is 8 numbers in mm, in the order {', '.join(VARIABLES)}\n"
            "(RP0 in frame A, RP1 and RP2 in frame B, RP3 in frame C).\n\n"
            "examples:\n"
            "  tendon evaluate --design initial --design paper-optimum\n"
            "  tendon evaluate --design -10.99 -10 4.75 16.5 5.97 25.27 -5.61 9.01 --theta1 pi/2 --theta2 0\n"
            "  tendon evaluate --design designs.csv --grid 21 --output table.parquet"
        ),
    )
    p.add_argument(
        "--design",
        nargs="+",
        action="append",
        metavar="VALUE",
        help="8 numbers (mm), 'initial', 'paper-optimum', or a .csv/.parquet file with columns "
        "named after the design variables (and optionally 'label'); repeatable "
        "(default: initial)",
    )
    p.add_argument("--theta1", default="pi/4", help="joint 1 angle, rad, e.g. 0.5 or pi/4 (default pi/4)")
    p.add_argument("--theta2", default="pi/4", help="joint 2 angle, rad (default pi/4)")
    p.add_argument(
        "--grid", type=int, metavar="N", help="instead of one configuration, an N x N grid over the stroke [0, pi/2]^2"
    )
    p.add_argument("--preset", default="paper", choices=sorted(PRESETS), help=f"gripper preset: {presets}")
    p.add_argument("--output", metavar="FILE", help="write a .csv or .parquet table instead of printing")
    p.set_defaults(func=_cmd_evaluate)

    p = sub.add_parser(
        "calibrate",
        help="fit the paper's two undisclosed parameters to its published efficiencies",
        description=(
            "Least-squares fit of P1's y in frame A (mm) and the bushing journal radius r_j (mm) to the "
            "paper's FTE of the initial (0.6314) and optimised (0.7906) designs at theta1 = theta2 = pi/4 "
            "('paper' preset); the 'p1-on-axis' preset holds P1 at y = 0 and fits r_j to 0.6314 alone. "
            "Prints the fit, its residuals and the values the preset holds."
        ),
    )
    p.add_argument(
        "--preset",
        default="paper",
        choices=[*sorted(PRESETS), "all"],
        help="which preset's free parameters to fit (default: paper; all: every preset)",
    )
    p.set_defaults(func=_cmd_calibrate)

    p = sub.add_parser(
        "reproduce",
        help="every number the paper publishes, next to the model's: results/reproduction.{md,parquet}",
        description="Write reproduction.md and reproduction.parquet: one row per published claim and preset, "
        "with the paper's value, the model's, the difference and a verdict.",
    )
    p.add_argument("--results", metavar="DIR", help="results folder (default: ./results or $TENDON_RESULTS)")
    p.set_defaults(func=_cmd_reproduce)
