"""Where things live: every path the tool reads or writes by default, in one place."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["PROJECT_ROOT", "RESULTS_DIR", "STUDIES_DIR", "FIGURES_DIR", "results_dir"]

PROJECT_ROOT = Path(__file__).resolve().parent.parent
STUDIES_DIR = PROJECT_ROOT / "studies"
RESULTS_DIR = Path(os.environ.get("TENDON_RESULTS", PROJECT_ROOT / "results"))
FIGURES_DIR = RESULTS_DIR / "figures"


def results_dir(override: str | os.PathLike | None = None) -> Path:
    """The results folder: ``override`` if given, else ``$TENDON_RESULTS``, else ``./results``."""
    return Path(override) if override is not None else RESULTS_DIR
