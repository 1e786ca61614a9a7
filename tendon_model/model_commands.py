"""Model subcommands of the ``tendon`` command line: evaluate, calibrate, reproduce."""

from __future__ import annotations

import argparse
import csv
import json
import math
import operator
import os
import re
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from . import __version__
from .calibration import calibrate
from .cli import CommandError, int_at_least
from .evaluation import evaluate
from .gripper import PRESETS, VARIABLES, paper_gripper, stroke_grid
from .io import git_commit, write_parquet_atomic, write_text_atomic
from .paths import ensure_results_dir, results_dir
from .validation import ANGLE_LIMIT, DESIGN_LIMIT_MM, coordinate_problem

__all__ = ["register", "read_designs", "evaluation_table", "MAX_EVALUATION_ROWS"]

NAMED_DESIGNS = {"initial": "initial_design", "paper-optimum": "paper_optimum"}
DESIGN_FILE_COLUMNS = (*VARIABLES, "label")

MAX_EVALUATION_ROWS = 10_000_000
"""Most (design, configuration) rows one ``tendon evaluate`` computes, checked before anything
is allocated. A row takes about 0.43 kB while the table is built: one design on a 3162 x 3162
grid (1e7 rows) written to parquet peaked at 4.3 GB and took 22 s on the 2-core machine."""


def _error(message: str) -> CommandError:
    return CommandError(message)


_NUMBER = r"(?:\d+(?:\.\d*)?|\.\d+)(?:e[+-]?\d+)?"
_PI_ANGLE = re.compile(rf"([+-]?(?:{_NUMBER})?)\*?pi(?:/({_NUMBER}))?")
_ANGLE_HINT = "an angle in rad such as 0.785, pi/4, 3pi/8 or -pi/2"


def _parse_angle(text: str, name: str) -> float:
    """A joint angle in rad: a number, or a multiple of pi such as 'pi/4', '3pi/8', '-0.5*pi'.

    Within [-2 pi, 2 pi] (``validation.ANGLE_LIMIT``); anything else is a CommandError naming ``--name``.
    """
    if not isinstance(text, str):  # Python 3.11's argparse turns `--theta1=--` into []
        text = " ".join(text)
    cleaned = text.strip().lower().replace(" ", "")
    match = _PI_ANGLE.fullmatch(cleaned)
    try:
        if match:
            factor = {"": 1.0, "+": 1.0, "-": -1.0}.get(match.group(1))
            factor = float(match.group(1)) if factor is None else factor
            value = factor * math.pi / float(match.group(2) or 1.0)
        else:
            value = float(cleaned)
    except ValueError:
        raise _error(f"--{name} must be {_ANGLE_HINT}; got {text!r}") from None
    except ZeroDivisionError:
        raise _error(f"--{name} {text!r} divides by zero; expected {_ANGLE_HINT}") from None
    if not math.isfinite(value):
        raise _error(f"--{name} must be a finite angle in rad ({_ANGLE_HINT}); got {text!r}")
    if abs(value) > ANGLE_LIMIT:
        raise _error(f"--{name} must be in rad within [-2 pi, 2 pi]; got {text!r} (degrees given by mistake?)")
    return value


def read_designs(specs: list[list[str]], gripper) -> pd.DataFrame:
    """Designs from ``--design`` arguments: 8 numbers, a name, or a CSV / parquet file.

    Returns a frame with a ``label`` column and the eight design variables (mm). Every
    coordinate is finite and within ``validation.DESIGN_LIMIT_MM``; a file holds at most
    ``MAX_EVALUATION_ROWS`` designs. Bad input raises CommandError naming the argument, or
    the file, line (row) and column.
    """
    frames = []
    for spec in specs:
        if len(spec) == 8:
            try:
                values = [float(v) for v in spec]
            except ValueError:
                raise _error(f"--design with 8 values needs 8 numbers (mm); got {' '.join(spec)!r}") from None
            for name, value, text in zip(VARIABLES, values, spec, strict=True):
                problem = coordinate_problem(value)
                if problem:
                    raise _error(f"--design {name} {problem}; got {text!r}")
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


def _design_files(specs: list[list[str]]) -> list[str]:
    """The ``--design`` arguments that name files."""
    return [spec[0] for spec in specs if len(spec) == 1 and spec[0] not in NAMED_DESIGNS]


def _read_design_file(path: Path) -> pd.DataFrame:
    if not path.exists():
        raise _error(f"design file {str(path)!r} does not exist (or give 8 numbers, 'initial' or 'paper-optimum')")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        frame = _read_design_csv(path)
    elif suffix in (".parquet", ".pq"):
        frame = _read_design_parquet(path)
    else:
        raise _error(f"design file {str(path)!r}: expected a .csv or .parquet file")
    if "label" not in frame.columns:
        frame["label"] = [f"{path.stem}[{i}]" for i in range(len(frame))]
    return frame


def _check_header(path: Path, names: list[str], where: str) -> None:
    """Column names of a design file: each variable once, optionally 'label', nothing else."""
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise _error(f"{path}: {where}column {repeated[0]!r} appears more than once")
    unknown = [c for c in names if c not in DESIGN_FILE_COLUMNS]
    missing = [c for c in VARIABLES if c not in names]
    if unknown or missing:
        parts = []
        if missing:
            parts.append(f"missing columns {missing}")
        if unknown:
            parts.append(f"unknown columns {unknown}")
        hint = " (an unnamed first column is an index: write the file with index=False)" if "" in unknown else ""
        raise _error(f"{path}: {where}{'; '.join(parts)}; expected {list(VARIABLES)} and optionally 'label'{hint}")


def _too_many_rows(path: Path):
    limit = MAX_EVALUATION_ROWS
    return _error(f"{path}: more than {limit:,} design row{'s' * (limit != 1)} (MAX_EVALUATION_ROWS)")


_CSV_BLOCK = 65_536
"""Rows a design CSV is converted in at once (numpy parses a block ~3x faster than a loop)."""


def _read_design_csv(path: Path) -> pd.DataFrame:
    """A design CSV, strictly: every row has exactly the header's fields, every coordinate is a
    finite number within DESIGN_LIMIT_MM; errors give the line (1-based, as in an editor) and column.

    Read with the csv module rather than pandas, which takes the first value of a row with one
    field too many for an index and shifts the rest (a different design, silently).
    """
    try:
        with path.open(newline="", encoding="utf-8-sig") as file:
            reader = csv.reader(file, strict=True)
            header = next(reader, None)
            if header is None:
                raise _error(f"{path}: no header line; expected {', '.join(VARIABLES)} (and optionally label)")
            names = [name.strip() for name in header]
            _check_header(path, names, "line 1: ")
            pick = operator.itemgetter(*(names.index(name) for name in VARIABLES))
            label_at = names.index("label") if "label" in names else None
            shown = f"{names[0]}, ..., {names[-1]}"
            blocks, labels, block, lines, n_rows = [], [], [], [], 0
            for fields in reader:
                if not fields:
                    continue  # a blank line
                if len(fields) != len(names):
                    raise _error(
                        f"{path}: line {reader.line_num}: expected {len(names)} fields ({shown}), got {len(fields)}"
                    )
                n_rows += 1
                if n_rows > MAX_EVALUATION_ROWS:
                    raise _too_many_rows(path)
                block.append(pick(fields))
                lines.append(reader.line_num)
                if label_at is not None:
                    labels.append(fields[label_at])
                if len(block) == _CSV_BLOCK:
                    blocks.append(_csv_coordinates(path, block, lines))
                    block, lines = [], []
    except csv.Error as exc:
        raise _error(f"{path}: line {reader.line_num}: not a valid CSV line: {exc}") from None
    except UnicodeDecodeError as exc:
        raise _error(f"{path}: not a UTF-8 text file: {exc}") from None
    if block:
        blocks.append(_csv_coordinates(path, block, lines))
    if not blocks:
        raise _error(f"{path}: no design rows under the header")
    frame = pd.DataFrame(np.concatenate(blocks), columns=list(VARIABLES))
    if label_at is not None:
        frame["label"] = labels
    return frame


def _csv_coordinates(path: Path, cells: list[tuple[str, ...]], lines: list[int]) -> np.ndarray:
    """Rows of coordinate texts (in VARIABLES order) as floats, each checked like ``float()``
    and ``validation.coordinate_problem``; the first bad cell is named by line and column."""
    try:
        x = np.array(cells, dtype=float)  # the same syntax as float(), in C
        if (np.abs(x) <= DESIGN_LIMIT_MM).all():
            return x
    except ValueError:
        pass
    for row, line in zip(cells, lines, strict=True):
        for name, text in zip(VARIABLES, row, strict=True):
            try:
                value = float(text)
            except ValueError:
                raise _error(f"{path}: line {line}, column {name}: expected a number (mm); got {text!r}") from None
            problem = coordinate_problem(value)
            if problem:
                raise _error(f"{path}: line {line}, column {name}: {problem}; got {text!r}")
    return np.array([[float(text) for text in row] for row in cells])  # numpy refused what float() takes


def _read_design_parquet(path: Path) -> pd.DataFrame:
    """A design parquet file: the CSV's column rules, numeric columns, finite values within
    DESIGN_LIMIT_MM; errors give the row (1-based) and column."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    try:
        n_rows = pq.ParquetFile(path).metadata.num_rows
        if n_rows > MAX_EVALUATION_ROWS:
            raise _too_many_rows(path)
        table = pq.read_table(path)
        names = [n for n in table.column_names if n not in _pandas_index_columns(table)]
        _check_header(path, names, "")
        frame = table.to_pandas()
    except (OSError, ValueError, pa.ArrowException) as exc:
        raise _error(f"{path}: could not be read as parquet: {exc}") from None
    if frame.empty:
        raise _error(f"{path}: no design rows")
    for name in VARIABLES:
        column = frame[name]
        if not pd.api.types.is_numeric_dtype(column) or pd.api.types.is_bool_dtype(column):
            raise _error(f"{path}: column {name}: expected numbers (mm); got {column.dtype} values")
    x = frame[list(VARIABLES)].to_numpy(dtype=float, na_value=np.nan)
    ok = np.abs(x) <= DESIGN_LIMIT_MM  # NaN (a missing value) fails too
    if not ok.all():
        i, j = (int(k) for k in np.argwhere(~ok)[0])
        value = float(x[i, j])
        raise _error(f"{path}: row {i + 1}, column {VARIABLES[j]}: {coordinate_problem(value)}; got {value!r}")
    out = pd.DataFrame(x, columns=list(VARIABLES))
    if "label" in frame.columns:
        out["label"] = frame["label"].astype(str).to_numpy()
    return out


def _pandas_index_columns(table) -> set[str]:
    """Columns pandas stored as the frame's index (its own metadata says so: not a guess)."""
    meta = table.schema.pandas_metadata or {}
    return {c for c in meta.get("index_columns", []) if isinstance(c, str)}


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


def _check_output(output: str | None, design_files: list[str]) -> None:
    """``--output``: a .csv or .parquet name that is none of the design files read."""
    if output is None:
        return
    if Path(output).suffix.lower() not in (".csv", ".parquet"):
        raise _error(f"--output {output!r}: expected a .csv or .parquet file name")
    for source in design_files:
        if _same_file(Path(output), Path(source)):
            raise _error(
                f"--output {output!r} is the design file {source!r} given to --design: "
                "refusing to overwrite an input; choose another --output"
            )


def _same_file(a: Path, b: Path) -> bool:
    """True if ``a`` and ``b`` are one file: the same path, a symlink to it, or a hard link."""
    try:
        return os.path.samefile(a, b)
    except OSError:  # one of them does not exist (yet): only equal paths can be the same
        return a.resolve() == b.resolve()


def _check_rows(n_designs: int, grid: int | None) -> None:
    """Refuse more than MAX_EVALUATION_ROWS (design, configuration) rows, before allocating them."""
    rows = n_designs * (1 if grid is None else grid * grid)
    if rows <= MAX_EVALUATION_ROWS:
        return
    designs = f"{n_designs:,} design{'s' * (n_designs != 1)}"
    source = f"{designs} give{'s' * (n_designs == 1)}" if grid is None else f"--grid {grid} with {designs} gives"
    raise _error(
        f"{source} {rows:,} rows (designs x configurations); the limit is {MAX_EVALUATION_ROWS:,} "
        "(MAX_EVALUATION_ROWS): use a smaller --grid or fewer designs"
    )


def _write_table(table: pd.DataFrame, output: str | None) -> None:
    if output is None:
        with pd.option_context("display.width", 200, "display.max_columns", None, "display.max_rows", 500):
            print(table.to_string(index=False, float_format=lambda v: f"{v:.4f}"))
        return
    path = Path(output)
    if path.suffix.lower() == ".csv":
        write_text_atomic(path, table.to_csv(index=False))
    else:
        write_parquet_atomic(path, table)
    print(f"wrote {path} ({len(table)} rows)")


def _cmd_evaluate(args) -> int:
    gripper = paper_gripper(args.preset)
    specs = args.design or [["initial"]]
    if args.grid is None:
        theta1 = np.array([_parse_angle(args.theta1, "theta1")])
        theta2 = np.array([_parse_angle(args.theta2, "theta2")])
    _check_output(args.output, [f for f in _design_files(specs) if Path(f).exists()])
    designs = read_designs(specs, gripper)
    _check_rows(len(designs), args.grid)
    if args.grid is not None:
        grid1, grid2 = np.broadcast_arrays(*stroke_grid(args.grid))
        theta1, theta2 = grid1.ravel(), grid2.ravel()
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
            "(RP0 in frame A, RP1 and RP2 in frame B, RP3 in frame C), each finite and within\n"
            f"+-{DESIGN_LIMIT_MM:,.0f} mm (DESIGN_LIMIT_MM). Angles are in rad: a number or a multiple of pi;\n"
            "values that begin with '-' (-pi/2, -1e-3, -.5) are values, not options.\n"
            "A design file (.csv or .parquet) has the eight variables as columns, optionally\n"
            "'label', and nothing else; every CSV line has exactly the header's fields.\n"
            f"At most {MAX_EVALUATION_ROWS:,} rows (designs x configurations; MAX_EVALUATION_ROWS)\n"
            "per call. --output must not be one of the design files.\n\n"
            "examples:\n"
            "  tendon evaluate --design initial --design paper-optimum\n"
            "  tendon evaluate --design -10.99 -10 4.75 16.5 5.97 25.27 -5.61 9.01 --theta1 pi/2 --theta2 0\n"
            "  tendon evaluate --design initial --theta1 -pi/2 --theta2 3pi/8\n"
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
    p.add_argument("--theta1", default="pi/4", help="joint 1 angle, rad, e.g. 0.5, pi/4, 3pi/8 or -pi/2 (default pi/4)")
    p.add_argument("--theta2", default="pi/4", help="joint 2 angle, rad (default pi/4)")
    p.add_argument(
        "--grid",
        type=int_at_least(2),
        metavar="N",
        help="instead of one configuration, an N x N grid over the stroke [0, pi/2]^2; N >= 2, and "
        f"designs x N^2 at most {MAX_EVALUATION_ROWS:,}",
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
