"""The tangent points the drawings use (Evaluation.arrival / departure) are built on the compiled
kernel's touched set, the engine of the numbers, and agree with the numpy oracle's taut path."""

import numpy as np
import pytest

import tendon_model as tm
from tendon_model.model import evaluation
from tendon_model.model.geometry import taut_route

TOL_MM = 1e-12
"""Kernel and numpy oracle: the same tangent construction, equal to rounding."""


def _random_designs(g, count, seed):
    rng = np.random.default_rng(seed)
    lo = np.array([v.lower for v in g.variables])
    hi = np.array([v.upper for v in g.variables])
    return lo + (hi - lo) * rng.random((count, g.n_variables))


def test_the_points_do_not_run_a_second_path_search(monkeypatch):
    def second_engine(*args, **kwargs):
        raise AssertionError("the points must come from the kernel's touched set")

    monkeypatch.setattr(evaluation, "taut_route", second_engine, raising=False)
    g = tm.paper_gripper()  # taut wrapping
    x = g.design("paper-optimum")
    ev = tm.evaluate(g, x, np.zeros(g.n_joints))  # the optimum leaves P1 near theta1 = 0
    assert not ev.touched.all()
    assert np.isnan(ev.arrival[~ev.touched]).all()
    assert np.isfinite(ev.arrival[ev.touched]).all()


@pytest.mark.parametrize("name", ["paper", "three-phalanx"])
def test_taut_points_equal_the_numpy_oracle_path(name):
    g = tm.paper_gripper(name)
    x = _random_designs(g, 300, seed=3)
    q = tm.stroke_grid(g, 3).reshape(-1, g.n_joints)
    ev = tm.evaluate(g, x[:, None, :], q)
    shape = ev.fte.shape
    (cx, cy), k, touched, (nx, ny), nxt, _, converged = taut_route(g, x[:, None, :], q, shape)
    same = converged & ev.valid & np.all(touched == ev.touched, axis=-1)
    assert same.mean() > 0.99  # the kernel and the oracle find the same path (tests/test_taut.py)
    arrival = np.stack([cx - k * nx, cy - k * ny], axis=-1)
    nx_out, ny_out = np.take_along_axis(nx, nxt, axis=-1), np.take_along_axis(ny, nxt, axis=-1)
    departure = np.stack([cx - k * nx_out, cy - k * ny_out], axis=-1)
    on = ev.touched[same]
    np.testing.assert_allclose(ev.arrival[same][on], arrival[same][on], rtol=0, atol=TOL_MM)
    last = np.arange(len(g.route.elements)) == len(g.route.elements) - 1
    out = on & ~last
    np.testing.assert_allclose(ev.departure[same][out], departure[same][out], rtol=0, atol=TOL_MM)
    assert np.isnan(ev.arrival[same][~on]).all() and np.isnan(ev.departure[same][~out]).all()
