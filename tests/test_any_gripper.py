"""The model on random valid grippers (1 to 3 joints, pins and pulleys, any senses): checks that
do not depend on the paper's finger ("Checks of correctness").

* the tangent points lie on their circles and each segment is tangent to both, with the circle
  on the side its wrap sense says (geometry.py docstring);
* the wraps recomputed from those points by Eq. 8, and the FTE recomputed from those wraps by
  Eqs. 9-11, agree with the model's; so does the plain-Python oracle of conftest.py;
* a gripper written to TOML and read back gives identical results;
* a rigid motion of the base changes no wrap;
* a pulley radius moved through a design variable changes that pulley's alpha as Eq. 10 says.

The oracle comparisons use the paper's wrapping (every element wrapped: the oracle's convention);
the geometric checks run under both wrappings (tests/test_taut.py checks the default, taut
wrapping, against a brute-force search).

Tolerances: coordinates are O(100) mm, so double-precision rounding in two independent
constructions differs by O(1e-13) mm; 1e-9 (mm, rad) leaves a wide margin and is still far below
any modelling effect. FTEs are products of O(10) factors: relative 1e-9.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from random_grippers import designs_and_q, gripper_dicts

from tendon_model import Gripper, evaluate, read_gripper, stroke_grid, write_gripper
from tendon_model.model.geometry import rotate
from tendon_model.model.gripper_schema import WRAPPINGS

FAST = settings(max_examples=60, deadline=None)
ATOL = 1e-9
TWO_PI = 2 * math.pi


def angular_gap(a, b):
    d = np.mod(np.asarray(a) - np.asarray(b), TWO_PI)
    return np.minimum(d, TWO_PI - d)


@st.composite
def case(draw, n_joints=None, radius_variable=None, wrapping="paper"):
    """A random gripper in ``wrapping`` (None: either), designs and configurations."""
    data = draw(gripper_dicts(n_joints=n_joints, radius_variable=radius_variable))
    data["wrapping"] = draw(st.sampled_from(WRAPPINGS)) if wrapping is None else wrapping
    g = Gripper.from_dict(data, "random")
    designs, q = draw(designs_and_q(g))
    return g, designs, q


@pytest.mark.slow  # a check of the test strategy itself (about 35 s): make test-all
def test_the_strategy_covers_what_it_claims():
    """A fixed sample of the strategy: 1, 2 and 3 joints, pins of radius 0, both senses, shared radii."""
    from hypothesis import find

    for n in (1, 2, 3):
        g = Gripper.from_dict(find(gripper_dicts(n_joints=n), lambda d: True))
        assert g.n_joints == n and g.route.elements[-1].kind == "pin"
    assert find(gripper_dicts(), lambda d: any(e["kind"] == "pin" and e["radius"] == 0 for e in d["route"]["elements"]))
    shared = find(gripper_dicts(n_joints=3, radius_variable=True), lambda d: len(d["variables"][-1]["targets"]) == 2)
    assert shared["variables"][-1]["name"] == "pulley_radius"
    assert find(gripper_dicts(), lambda d: {e["sense"] for e in d["route"]["elements"]} == {"ccw", "cw"})


@FAST
@given(case(wrapping=None))
def test_tangent_points_on_their_circles_and_segments_tangent(c):
    g, designs, q = c
    r = evaluate(g, designs, q)
    assume(r.valid.all())  # valid by construction under the paper's wrapping (random_grippers docstring)
    radii = np.array([[g.with_design(d).value(f"{e.name}.radius") for e in g.route.elements] for d in designs])
    senses = g.route.senses
    centres, arrival, departure = r.centres, r.arrival, r.departure
    for row in range(len(designs)):
        on = np.flatnonzero(r.touched[row])
        assert on[0] == 0 and on[-1] == len(g.route.elements) - 1  # the ends are always touched
        assert np.isnan(arrival[row, ~r.touched[row]]).all()  # an untouched element has no points
        # the entry point and every tangent point lie on their circle
        np.testing.assert_allclose(
            np.linalg.norm(arrival[row, on] - centres[row, on], axis=-1), radii[row, on], atol=ATOL
        )
        dep = on[:-1]
        np.testing.assert_allclose(
            np.linalg.norm(departure[row, dep] - centres[row, dep], axis=-1), radii[row, dep], atol=ATOL
        )
        for i, j in zip(on[:-1], on[1:], strict=True):  # each segment joins consecutive touched elements
            u = arrival[row, j] - departure[row, i]
            length = np.linalg.norm(u)
            # a tendon segment between two circles has a length (touching circles aside, not drawn here)
            assert length > 1e-6
            u = u / length
            for t, k in ((departure[row, i], i), (arrival[row, j], j)):
                radius = t - centres[row, k]
                # perpendicular to the radius at the point: tangent to the circle
                assert abs(np.sum(u * radius)) < ATOL
                # circle on the tendon's left for CCW, right for CW: cross(u, c - t) = sense * r
                cross = u[0] * -radius[1] - u[1] * -radius[0]
                assert cross == pytest.approx(senses[k] * radii[row, k], abs=ATOL)


@FAST
@given(case())
def test_wraps_and_fte_recomputed_from_the_points(paper_reference, c):
    """Eq. 8 on the model's own tangent points, then Eqs. 9-11 on those wraps."""
    g, designs, q = c
    r = evaluate(g, designs, q)
    for k, design in enumerate(designs):
        radii = [g.with_design(design).value(f"{e.name}.radius") for e in g.route.elements]
        wraps = paper_reference.route_wraps(g, r.centres[k], radii, r.arrival[k], r.departure[k])
        assert np.max(angular_gap(r.wrap[k], wraps)) < ATOL
        assert r.wrap[k, -1] == 0.0  # the attachment (route.py)
        values = paper_reference.parameter_values(g, design)
        assert r.fte[k] == pytest.approx(paper_reference.efficiency(g, list(r.wrap[k]), values), rel=ATOL)


@FAST
@given(case())
def test_model_matches_the_plain_python_oracle(paper_reference, c):
    g, designs, q = c
    r = evaluate(g, designs, q)
    for k in range(len(designs)):
        ref = paper_reference.evaluate(g, designs[k], q[k])
        assert ref.valid
        assert r.fte[k] == pytest.approx(ref.fte, rel=ATOL)
        assert np.max(angular_gap(r.wrap[k], ref.wrap)) < ATOL
        np.testing.assert_allclose(r.contact[k], ref.contact, rtol=0, atol=ATOL)
        np.testing.assert_allclose(r.centres[k], ref.centres, rtol=0, atol=ATOL)
        np.testing.assert_allclose(r.arrival[k], ref.arrival, rtol=0, atol=ATOL)
        np.testing.assert_allclose(r.departure[k, :-1], ref.departure[:-1], rtol=0, atol=ATOL)


@settings(max_examples=25, deadline=None)
@given(case(wrapping=None))
def test_toml_round_trip_gives_identical_results(tmp_path_factory, c):
    g, designs, q = c
    path = tmp_path_factory.mktemp("round-trip") / "gripper.toml"
    write_gripper(g, path)
    back = read_gripper(path)
    assert back == g and back.sha256 == g.sha256
    a, b = evaluate(g, designs, q), evaluate(back, designs, q)
    for name in ("fte", "wrap", "contact", "touched", "arrival", "departure"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)  # bit for bit


def moved(g: Gripper, phi: float, dx: float, dy: float) -> tuple[Gripper, float]:
    """The gripper with its base turned by ``phi`` and shifted by (dx, dy): every base-frame
    element and every joint mounted on the base moves with it, the entry direction turns by phi.
    A joint has no angle offset, so the joints on the base turn by phi through q (returned: the
    change of q for such a joint of sense s is s * phi)."""
    base = g.base_frame

    def move(x, y):
        (nx, ny) = rotate(phi, np.array([x, y]))
        return float(nx + dx), float(ny + dy)

    values = {}
    for e in g.route.elements:
        if e.frame == base:
            values[f"{e.name}.x"], values[f"{e.name}.y"] = move(e.x, e.y)
    for j in g.joints:
        if j.parent == base:
            values[f"{j.name}.x"], values[f"{j.name}.y"] = move(j.x, j.y)
    # base-frame pins moved by design variables are moved through the variables' values instead
    out = g.with_values(values)
    route = out.route.__class__(out.route.elements, entry_angle=g.route.entry_angle + phi)
    return out.replace(route=route), phi


def moved_designs(g: Gripper, designs: np.ndarray, phi: float, dx: float, dy: float) -> np.ndarray:
    """Designs whose base-frame coordinates are moved like the base (x and y variables of base pins)."""
    out = designs.copy()
    base = g.base_frame
    index = {t: i for i, v in enumerate(g.variables) for t in v.targets}
    for e in g.route.elements:
        ix, iy = index.get(f"{e.name}.x"), index.get(f"{e.name}.y")
        if e.frame == base and ix is not None and iy is not None:
            p = rotate(phi, np.stack([designs[:, ix], designs[:, iy]], axis=-1))
            out[:, ix], out[:, iy] = p[:, 0] + dx, p[:, 1] + dy
    return out


@FAST
@given(case(wrapping=None), st.floats(-math.pi, math.pi), st.floats(-100.0, 100.0), st.floats(-100.0, 100.0))
def test_rigid_motion_of_the_base_changes_no_wrap(c, phi, dx, dy):
    g, designs, q = c
    base_joints = np.array([j.parent == g.base_frame for j in g.joints])
    senses = np.array([j.sense for j in g.joints])
    g2, _ = moved(g, phi, dx, dy)
    q2 = q + np.where(base_joints, senses * phi, 0.0)
    d2 = moved_designs(g, designs, phi, dx, dy)
    a, b = evaluate(g, designs, q), evaluate(g2, d2, q2)
    assume(a.valid.all())  # under taut wrapping a route may have no fixed point (test_taut.py)
    assert b.valid.all()
    np.testing.assert_array_equal(a.touched, b.touched)
    assert np.max(angular_gap(a.wrap, b.wrap)) < ATOL
    np.testing.assert_allclose(a.contact, b.contact, rtol=0, atol=ATOL)
    np.testing.assert_allclose(a.fte, b.fte, rtol=ATOL, atol=0)
    # and the whole path moved rigidly
    np.testing.assert_allclose(b.arrival, rotate(phi, a.arrival) + [dx, dy], rtol=0, atol=ATOL)


@FAST
@given(case(radius_variable=True), st.data())
def test_a_radius_through_a_design_variable_changes_alpha_as_eq10_says(paper_reference, c, data):
    g, designs, q = c
    var = g.variable_names.index("pulley_radius")
    targets = g.variables[var].targets
    radius = designs[0, var]
    # the same radius fixed in the route, the variable gone: the same efficiency (Eq. 10 with r_P)
    fixed = g.with_values(dict.fromkeys(targets, radius)).replace(
        variables=tuple(v for v in g.variables if v.name != "pulley_radius")
    )
    a = evaluate(g, designs[0], q[0])
    b = evaluate(fixed, np.delete(designs[0], var), q[0])
    assert float(a.fte) == pytest.approx(float(b.fte), rel=1e-12)
    np.testing.assert_allclose(a.wrap, b.wrap, rtol=0, atol=1e-12)
    for path in targets:
        name = path.partition(".")[0]
        e = fixed.route.element(name)
        # alpha = r_P / (r_j mu_b), under Eq. 10, from the design's radius
        assert e.alpha == pytest.approx(radius / (e.journal_radius * e.mu_bushing), rel=1e-15)
        assert g.with_design(designs[0]).route.element(name).alpha == e.alpha
    # a different radius changes the efficiency by exactly the oracle's Eq. 10-11 factor change
    other = designs[0].copy()
    other[var] = data.draw(st.floats(g.variables[var].lower, g.variables[var].upper))
    ref = paper_reference.evaluate(g, other, q[0])
    assert float(evaluate(g, other, q[0]).fte) == pytest.approx(ref.fte, rel=ATOL)
    for path in targets:
        assert paper_reference.alpha(ref.values, path.partition(".")[0]) == pytest.approx(
            other[var]
            / (
                g.route.element(path.partition(".")[0]).journal_radius
                * g.route.element(path.partition(".")[0]).mu_bushing
            ),
            rel=1e-15,
        )


@settings(max_examples=20, deadline=None)
@given(case(n_joints=3))
def test_three_joints_over_a_whole_stroke_grid(paper_reference, c):
    """Broadcasting a design over a 3-joint stroke grid gives each configuration's own numbers."""
    g, designs, _ = c
    q = stroke_grid(g, 3)
    r = evaluate(g, designs[0], q)
    assert r.fte.shape == (3, 3, 3) and r.wrap.shape == (3, 3, 3, len(g.route.elements))
    for index in [(0, 0, 0), (2, 1, 0), (1, 2, 2)]:
        ref = paper_reference.evaluate(g, designs[0], q[index])
        assert r.fte[index] == pytest.approx(ref.fte, rel=ATOL)
        np.testing.assert_allclose(r.contact[index], ref.contact, rtol=0, atol=ATOL)
