"""Which grippers are the paper's: the shipped presets ``paper``, ``p1-on-axis`` and ``paper-radii``, by sha256.

The reports keep the paper's own sections (its FTE targets, the reproduction of its numbers)
for results of these grippers only; any other finger, a copy of the paper's with one key
changed included, gets sections derived from its own results.
"""

from __future__ import annotations

from functools import lru_cache

from ..specs.grippers import paper_gripper

__all__ = ["PAPER_PRESETS", "is_paper_gripper"]

PAPER_PRESETS = ("paper", "p1-on-axis", "paper-radii")
"""The shipped gripper files that model the paper's finger (``tendon_model/data/grippers/``)."""


@lru_cache(maxsize=1)
def _paper_hashes() -> frozenset[str]:
    return frozenset(paper_gripper(name).sha256 for name in PAPER_PRESETS)


def is_paper_gripper(gripper) -> bool:
    """Whether ``gripper`` (a :class:`~tendon_model.Gripper`, or its sha256 as hex) is one of
    :data:`PAPER_PRESETS` exactly, as shipped (geometry, design space, design configuration).

    >>> from tendon_model import paper_gripper
    >>> is_paper_gripper(paper_gripper()), is_paper_gripper(paper_gripper("three-phalanx"))
    (True, False)
    """
    sha = gripper if isinstance(gripper, str) else gripper.sha256
    return sha in _paper_hashes()
