"""Static friction model of a tendon-driven finger and tendon-routing optimisation.

The model layer (frames, tangents, route, friction, evaluation, cost, calibration)
is pure numpy; the study layer (:mod:`tendon_model.studies`) wraps it for pymoo
and scipy; :mod:`tendon_model.plotting` draws stored results.
"""

from .calibration import Calibration, calibrate
from .cost import INVALID_COST, DesignObjectives, design_objectives, paper_cost, soft_constraint
from .evaluation import Evaluation, contact_distance, evaluate, wrap_angle
from .friction import pin_efficiency, pulley_efficiency
from .gripper import PRESETS, STROKE, VARIABLES, Gripper, paper_gripper
from .route import CCW, CW, Element, Route
from .tangents import tangent_points

__version__ = "0.1.0"

__all__ = [
    "CCW",
    "CW",
    "INVALID_COST",
    "PRESETS",
    "STROKE",
    "VARIABLES",
    "Calibration",
    "DesignObjectives",
    "Element",
    "Evaluation",
    "Gripper",
    "Route",
    "calibrate",
    "contact_distance",
    "design_objectives",
    "evaluate",
    "paper_cost",
    "paper_gripper",
    "pin_efficiency",
    "pulley_efficiency",
    "soft_constraint",
    "tangent_points",
    "wrap_angle",
    "__version__",
]
