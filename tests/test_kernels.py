"""The compiled kernel (tendon_model/model/kernels.py) against the numpy path it replaced.

``evaluate`` and ``design_objectives`` run the numba kernel for every call; the numpy path
(``evaluate_numpy``, ``design_objectives_numpy``) is kept as the independent check: the same
equations as array operations. They must agree within 1e-12, with NaN in the same
places (designs with no tendon path), on every shipped gripper and on random grippers.
No timing here: the speed is measured by ``make bench``.
"""

from __future__ import annotations

import gc

import numpy as np
import pytest
from hypothesis import given, settings
from numpy_engine import design_objectives_numpy, evaluate_numpy
from random_grippers import cases

from tendon_model import Gripper, design_objectives, evaluate, paper_gripper, stroke_grid
from tendon_model.model.plan import _PLANS, gripper_plan, kernels
from tendon_model.specs.grippers import preset_names

TOLERANCE = 1e-12
"""The kernels' target: "results must agree with the existing numpy path within 1e-12 (abs)"."""

PRESETS = preset_names()


def assert_same(got, expected, what, rtol=0.0):
    got, expected = np.asarray(got, dtype=float), np.asarray(expected, dtype=float)
    assert got.shape == expected.shape, what
    np.testing.assert_array_equal(np.isnan(got), np.isnan(expected), err_msg=f"{what}: NaN placement")
    np.testing.assert_allclose(got, expected, rtol=rtol, atol=TOLERANCE, equal_nan=True, err_msg=what)


def assert_evaluations_agree(g, designs, q):
    a, b = evaluate(g, designs, q), evaluate_numpy(g, np.asarray(designs, dtype=float), np.asarray(q, dtype=float))
    np.testing.assert_array_equal(a.valid, b.valid)
    for field in ("fte", "wrap", "contact"):
        assert_same(getattr(a, field), getattr(b, field), field)
    assert (a.names, a.pulley_names) == (b.names, b.pulley_names)
    return a


def assert_objectives_agree(g, designs, q=None):
    a, b = design_objectives(g, designs, q), design_objectives_numpy(g, designs, q)
    np.testing.assert_array_equal(a.valid, b.valid)
    for field in ("fte", "stroke_contact", "contact_margin"):
        assert_same(getattr(a, field), getattr(b, field), field)
    # the cost reaches ~1e223 where the soft term is continued linearly: relative 1e-12 there
    assert_same(a.cost, b.cost, "cost", rtol=TOLERANCE)
    return a


def wide_designs(g, n, seed):
    """Designs over twice the bounds' span, so that some have no tendon path."""
    rng = np.random.default_rng(seed)
    span = g.upper - g.lower
    return rng.uniform(g.lower - span / 2, g.upper + span / 2, size=(n, g.n_variables))


@pytest.mark.parametrize("preset", PRESETS)
def test_evaluate_equals_the_numpy_path_on_every_shipped_gripper(preset):
    g = paper_gripper(preset)
    designs = wide_designs(g, 400, 10)
    ev = assert_evaluations_agree(g, designs[:, None, :], stroke_grid(g, 4).reshape(-1, g.n_joints))
    # both kinds of design are covered: with and without a tendon path somewhere
    assert 0 < (~ev.valid).sum() < ev.valid.size


@pytest.mark.parametrize("preset", PRESETS)
def test_design_objectives_equal_the_numpy_path_on_every_shipped_gripper(preset):
    g = paper_gripper(preset)
    o = assert_objectives_agree(g, wide_designs(g, 2000, 11))
    assert 0 < (~o.valid).sum() < o.valid.size
    # another design configuration, broadcast against the designs
    q = np.linspace(g.q_lower, g.q_upper, 3)
    assert_objectives_agree(g, wide_designs(g, 30, 12)[:, None, :], q)


def test_invalid_designs_are_nan_in_both_paths():
    g = paper_gripper("paper")
    x = np.array(g.initial_design)
    rp1 = g.variable_names.index("x_RP1")
    for value in (0.0, 2.0, -3.0):  # RP1 onto P1's centre, inside P1
        x[rp1], x[rp1 + 1] = value, 0.0
        ev = assert_evaluations_agree(g, x, g.design_q)
        assert not ev.valid and np.isnan(ev.fte) and np.isnan(ev.wrap).all() and np.isnan(ev.contact).all()
        o = assert_objectives_agree(g, x)
        assert not o.valid and o.contact_margin == -np.inf


def test_zero_wraps_round_to_zero_in_both_paths():
    # a route that runs straight through a point pin: its wrap is 0 or rounds to 2 pi -> 0
    g = paper_gripper("paper")
    x = np.array(g.initial_design)
    ev = assert_evaluations_agree(g, np.stack([x, x]), np.stack([g.design_q, np.zeros(2)]))
    assert np.all((ev.wrap >= 0) & (ev.wrap < 2 * np.pi))
    assert np.all(ev.wrap[..., -1] == 0)  # the attachment


@pytest.mark.parametrize(
    ("design_shape", "q_shape"), [((), ()), ((5,), ()), ((), (5,)), ((5,), (5,)), ((2, 1), (3,)), ((1, 3), (2, 1))]
)
def test_every_broadcast_equals_the_numpy_path(design_shape, q_shape):
    g = paper_gripper("three-phalanx")
    rng = np.random.default_rng(13)
    designs = rng.uniform(g.lower, g.upper, size=design_shape + (g.n_variables,))
    q = rng.uniform(g.q_lower, g.q_upper, size=q_shape + (g.n_joints,))
    ev = assert_evaluations_agree(g, designs, q)
    assert ev.fte.shape == np.broadcast_shapes(design_shape, q_shape)
    assert_objectives_agree(g, designs, q)


def test_a_result_does_not_depend_on_its_batch():
    # the optimisation studies check bit-exact determinism across jobs and resumes
    g = paper_gripper("paper-radii")
    designs = wide_designs(g, 64, 14)
    batch, alone = design_objectives(g, designs), [design_objectives(g, d) for d in designs]
    for field in ("fte", "stroke_contact", "contact_margin", "cost", "valid"):
        np.testing.assert_array_equal(getattr(batch, field), np.stack([getattr(o, field) for o in alone]))
    q = stroke_grid(g, 3).reshape(-1, g.n_joints)
    ev = evaluate(g, designs[:, None, :], q)
    np.testing.assert_array_equal(ev.fte[5], evaluate(g, designs[5], q).fte)
    np.testing.assert_array_equal(ev.wrap[7, 2], evaluate(g, designs[7], q[2]).wrap)


def test_one_compiled_signature_whatever_the_input():
    # every call reaches the kernel with the same types, so it compiles (or loads) once
    g = paper_gripper("paper")
    designs = wide_designs(g, 20, 15)
    inputs = [g.initial_design, designs.tolist(), designs[:, ::-1][:, ::-1], np.asfortranarray(designs), designs[3]]
    for d in inputs:
        evaluate(g, d, g.design_q)
        design_objectives(g, d)
        design_objectives(g, d, np.array(g.design_q))
    evaluate(g, designs[:, None, :].astype(np.float32), stroke_grid(g, 3).reshape(-1, g.n_joints))
    assert len(kernels().model_kernel.signatures) == 1
    assert len(kernels().first_bad_design.signatures) <= 1


def test_the_plan_is_built_once_per_gripper_and_dropped_with_it():
    g = Gripper.from_dict(paper_gripper("paper").to_dict())
    plan = gripper_plan(g)
    assert gripper_plan(g) is plan
    key = id(g)
    assert _PLANS[key] is plan
    twin = Gripper.from_dict(g.to_dict())  # an equal gripper: its own plan, the same numbers
    np.testing.assert_array_equal(gripper_plan(twin).floats, plan.floats)
    del g, plan
    gc.collect()
    assert key not in _PLANS or _PLANS[key].gripper() is not None


def test_bad_designs_keep_their_messages():
    g = paper_gripper("paper-radii")
    x = np.array(g.initial_design)
    x[g.variable_names.index("r_P1")] = -1.0
    with pytest.raises(ValueError, match="must be >"):
        evaluate(g, x, g.design_q)
    with pytest.raises(ValueError, match="must be >"):
        design_objectives(g, x)
    with pytest.raises(ValueError, match="must broadcast together"):
        design_objectives(g, np.stack([g.initial_design] * 2), np.zeros((3, g.n_joints)))


FAST = settings(max_examples=60, deadline=None)


@FAST
@given(cases())
def test_random_grippers_equal_the_numpy_path(c):
    g, designs, q = c
    assert_evaluations_agree(g, designs, q)
    assert_evaluations_agree(g, designs[:, None, :], q)
    assert_objectives_agree(g, designs)
    assert_objectives_agree(g, designs, q)
