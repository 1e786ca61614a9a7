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
from .calibration import CALIBRATION_SETUP, calibrate, calibrated_values
from .cli import CommandError, int_at_least
from .evaluation import evaluate
from .gripper import Gripper, stroke_grid
from .gripper_files import PRESETS, load_gripper, paper_gripper
from .io import git_commit, write_parquet_atomic, write_text_atomic
from .paths import ensure_results_dir, results_dir
from .validation import ANGLE_LIMIT, DESIGN_LIMIT_MM, coordinate_problem

__all__ = ["register", "read_designs", "evaluation_table", "MAX_EVALUATION_ROWS"]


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
    if not isinstance(text, str):  # Python 3.11's argparse turned `--q=--` into []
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


def read_designs(specs: list[list[str]], gripper: Gripper) -> pd.DataFrame:
    """Designs from ``--design`` arguments: one number per design variable, a named design of
    the gripper, or a CSV / parquet file with the variables as columns.

    Returns a frame with a ``label`` column and the gripper's design variables. Every
    coordinate is finite and within ``validation.DESIGN_LIMIT_MM``; a file holds at most
    ``MAX_EVALUATION_ROWS`` designs. Bad input raises CommandError naming the argument, or
    the file, line (row) and column.
    """
    variables = gripper.variable_names
    n = len(variables)
    named = ", ".join(f"'{d}'" for d in gripper.design_names)
    frames = []
    for spec in specs:
        kind = _design_kind(spec, gripper)
        if kind == "numbers":
            try:
                values = [float(v) for v in spec]
            except ValueError:
                raise _error(f"--design with {n} values needs {n} numbers; got {' '.join(spec)!r}") from None
            for name, value, text in zip(variables, values, spec, strict=True):
                problem = coordinate_problem(value)
                if problem:
                    raise _error(f"--design {name} {problem}; got {text!r}")
            frames.append(pd.DataFrame([values], columns=list(variables)).assign(label="design"))
        elif kind == "named":
            frames.append(pd.DataFrame([gripper.design(spec[0])], columns=list(variables)).assign(label=spec[0]))
        elif kind == "file":
            frames.append(_read_design_file(Path(spec[0]), variables, named))
        else:
            raise _error(
                f"--design takes {n} numbers (order {', '.join(variables)}), a named design ({named}) "
                f"or a .csv/.parquet file; got {len(spec)} values: {' '.join(spec)!r}"
            )
    table = pd.concat(frames, ignore_index=True)
    return table[["label", *variables]]


def _design_kind(spec: list[str], gripper: Gripper) -> str:
    """What one ``--design`` argument is: ``"named"``, ``"file"``, ``"numbers"`` or ``"bad"``."""
    if len(spec) == 1 and spec[0] in gripper.design_names:
        return "named"
    if len(spec) == 1 and (spec[0].lower().endswith((".csv", ".parquet", ".pq")) or gripper.n_variables != 1):
        return "file"
    return "numbers" if len(spec) == gripper.n_variables else "bad"


def _design_files(specs: list[list[str]], gripper: Gripper) -> list[str]:
    """The ``--design`` arguments that name files."""
    return [spec[0] for spec in specs if _design_kind(spec, gripper) == "file"]


def _read_design_file(path: Path, variables: tuple[str, ...], named: str) -> pd.DataFrame:
    if not path.exists():
        raise _error(
            f"design file {str(path)!r} does not exist (or give {len(variables)} numbers or a named design: {named})"
        )
    suffix = path.suffix.lower()
    if suffix == ".csv":
        frame = _read_design_csv(path, variables)
    elif suffix in (".parquet", ".pq"):
        frame = _read_design_parquet(path, variables)
    else:
        raise _error(f"design file {str(path)!r}: expected a .csv or .parquet file")
    if "label" not in frame.columns:
        frame["label"] = [f"{path.stem}[{i}]" for i in range(len(frame))]
    return frame


def _check_header(path: Path, names: list[str], where: str, variables: tuple[str, ...]) -> None:
    """Column names of a design file: each variable once, optionally 'label', nothing else."""
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise _error(f"{path}: {where}column {repeated[0]!r} appears more than once")
    unknown = [c for c in names if c not in (*variables, "label")]
    missing = [c for c in variables if c not in names]
    if unknown or missing:
        parts = []
        if missing:
            parts.append(f"missing columns {missing}")
        if unknown:
            parts.append(f"unknown columns {unknown}")
        hint = " (an unnamed first column is an index: write the file with index=False)" if "" in unknown else ""
        raise _error(f"{path}: {where}{'; '.join(parts)}; expected {list(variables)} and optionally 'label'{hint}")


def _too_many_rows(path: Path):
    limit = MAX_EVALUATION_ROWS
    return _error(f"{path}: more than {limit:,} design row{'s' * (limit != 1)} (MAX_EVALUATION_ROWS)")


_CSV_BLOCK = 65_536
"""Rows a design CSV is converted in at once (numpy parses a block ~3x faster than a loop)."""


def _read_design_csv(path: Path, variables: tuple[str, ...]) -> pd.DataFrame:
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
                raise _error(f"{path}: no header line; expected {', '.join(variables)} (and optionally label)")
            names = [name.strip() for name in header]
            _check_header(path, names, "line 1: ", variables)
            columns = [names.index(name) for name in variables]
            pick = operator.itemgetter(*columns) if len(columns) > 1 else (lambda row, i=columns[0]: (row[i],))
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
                    blocks.append(_csv_coordinates(path, block, lines, variables))
                    block, lines = [], []
    except csv.Error as exc:
        raise _error(f"{path}: line {reader.line_num}: not a valid CSV line: {exc}") from None
    except UnicodeDecodeError as exc:
        raise _error(f"{path}: not a UTF-8 text file: {exc}") from None
    if block:
        blocks.append(_csv_coordinates(path, block, lines, variables))
    if not blocks:
        raise _error(f"{path}: no design rows under the header")
    frame = pd.DataFrame(np.concatenate(blocks), columns=list(variables))
    if label_at is not None:
        frame["label"] = labels
    return frame


def _csv_coordinates(path: Path, cells: list[tuple[str, ...]], lines: list[int], variables) -> np.ndarray:
    """Rows of coordinate texts (in the variables' order) as floats, each checked like ``float()``
    and ``validation.coordinate_problem``; the first bad cell is named by line and column."""
    try:
        x = np.array(cells, dtype=float)  # the same syntax as float(), in C
        if (np.abs(x) <= DESIGN_LIMIT_MM).all():
            return x
    except ValueError:
        pass
    for row, line in zip(cells, lines, strict=True):
        for name, text in zip(variables, row, strict=True):
            try:
                value = float(text)
            except ValueError:
                raise _error(f"{path}: line {line}, column {name}: expected a number (mm); got {text!r}") from None
            problem = coordinate_problem(value)
            if problem:
                raise _error(f"{path}: line {line}, column {name}: {problem}; got {text!r}")
    return np.array([[float(text) for text in row] for row in cells])  # numpy refused what float() takes


def _read_design_parquet(path: Path, variables: tuple[str, ...]) -> pd.DataFrame:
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
        _check_header(path, names, "", variables)
        frame = table.to_pandas()
    except (OSError, ValueError, pa.ArrowException) as exc:
        raise _error(f"{path}: could not be read as parquet: {exc}") from None
    if frame.empty:
        raise _error(f"{path}: no design rows")
    for name in variables:
        column = frame[name]
        if not pd.api.types.is_numeric_dtype(column) or pd.api.types.is_bool_dtype(column):
            raise _error(f"{path}: column {name}: expected numbers (mm); got {column.dtype} values")
    x = frame[list(variables)].to_numpy(dtype=float, na_value=np.nan)
    ok = np.abs(x) <= DESIGN_LIMIT_MM  # NaN (a missing value) fails too
    if not ok.all():
        i, j = (int(k) for k in np.argwhere(~ok)[0])
        value = float(x[i, j])
        raise _error(f"{path}: row {i + 1}, column {variables[j]}: {coordinate_problem(value)}; got {value!r}")
    out = pd.DataFrame(x, columns=list(variables))
    if "label" in frame.columns:
        out["label"] = frame["label"].astype(str).to_numpy()
    return out


def _pandas_index_columns(table) -> set[str]:
    """Columns pandas stored as the frame's index (its own metadata says so: not a guess)."""
    meta = table.schema.pandas_metadata or {}
    return {c for c in meta.get("index_columns", []) if isinstance(c, str)}


def evaluation_table(gripper: Gripper, designs: pd.DataFrame, q) -> pd.DataFrame:
    """One row per (design, configuration): joint angles, FTE, wraps, contact distances, contact flag.

    ``q`` has shape ``(n_configurations, n_joints)`` (rad); the joint columns are named after the joints.
    """
    q = np.asarray(q, dtype=float)
    x = designs[list(gripper.variable_names)].to_numpy(float)
    result = evaluate(gripper, x[:, None, :], q[None, :, :])
    n_d, n_c = result.fte.shape
    table = pd.DataFrame({"label": np.repeat(designs["label"].to_numpy(), n_c)})
    for j, name in enumerate(gripper.joint_names):
        table[name] = np.tile(q[:, j], n_d)
    table["fte"] = result.fte.ravel()
    for k, name in enumerate(result.names):
        table[f"wrap_{name}"] = result.wrap[..., k].ravel()
    for k, name in enumerate(result.pulley_names):
        table[f"contact_{name}"] = result.contact[..., k].ravel()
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


def _check_rows(n_designs: int, grid: int | None, n_joints: int) -> None:
    """Refuse more than MAX_EVALUATION_ROWS (design, configuration) rows, before allocating them."""
    rows = n_designs * (1 if grid is None else grid**n_joints)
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


def _joint_angles(gripper: Gripper, texts) -> np.ndarray:
    """``--q``: one angle per joint, each a number or a multiple of pi; default the design configuration."""
    if texts is None:
        return np.array([gripper.design_q])
    if len(texts) != gripper.n_joints:
        raise _error(
            f"--q takes {gripper.n_joints} angles (rad), one per joint ({', '.join(gripper.joint_names)}); "
            f"got {len(texts)}: {' '.join(texts)!r}"
        )
    return np.array([[_parse_angle(t, f"q {name}") for t, name in zip(texts, gripper.joint_names, strict=True)]])


def _cmd_evaluate(args) -> int:
    gripper = load_gripper(args.gripper)
    specs = args.design or [["initial"]]
    if args.grid is not None and args.q is not None:
        raise _error("give either --q (one configuration) or --grid N (the whole stroke), not both")
    if args.grid is None:
        q = _joint_angles(gripper, args.q)
    _check_output(args.output, [f for f in _design_files(specs, gripper) if Path(f).exists()])
    _check_rows(1, args.grid, gripper.n_joints)  # the grid alone, before any file is read
    designs = read_designs(specs, gripper)
    _check_rows(len(designs), args.grid, gripper.n_joints)
    if args.grid is not None:
        q = stroke_grid(gripper, args.grid).reshape(-1, gripper.n_joints)
    table = evaluation_table(gripper, designs, q)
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
    presets = sorted(CALIBRATION_SETUP) if args.gripper == "all" else [args.gripper]
    for preset in presets:
        if preset not in CALIBRATION_SETUP:
            raise _error(
                f"--gripper {preset!r}: calibration fits the paper's undisclosed parameters to its published "
                f"efficiencies, so it applies to the paper's grippers only: "
                f"{', '.join(sorted(CALIBRATION_SETUP))} or all"
            )
        cal = calibrate(preset)
        held = calibrated_values(paper_gripper(preset))
        print(f"gripper {preset!r}: least-squares fit to the paper's FTE at its design configuration (pi/4, pi/4)")
        for name, value in cal.parameters.items():
            print(f"  {name:<15} = {value:.8f} mm   (grippers/{preset}.toml holds {held[name]:.8f})")
        for element in cal.gripper.route.elements:
            if element.kind == "pulley":
                print(f"  alpha {element.name:<9} = {element.alpha:.5f}")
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
        "tendon.gripper": json.dumps({c.preset: c.gripper.to_dict() for c in calibrations}, sort_keys=True),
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
    shipped = ", ".join(PRESETS)
    p = sub.add_parser(
        "evaluate",
        help="FTE, wrap angles and contact distances of designs at joint angles",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=(
            "Evaluate designs of a gripper at one joint configuration or over a grid of its stroke.\n"
            "The gripper is a shipped one (" + shipped + ") or any gripper file (.toml, see\n"
            "grippers/paper.toml). A design is one number per design variable of the gripper, in the\n"
            "order of its design space (the paper's: x_RP0 y_RP0 x_RP1 y_RP1 x_RP2 y_RP2 x_RP3 y_RP3, mm),\n"
            f"each finite and within +-{DESIGN_LIMIT_MM:,.0f} (DESIGN_LIMIT_MM); or a named design of the\n"
            "gripper ('initial' and those in its [designs] table); or a .csv/.parquet file whose columns are\n"
            "the variables' names, optionally 'label', and nothing else (every CSV line has exactly the\n"
            "header's fields). Angles are in rad: a number or a multiple of pi; values that begin with '-'\n"
            "(-pi/2, -1e-3, -.5) are values, not options.\n"
            f"At most {MAX_EVALUATION_ROWS:,} rows (designs x configurations; MAX_EVALUATION_ROWS) per call.\n"
            "--output must not be one of the design files. Output columns: label, one column per joint\n"
            "(rad), fte, wrap_<element> (rad), contact_<pulley> (mm), in_contact, valid.\n\n"
            "examples:\n"
            "  tendon evaluate --design initial --design paper-optimum\n"
            "  tendon evaluate --design -10.99 -10 4.75 16.5 5.97 25.27 -5.61 9.01 --q pi/2 0\n"
            "  tendon evaluate --design initial --q -pi/2 3pi/8\n"
            "  tendon evaluate --design designs.csv --grid 21 --output table.parquet\n"
            "  tendon evaluate --gripper grippers/three-phalanx.toml --design initial --grid 11"
        ),
    )
    p.add_argument(
        "--gripper",
        default="paper",
        metavar="FILE_OR_NAME",
        help=f"a gripper file (.toml) or a shipped gripper: {shipped} (default: paper)",
    )
    p.add_argument(
        "--design",
        nargs="+",
        action="append",
        metavar="VALUE",
        help="one number per design variable, a named design ('initial', 'paper-optimum', ...), or a "
        ".csv/.parquet file with columns named after the design variables (and optionally 'label'); "
        "repeatable (default: initial)",
    )
    p.add_argument(
        "--q",
        nargs="+",
        metavar="ANGLE",
        help="joint angles, rad, one per joint in chain order, e.g. --q pi/4 pi/4 or --q 0.5 -pi/8 "
        "(default: the gripper's design configuration)",
    )
    p.add_argument(
        "--grid",
        type=int_at_least(2),
        metavar="N",
        help="instead of one configuration, N points per joint over the whole stroke (N^joints "
        f"configurations); N >= 2, and designs x N^joints at most {MAX_EVALUATION_ROWS:,}",
    )
    p.add_argument("--output", metavar="FILE", help="write a .csv or .parquet table instead of printing")
    p.set_defaults(func=_cmd_evaluate)

    p = sub.add_parser(
        "calibrate",
        help="fit the paper's two undisclosed parameters to its published efficiencies",
        description=(
            "Least-squares fit of P1's y in frame A (mm) and the bushing journal radius r_j (mm) to the "
            "paper's FTE of the initial (0.6314) and optimised (0.7906) designs at theta1 = theta2 = pi/4 "
            "(gripper 'paper'); 'p1-on-axis' holds P1 at y = 0 and fits r_j to 0.6314 alone. Prints the fit, "
            "its residuals and the values the gripper file holds. Applies to the paper's grippers only."
        ),
    )
    p.add_argument(
        "--gripper",
        default="paper",
        metavar="NAME",
        help=f"which paper gripper's free parameters to fit: {', '.join(sorted(CALIBRATION_SETUP))} or all "
        "(default: paper)",
    )
    p.set_defaults(func=_cmd_calibrate)

    p = sub.add_parser(
        "reproduce",
        help="every number the paper publishes, next to the model's: results/reproduction.{md,parquet}",
        description="Write reproduction.md and reproduction.parquet: one row per published claim and paper "
        "gripper (paper, p1-on-axis), with the paper's value, the model's, the difference and a verdict.",
    )
    p.add_argument("--results", metavar="DIR", help="results folder (default: ./results or $TENDON_RESULTS)")
    p.set_defaults(func=_cmd_reproduce)
