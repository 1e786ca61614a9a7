"""The designs ``--design`` names: numbers, a gripper's design names, or CSV / parquet design files, read strictly."""

from __future__ import annotations

import csv
import operator
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import SpecError
from ..model.checks import DESIGN_LIMIT_MM, coordinate_problem
from ..model.gripper import Gripper
from ..model.limits import first_design_value_problem

__all__ = ["read_designs", "design_files", "MAX_EVALUATION_ROWS"]

MAX_EVALUATION_ROWS = 10_000_000
"""Most (design, configuration) rows one ``tendon evaluate`` computes, checked before anything
is allocated. A row takes about 0.43 kB while the table is built: one design on a 3162 x 3162
grid (1e7 rows) written to parquet peaked at 4.3 GB and took 22 s on the 2-core machine."""


def _shown(names) -> str:
    names = list(names)
    return ", ".join(names) if len(names) <= 4 else f"{names[0]}, ..., {names[-1]}"


def read_designs(specs: list[list[str]], gripper: Gripper) -> pd.DataFrame:
    """Designs from ``--design`` arguments: ``n_variables`` numbers, a design name, a CSV /
    parquet file whose columns are the gripper's variable names, or a study's ``runs.parquet``
    (each finished run's best design, labelled by its task id).

    Returns a frame with a ``label`` column and one column per design variable. Every value is
    finite and within ``model.checks.DESIGN_LIMIT_MM``; a file holds at most ``MAX_EVALUATION_ROWS``
    designs. Bad input raises SpecError naming the argument, or the file, line (row) and column.
    """
    names = list(gripper.variable_names)
    n = len(names)
    frames = []
    for spec in specs:
        if len(spec) == 1 and spec[0] in gripper.design_names:
            values = gripper.design(spec[0])
            frames.append(pd.DataFrame([values], columns=names).assign(label=spec[0]))
        elif len(spec) == n and (n > 1 or _is_number(spec[0])):
            try:
                values = [float(v) for v in spec]
            except ValueError:
                raise SpecError(
                    f"--design with {n} values needs {n} numbers ({_shown(names)}); got {' '.join(spec)!r}"
                ) from None
            for name, value, text in zip(names, values, spec, strict=True):
                problem = coordinate_problem(value)
                if problem:
                    raise SpecError(f"--design {name} {problem}; got {text!r}")
            frames.append(pd.DataFrame([values], columns=names).assign(label="design"))
        elif len(spec) == 1:
            frames.append(_read_design_file(Path(spec[0]), gripper))
        else:
            raise SpecError(
                f"--design takes {n} numbers (gripper {gripper.name!r}: {', '.join(names)}), a design name "
                f"({', '.join(repr(d) for d in gripper.design_names)}) or a .csv/.parquet file; "
                f"got {len(spec)} values: {' '.join(spec)!r}"
            )
    table = pd.concat(frames, ignore_index=True)
    table = table[["label", *names]]
    found = first_design_value_problem(gripper, table[names].to_numpy(float))
    if found:
        (row,), problem = found
        raise SpecError(f"--design {table['label'].iloc[row]!r}: {problem}")
    return table


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def design_files(specs: list[list[str]], gripper: Gripper) -> list[str]:
    """The ``--design`` arguments that name files (read by :func:`read_designs` as design files)."""
    return [
        spec[0]
        for spec in specs
        if len(spec) == 1
        and spec[0] not in gripper.design_names
        and not (gripper.n_variables == 1 and _is_number(spec[0]))
    ]


def _read_design_file(path: Path, gripper: Gripper) -> pd.DataFrame:
    names = gripper.variable_names
    if not path.exists():
        raise SpecError(
            f"design file {str(path)!r} does not exist (or give {len(names)} numbers or a design name: "
            f"{', '.join(repr(d) for d in gripper.design_names)})"
        )
    suffix = path.suffix.lower()
    if suffix == ".csv":
        frame = _read_design_csv(path, names)
    elif suffix in (".parquet", ".pq"):
        frame = _read_design_parquet(path, names)
    else:
        raise SpecError(f"design file {str(path)!r}: expected a .csv or .parquet file")
    if "label" not in frame.columns:
        frame["label"] = [f"{path.stem}[{i}]" for i in range(len(frame))]
    return frame


def _check_header(path: Path, names: list[str], variables, where: str) -> None:
    """Column names of a design file: each variable once, optionally 'label', nothing else."""
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise SpecError(f"{path}: {where}column {repeated[0]!r} appears more than once")
    unknown = [c for c in names if c not in (*variables, "label")]
    missing = [c for c in variables if c not in names]
    if unknown or missing:
        parts = []
        if missing:
            parts.append(f"missing columns {missing}")
        if unknown:
            parts.append(f"unknown columns {unknown}")
        hint = " (an unnamed first column is an index: write the file with index=False)" if "" in unknown else ""
        raise SpecError(
            f"{path}: {where}{'; '.join(parts)}; expected the gripper's variables {list(variables)} "
            f"and optionally 'label'{hint}"
        )


def _too_many_rows(path: Path):
    limit = MAX_EVALUATION_ROWS
    return SpecError(f"{path}: more than {limit:,} design row{'s' * (limit != 1)} (MAX_EVALUATION_ROWS)")


_CSV_BLOCK = 65_536
"""Rows a design CSV is converted in at once (numpy parses a block ~3x faster than a loop)."""


def _read_design_csv(path: Path, variables) -> pd.DataFrame:
    """A design CSV, strictly: every row has exactly the header's fields, every value is a
    finite number within DESIGN_LIMIT_MM; errors give the line (1-based, as in an editor) and column.

    Read with the csv module rather than pandas, which takes the first value of a row with one
    field too many for an index and shifts the rest (a different design, silently).
    """
    variables = list(variables)
    try:
        with path.open(newline="", encoding="utf-8-sig") as file:
            reader = csv.reader(file, strict=True)
            header = next(reader, None)
            if header is None:
                raise SpecError(f"{path}: no header line; expected {', '.join(variables)} (and optionally label)")
            names = [name.strip() for name in header]
            _check_header(path, names, variables, "line 1: ")
            indices = [names.index(name) for name in variables]
            pick = (lambda fields: tuple(fields[i] for i in indices)) if len(indices) == 1 else None
            pick = pick or operator.itemgetter(*indices)
            label_at = names.index("label") if "label" in names else None
            shown = f"{names[0]}, ..., {names[-1]}" if len(names) > 1 else names[0]
            blocks, labels, block, lines, n_rows = [], [], [], [], 0
            for fields in reader:
                if not fields:
                    continue  # a blank line
                if len(fields) != len(names):
                    raise SpecError(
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
                    blocks.append(_csv_values(path, block, lines, variables))
                    block, lines = [], []
    except csv.Error as exc:
        raise SpecError(f"{path}: line {reader.line_num}: not a valid CSV line: {exc}") from None
    except UnicodeDecodeError as exc:
        raise SpecError(f"{path}: not a UTF-8 text file: {exc}") from None
    if block:
        blocks.append(_csv_values(path, block, lines, variables))
    if not blocks:
        raise SpecError(f"{path}: no design rows under the header")
    frame = pd.DataFrame(np.concatenate(blocks), columns=variables)
    if label_at is not None:
        frame["label"] = labels
    return frame


def _csv_values(path: Path, cells: list[tuple[str, ...]], lines: list[int], variables) -> np.ndarray:
    """Rows of value texts (in the variables' order) as floats, each checked like ``float()``
    and ``model.checks.coordinate_problem``; the first bad cell is named by line and column."""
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
                raise SpecError(f"{path}: line {line}, column {name}: expected a number (mm); got {text!r}") from None
            problem = coordinate_problem(value)
            if problem:
                raise SpecError(f"{path}: line {line}, column {name}: {problem}; got {text!r}")
    return np.array([[float(text) for text in row] for row in cells])  # numpy refused what float() takes


def _read_design_parquet(path: Path, variables) -> pd.DataFrame:
    """A design parquet file: the CSV's column rules, numeric columns, finite values within
    DESIGN_LIMIT_MM; errors give the row (1-based) and column. A study's ``runs.parquet`` is read
    as its runs' best designs, one row per run labelled by task id (:func:`_study_runs`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    variables = list(variables)
    try:
        n_rows = pq.ParquetFile(path).metadata.num_rows
        if n_rows > MAX_EVALUATION_ROWS:
            raise _too_many_rows(path)
        table = pq.read_table(path)
        names = [n for n in table.column_names if n not in _pandas_index_columns(table)]
        runs = _is_study_runs(table)
        if not runs:
            _check_header(path, names, variables, "")
            frame = table.to_pandas()
    except SpecError:
        raise
    except (OSError, ValueError, pa.ArrowException) as exc:
        raise SpecError(f"{path}: could not be read as parquet: {exc}") from None
    if runs:
        return _study_runs(path, table, variables)
    if frame.empty:
        raise SpecError(f"{path}: no design rows")
    for name in variables:
        column = frame[name]
        if not pd.api.types.is_numeric_dtype(column) or pd.api.types.is_bool_dtype(column):
            raise SpecError(f"{path}: column {name}: expected numbers (mm); got {column.dtype} values")
    x = frame[variables].to_numpy(dtype=float, na_value=np.nan)
    ok = np.abs(x) <= DESIGN_LIMIT_MM  # NaN (a missing value) fails too
    if not ok.all():
        i, j = (int(k) for k in np.argwhere(~ok)[0])
        value = float(x[i, j])
        raise SpecError(f"{path}: row {i + 1}, column {variables[j]}: {coordinate_problem(value)}; got {value!r}")
    out = pd.DataFrame(x, columns=variables)
    if "label" in frame.columns:
        out["label"] = frame["label"].astype(str).to_numpy()
    return out


def _pandas_index_columns(table) -> set[str]:
    """Columns pandas stored as the frame's index (its own metadata says so: not a guess)."""
    meta = table.schema.pandas_metadata or {}
    return {c for c in meta.get("index_columns", []) if isinstance(c, str)}


def _is_study_runs(table) -> bool:
    """A study's ``runs.parquet`` (``tendon study run`` writes it): its metadata names the study."""
    meta = table.schema.metadata or {}
    return b"tendon.study" in meta and "task_id" in table.column_names and "status" in table.column_names


def _study_runs(path: Path, table, variables) -> pd.DataFrame:
    """The best design of each run of a study's ``runs.parquet``, labelled by task id: its design
    columns (one per design variable) and nothing else; runs that failed (status other than
    ``ok``) have no design and are left out."""
    from ..results.folder import stored_gripper_name

    meta = table.schema.metadata
    study = meta[b"tendon.study"].decode()
    gripper = stored_gripper_name(meta)
    missing = [c for c in variables if c not in table.column_names]
    if missing:
        raise SpecError(
            f"{path}: the runs of study {study!r} (gripper {gripper!r}) have no design columns {missing}: "
            f"they are designs of another gripper; give --gripper the study's gripper"
        )
    frame = table.select(["task_id", "status", *variables]).to_pandas()
    frame = frame[frame["status"] == "ok"]
    if frame.empty:
        raise SpecError(f"{path}: no run of study {study!r} finished (status ok): no design to evaluate")
    for name in variables:
        if not pd.api.types.is_numeric_dtype(frame[name]) or pd.api.types.is_bool_dtype(frame[name]):
            raise SpecError(f"{path}: column {name}: expected numbers (mm); got {frame[name].dtype} values")
    x = frame[list(variables)].to_numpy(dtype=float, na_value=np.nan)
    ok = np.abs(x) <= DESIGN_LIMIT_MM
    if not ok.all():
        i, j = (int(k) for k in np.argwhere(~ok)[0])
        value = float(x[i, j])
        task = frame["task_id"].iloc[i]
        raise SpecError(f"{path}: run {task}, column {variables[j]}: {coordinate_problem(value)}; got {value!r}")
    out = pd.DataFrame(x, columns=list(variables))
    out["label"] = frame["task_id"].astype(str).to_numpy()
    return out
