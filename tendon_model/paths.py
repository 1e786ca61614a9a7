"""Where things live: every path the tool reads or writes by default, in one place."""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

__all__ = [
    "PROJECT_ROOT",
    "RESULTS_DIR",
    "RESULTS_MARKER",
    "STUDIES_DIR",
    "FIGURES_DIR",
    "GRIPPERS",
    "GRIPPERS_DIR",
    "ensure_results_dir",
    "results_dir",
]

PROJECT_ROOT = Path(__file__).resolve().parent.parent
STUDIES_DIR = PROJECT_ROOT / "studies"
GRIPPERS = files(__package__) / "data" / "grippers" if __package__ else Path(__file__).parent / "data" / "grippers"
"""The shipped gripper files (package data, ``tendon_model/data/grippers/*.toml``), as an
:mod:`importlib.resources` traversable: found wherever the package is installed. (Without a
package, this file run alone by ``make clean``: the folder beside it.)"""
GRIPPERS_DIR = Path(str(GRIPPERS))
"""The folder of the shipped gripper files (:data:`GRIPPERS` as a path, for messages and commands)."""
RESULTS_DIR = Path(os.environ.get("TENDON_RESULTS", PROJECT_ROOT / "results"))
FIGURES_DIR = RESULTS_DIR / "figures"
RESULTS_MARKER = ".tendon-results"
"""File that marks a folder as one the tool created for its results: ``make clean`` cleans only such folders
(and the checkout's own ``results/``); see :mod:`tendon_model.cli.clean`."""

_MARKER_TEXT = """\
This folder was created by tendon-model for its results (tendon_model.paths.ensure_results_dir).
`make clean RESULTS=<this folder>` (or `tendon clean --results <this folder>`) deletes what the tool
generated here (study folders, reproduction.*, compare.*, figures/, report.md) and keeps other files.
"""


def results_dir(override: str | os.PathLike | None = None) -> Path:
    """The results folder: ``override`` if given, else ``$TENDON_RESULTS``, else ``./results``."""
    return Path(override) if override is not None else RESULTS_DIR


def ensure_results_dir(path: str | os.PathLike) -> Path:
    """Create the results folder ``path`` if needed, and return it as a Path.

    A folder this creates, or finds empty, gets the marker file :data:`RESULTS_MARKER`, which is how
    ``make clean`` knows the tool owns it. A folder that already holds other files is used as it is and
    not marked: the tool never claims a folder it did not make. Call it where a command first writes
    into the results folder (``tendon reproduce``, ``study run``, ``report``); this module imports only
    the standard library, so ``make clean`` can use it without the venv.
    """
    path = Path(path)
    fresh = not path.exists() or (path.is_dir() and not any(path.iterdir()))
    path.mkdir(parents=True, exist_ok=True)
    if fresh:
        (path / RESULTS_MARKER).write_text(_MARKER_TEXT, encoding="utf-8")
    return path
