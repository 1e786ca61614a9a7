"""How the figures name designs and joint configurations (text only: no matplotlib here, the CLI imports it cheaply)."""

from __future__ import annotations

import numpy as np

from ..model.gripper import Gripper

__all__ = ["configuration_text", "design_title"]


def design_title(name: str) -> str:
    """How a figure names one of the gripper's designs: ``"initial design"`` or the design's name."""
    return "initial design" if name == "initial" else name


def configuration_text(gripper: Gripper, q=None, joints=None) -> str:
    """Joint angles as text with the gripper's joint names, in degrees:
    ``"(joint1, joint2) = (45, 45) deg"``.

    ``q`` (rad, one per joint) defaults to the design configuration; ``joints`` (indices)
    restricts the text to some joints (``"joint3 = 45 deg"`` for one).
    """
    q = np.asarray(gripper.design_q if q is None else q, dtype=float)
    joints = range(gripper.n_joints) if joints is None else list(joints)
    names = [gripper.joint_names[k] for k in joints]
    values = [f"{np.degrees(q[k]) + 0.0:.1f}".removesuffix(".0") for k in joints]
    if len(names) == 1:
        return f"{names[0]} = {values[0]} deg"
    return f"({', '.join(names)}) = ({', '.join(values)}) deg"
