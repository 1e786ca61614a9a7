"""The docstring examples of the model's public functions run and give what they show."""

import doctest
import importlib

import pytest

MODULES = [
    "tendon_model.model.evaluation",
    "tendon_model.model.cost",
    "tendon_model.model.gripper",
    "tendon_model.specs.grippers",
    "tendon_model.model.route",
    "tendon_model.model.stroke",
    "tendon_model.model.mechanics",
    "tendon_model.model.mechanics_stroke",
]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
    assert result.attempted > 0  # every listed module has examples


def test_the_examples_are_where_the_issue_asks():
    """evaluate, Gripper, paper_gripper and design_objectives each show an example."""
    from tendon_model import Gripper, design_objectives, evaluate, paper_gripper

    for obj in (evaluate, Gripper, paper_gripper, design_objectives):
        assert ">>> " in (obj.__doc__ or ""), obj.__name__
