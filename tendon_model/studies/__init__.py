"""Optimisation studies: pymoo and scipy optimisers on the tendon model, run from TOML files.

- :mod:`.config`: study files (TOML), validation, seeds and tasks;
- :mod:`.problems`: the pymoo problems and the evaluation counter;
- :mod:`.algorithms`: the optimisers and one task's run;
- :mod:`.storage`: part files and the assembled ``runs`` / ``generations`` / ``pareto`` tables;
- :mod:`.runner`: parallel, resumable execution (joblib loky or dask);
- :mod:`.compare`: the comparison across algorithms (``results/compare.{md,parquet}``);
- :mod:`.commands`: ``tendon study`` and ``tendon compare``.

The study layer knows nothing of plotting.
"""

from ..specs.study import ALGORITHMS, Study, StudyError, Task, load_study, parse_study
from .runner import StudySummary, run_study

__all__ = ["ALGORITHMS", "Study", "StudyError", "StudySummary", "Task", "load_study", "parse_study", "run_study"]
