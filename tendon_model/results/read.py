"""What plotting reads stored results with: the one seam between plotting and the study layer.

Plotting reads stored results only, with the study layer's own readers and checks (those
``tendon compare`` uses), and rebuilds the gripper from the files themselves: every results
file carries ``tendon.gripper`` (JSON of :meth:`tendon_model.Gripper.to_dict`) and
``tendon.gripper_sha256`` in its parquet metadata. Every name plotting needs from the study
layer is imported here and nowhere else.
"""

from __future__ import annotations

from ..reports.compare import first_hits, stored_targets
from ..specs.algorithms import LOCAL_ALGORITHMS
from ..studies.parts import (
    ResultsError,
    check_one_version,
    common_gripper,
    default_studies,
    gripper_metadata,
    read_metadata,
    read_results_table,
    result_columns,
    stored_gripper,
)

__all__ = [
    "KEY_COLUMNS",
    "LOCAL_ALGORITHMS",
    "ResultsError",
    "check_one_version",
    "common_gripper",
    "default_studies",
    "first_hits",
    "gripper_metadata",
    "read_metadata",
    "read_results_table",
    "result_columns",
    "stored_gripper",
    "stored_targets",
]

KEY_COLUMNS = ["study", "task_id", "algorithm", "seed"]
"""The columns that identify a run in every results table."""
