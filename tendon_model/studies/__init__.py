"""Optimisation studies: pymoo and scipy optimisers on the tendon model, run from TOML files.

- :mod:`tendon_model.specs.study`: study files (TOML), validation, seeds and tasks;
- :mod:`.problems`: the pymoo problems and the evaluation counter;
- :mod:`.task`: one task's run (the method dispatch), on single-threaded BLAS;
- :mod:`.pymoo_methods` and :mod:`.scipy_methods`: the optimisers;
- :mod:`.records`: what a task records (its result, its generation rows);
- :mod:`.parts`: part files and the assembled ``runs`` / ``generations`` / ``pareto`` tables;
- :mod:`.runner`: parallel, resumable execution (joblib loky or dask), :mod:`.cluster` the Dask connection;
- :mod:`.bounds`: what the active bounds of an optimum cost; :mod:`.sample`: small synthetic stored results.

The study layer knows nothing of plotting.
"""

from ..specs.study import ALGORITHMS, Study, StudyError, Task, load_study, parse_study
from .runner import StudySummary, run_study

__all__ = ["ALGORITHMS", "Study", "StudyError", "StudySummary", "Task", "load_study", "parse_study", "run_study"]
