"""Mechanics of the route: length, moment arms, tensions, torques, element loads.

Independent checks, each with its source next to its tolerance:

* the compiled kernel against its numpy oracle (``mechanics_numpy``), within 1e-12 (the kernels'
  rule for kernels), NaN in the same places, on every shipped gripper and random grippers;
* virtual work: with no friction the torques are ``-T dL/dq_j``, by central finite differences
  of the length, within 1e-6 relative;
* with friction, each torque lies between the frictionless torque times the FTE up to that joint
  and the frictionless torque, and on a route that never returns to a link nearer the
  base it equals the frictionless torque times the tension reaching the first element beyond the
  joint (a cut through the tendon there: the only external force on the links beyond);
* in contact with a pulley centred on a joint's axis, that joint's moment arm is the pulley's
  radius (the paper's argument for the contact constraint), and it is not once contact is lost;
* a pulley's bushing moment balances ``mu_b r_j |F|`` (the moment balance behind Eq. 11);
* the length against the tangent points of ``evaluate`` (a different code path);
* releasing inverts every factor: the tip tension is ``1 / FTE``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from numpy_engine import mechanics_numpy
from random_grippers import cases

import tendon_model as tm
from tendon_model import Gripper, evaluate, mechanics, paper_gripper, stroke_grid
from tendon_model.specs.grippers import preset_names

KERNEL_TOLERANCE = 1e-12
"""A numba kernel and its numpy oracle agree within 1e-12 (abs)."""
VIRTUAL_WORK_RTOL = 1e-6
"""Frictionless torques equal -T dL/dq (finite differences) within 1e-6 relative."""
STEP = 1e-5
"""Central-difference step (rad): truncation ~ L''' h^2 / 6 ~ 1e-9 mm, rounding ~ 1e-16 L / h ~ 1e-9 mm."""
NO_FRICTION_BUSHING = 1e-12
"""A bushing's mu cannot be 0 (Eq. 11 needs alpha > 1, the model refuses it): 1e-12 makes each
pulley's factor 1 - O(1e-11), far below the 1e-6 of the virtual-work check."""
FIELDS = ("length", "moment_arm", "torque", "tension", "load", "moment")


def frictionless(g: Gripper) -> Gripper:
    values = {}
    for e in g.route.elements:
        if e.kind == "pin":
            values[f"{e.name}.mu"] = 0.0
        else:
            values[f"{e.name}.mu_bushing"] = NO_FRICTION_BUSHING
    return g.with_values(values)


def assert_agree(g, designs, q, release=False):
    a = mechanics(g, designs, q, release)
    b = mechanics_numpy(g, np.asarray(designs, float), np.asarray(q, float), release)
    np.testing.assert_array_equal(a.valid, b.valid)
    np.testing.assert_array_equal(a.touched, b.touched)
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape, f
        np.testing.assert_array_equal(np.isnan(x), np.isnan(y), err_msg=f"{f}: NaN placement")
        np.testing.assert_allclose(x, y, rtol=0, atol=KERNEL_TOLERANCE, equal_nan=True, err_msg=f)
    return a


def wide_designs(g, n, seed):
    rng = np.random.default_rng(seed)
    span = g.upper - g.lower
    return rng.uniform(g.lower - span / 2, g.upper + span / 2, size=(n, g.n_variables))


@pytest.mark.parametrize("preset", preset_names())
@pytest.mark.parametrize("wrapping", ["taut", "paper"])
def test_kernel_equals_the_numpy_oracle_on_every_shipped_gripper(preset, wrapping):
    g = paper_gripper(preset).replace(wrapping=wrapping)
    q = stroke_grid(g, 4).reshape(-1, g.n_joints)
    for release in (False, True):
        m = assert_agree(g, wide_designs(g, 150, 21)[:, None, :], q, release)
    assert 0 < (~m.valid).sum() < m.valid.size  # with and without a tendon path


def test_shapes_broadcast_like_evaluate():
    g = paper_gripper("three-phalanx")
    rng = np.random.default_rng(3)
    designs = rng.uniform(g.lower, g.upper, size=(2, 1, g.n_variables))
    q = rng.uniform(g.q_lower, g.q_upper, size=(3, g.n_joints))
    m = assert_agree(g, designs, q)
    assert m.length.shape == (2, 3) and m.torque.shape == (2, 3, 3) and m.load.shape == (2, 3, 7, 2)
    one = mechanics(g, designs[1, 0], q[2])
    np.testing.assert_allclose(one.torque, m.torque[1, 2], rtol=0, atol=0)  # no batch dependence


def test_the_tip_tension_is_the_fte_pulling_and_its_reciprocal_releasing():
    # docs/model.md: eta_tendon = product of the element factors; releasing, each factor inverts
    g = paper_gripper()
    q = stroke_grid(g, 5)
    designs = np.stack([g.initial_design, g.design("paper-optimum")])[:, None, None, :]
    fte = evaluate(g, designs, q).fte
    np.testing.assert_allclose(mechanics(g, designs, q).fte, fte, rtol=1e-14)
    np.testing.assert_allclose(mechanics(g, designs, q, release=True).fte, 1 / fte, rtol=1e-13)


def central_differences(g, designs, q):
    """``-dL/dq_j`` by central differences, and whether the touched set is the same at every step."""
    out, same = [], np.ones(np.broadcast_shapes(designs.shape[:-1], q.shape[:-1]), dtype=bool)
    base = mechanics(g, designs, q).touched
    for j in range(g.n_joints):
        step = np.zeros(g.n_joints)
        step[j] = STEP
        up, down = mechanics(g, designs, q + step), mechanics(g, designs, q - step)
        out.append(-(up.length - down.length) / (2 * STEP))
        same &= np.all(up.touched == base, axis=-1) & np.all(down.touched == base, axis=-1)
    return np.stack(out, axis=-1), same


def assert_virtual_work(g, designs, q, require=True):
    free = frictionless(g)
    m = mechanics(free, designs, q)
    fd, smooth = central_differences(free, designs, q)
    ok = m.valid & smooth  # not across a lift-off (the length has a kink there)
    assert ok.any() or not require
    scale = np.maximum(np.abs(fd), 1.0)  # 1 mm floor: a moment arm near 0 is compared absolutely
    for value in (m.torque, m.moment_arm, mechanics(g, designs, q).moment_arm):
        error = np.abs(value - fd) / scale
        assert np.all(error[ok] <= VIRTUAL_WORK_RTOL), float(np.nanmax(error[ok]))
    return m, ok


@pytest.mark.parametrize("preset", ["paper", "three-phalanx"])
def test_frictionless_torques_are_the_virtual_work_of_the_length(preset):
    g = paper_gripper(preset)
    designs = np.random.default_rng(5).uniform(g.lower, g.upper, size=(40, 1, g.n_variables))
    designs = np.concatenate([designs, np.array(g.initial_design)[None, None, :]])
    q = stroke_grid(g, 5 if g.n_joints == 2 else 3).reshape(-1, g.n_joints)
    q = np.clip(q, g.q_lower + 2 * STEP, g.q_upper - 2 * STEP)
    _, ok = assert_virtual_work(g, designs, q)
    assert ok.mean() > 0.9


FAST = settings(max_examples=40, deadline=None)


@FAST
@given(cases())
def test_random_grippers_kernel_oracle_and_virtual_work(c):
    g, designs, q = c
    assert_agree(g, designs, q)
    assert_agree(g, designs[:, None, :], q, release=True)
    m = mechanics(g, designs, q)
    assume(m.valid.any())
    _, ok = assert_virtual_work(g, designs, q, require=False)
    assume(ok.any())  # a drawn configuration may sit on a lift-off edge (q = 0 with collinear circles)


def fte_up_to(g, m):
    """Per joint, the tension reaching the first element held by a link beyond the joint."""
    ancestors = {g.base_frame: set()}
    for i, j in enumerate(g.joints):
        ancestors[j.frame] = ancestors[j.parent] | {i}
    out = np.ones(m.torque.shape)
    for j in range(g.n_joints):
        first = next(i for i, e in enumerate(g.route.elements) if j in ancestors[e.frame])
        if first > 0:
            out[..., j] = m.tension[..., first - 1]
    return out


def monotone(g):
    """The route never returns to a link nearer the base (each element's chain contains the previous one's)."""
    ancestors = {g.base_frame: frozenset()}
    for i, j in enumerate(g.joints):
        ancestors[j.frame] = ancestors[j.parent] | {i}
    chains = [ancestors[e.frame] for e in g.route.elements]
    return all(a <= b for a, b in zip(chains, chains[1:], strict=False))


def assert_friction_bounds(g, designs, q):
    m = mechanics(g, designs, q)
    m0 = m.moment_arm  # the frictionless torque per unit tension
    upto = fte_up_to(g, m)
    big = m.valid[..., None] & (np.abs(m0) > 1e-9)
    ratio = np.where(big, m.torque / np.where(big, m0, 1.0), np.nan)
    # between the frictionless torque times the FTE up to the joint and the frictionless torque
    assert np.all(ratio[big] <= 1 + 1e-12) and np.all(ratio[big] >= upto[big] - 1e-12)
    assert np.all(ratio[big] >= m.fte[..., None].repeat(g.n_joints, -1)[big] - 1e-12)
    if monotone(g):  # the cut argument: exactly that lower end
        np.testing.assert_allclose(m.torque[big], (m0 * upto)[big], rtol=1e-12, atol=1e-12)
    r = mechanics(g, designs, q, release=True)  # releasing: between it and its reciprocal
    ratio = np.where(big, r.torque / np.where(big, m0, 1.0), np.nan)
    assert np.all(ratio[big] >= 1 - 1e-12) and np.all(ratio[big] <= 1 / upto[big] + 1e-9)


@pytest.mark.parametrize("preset", ["paper", "three-phalanx", "p1-on-axis"])
def test_torques_with_friction_lie_between_the_bounds(preset):
    g = paper_gripper(preset)
    designs = wide_designs(g, 60, 6)[:, None, :]
    assert_friction_bounds(g, designs, stroke_grid(g, 4).reshape(-1, g.n_joints))


@FAST
@given(cases())
def test_random_grippers_torque_bounds(c):
    g, designs, q = c
    assert monotone(g)  # random_grippers builds its routes link by link
    assume(mechanics(g, designs, q).valid.any())
    assert_friction_bounds(g, designs, q)


def test_moment_arm_is_the_pulley_radius_in_contact_on_the_papers_finger():
    # Sec. III-A1: in contact with a pulley centred on the joint, the moment arm is its radius
    g = paper_gripper()
    q = stroke_grid(g, 21).reshape(-1, 2)
    designs = np.stack([g.initial_design, g.design("paper-optimum")])[:, None, :]
    m = mechanics(g, designs, q)
    for joint, pulley in ((0, "P1"), (1, "P2")):
        i = g.route.names.index(pulley)
        on = m.touched[..., i]
        arm = np.abs(m.moment_arm[..., joint])
        np.testing.assert_allclose(arm[on], g.value(f"{pulley}.radius"), rtol=0, atol=1e-12)
        assert np.all(np.abs(arm[~on] - g.value(f"{pulley}.radius")) > 1e-6)
    # where it does not hold: the paper's optimum leaves P1 near theta1 = 0 (docs/model.md)
    left = ~m.touched[1, :, 1]
    assert left.any() and not (~m.touched[0, :, 1]).any()
    assert q[left, 0].max() < 0.25  # theta1 <= 13.5 deg on the 21-point grid
    assert np.abs(m.moment_arm[1, left, 0]).max() > 7.5


def test_an_off_axis_pulley_has_no_constant_moment_arm():
    g = paper_gripper()
    moved = g.with_values({"P2.x": 1.0})  # P2's centre 1 mm off theta2's axis
    q = stroke_grid(g, 9).reshape(-1, 2)
    m = mechanics(moved, moved.initial_design, q)
    assert m.touched[:, 4].all()
    arm = np.abs(m.moment_arm[:, 1])
    assert arm.max() - arm.min() > 0.1


def test_bushing_moment_balances_eq_11():
    # Eq. 11 from the moment balance r (T_in - T_out) = mu_b r_j |F| on the pulley
    g = paper_gripper("three-phalanx")
    designs = np.random.default_rng(8).uniform(g.lower, g.upper, size=(30, 1, g.n_variables))
    m = mechanics(g, designs, stroke_grid(g, 3).reshape(-1, 3))
    for i in g.route.pulley_indices:
        e = g.route.elements[i]
        on = m.touched[..., i]
        expected = e.mu_bushing * e.journal_radius * m.load_magnitude[..., i]
        radius = designs[..., g.variable_names.index("r_P23")] if e.name != "P1" else e.radius
        radius = np.broadcast_to(radius, on.shape)
        np.testing.assert_allclose(np.abs(m.moment[..., i])[on], expected[on], rtol=1e-10)
        t_in = m.tension[..., i - 1]
        np.testing.assert_allclose(np.abs(m.moment[..., i])[on], (radius * (t_in - m.tension[..., i]))[on], rtol=1e-10)


def test_length_against_evaluates_tangent_points():
    # segments between evaluate's tangent points plus r * wrap (another code path: geometry's
    # points); the tendon wound on the attachment adds a constant while it arrives from a circle
    # fixed in the attachment's link (P2 touched)
    g = paper_gripper()
    q = stroke_grid(g, 7).reshape(-1, 2)
    radius = np.array([e.radius for e in g.route.elements])
    n = len(radius)
    for design in (g.initial_design, g.design("paper-optimum")):
        ev, m = evaluate(g, design, q), mechanics(g, design, q)
        nxt = np.full((len(q), n), n - 1)
        for i in range(n - 2, -1, -1):  # the next touched element after each
            nxt[:, i] = np.where(ev.touched[:, i + 1], i + 1, nxt[:, i + 1])
        total = np.zeros(len(q))
        for i in range(n - 1):
            arrival = np.take_along_axis(ev.arrival, nxt[:, i, None, None], axis=1)[:, 0]
            seg = np.hypot(*(arrival - ev.departure[:, i]).T)
            total += np.where(ev.touched[:, i], seg + radius[i] * ev.wrap[:, i], 0.0)
        shift = (m.length - total)[ev.touched[:, 4]]
        assert np.ptp(shift) < 1e-9 and abs(shift[0]) < radius[-1] * np.pi


def test_loads_are_in_the_elements_own_frames():
    # RP3 in frame C: with P2 touched the strand into it is fixed in C, so its load per unit of
    # the tension reaching it (the FTE) is the same in C over theta2
    g = paper_gripper()
    q = np.stack([np.full(5, np.pi / 4), np.linspace(0, np.pi / 2, 5)], axis=-1)
    m = mechanics(g, g.initial_design, q)
    per_tension = m.load[:, 5] / m.fte[:, None]
    np.testing.assert_allclose(per_tension, per_tension[:1].repeat(5, 0), atol=1e-12)
    np.testing.assert_allclose(m.load_magnitude[:, 5], m.fte, rtol=1e-12)
    # Newton's third law on the whole tendon: the loads (in frame A) and the pulls at both ends sum to 0
    total = np.zeros((5, 2))
    poses = tm.model.geometry.frame_poses(g, g.initial_design, q)
    for i, e in enumerate(g.route.elements):
        angle = np.broadcast_to(poses[e.frame][2], (5,))
        c, s = np.cos(angle), np.sin(angle)
        fx, fy = m.load[:, i, 0], m.load[:, i, 1]
        total += np.stack([c * fx - s * fy, s * fx + c * fy], axis=-1)
    entry = np.array([0.0, 1.0])  # entering RP0 at angle 0 travelling in +y, with unit tension
    np.testing.assert_allclose(total, np.broadcast_to(-entry, (5, 2)), atol=1e-12)


def test_public_api_example_and_errors():
    g = paper_gripper()
    m = tm.mechanics(g, g.initial_design, g.design_q)
    np.testing.assert_allclose(m.moment_arm, [-7.5, 7.5], atol=1e-12)
    with pytest.raises(ValueError, match="shape"):
        tm.mechanics(g, np.zeros(3), g.design_q)
    with pytest.raises(ValueError):
        tm.mechanics(g, g.initial_design, [10.0, 0.0])


def test_joint_mechanics_of_the_surfaces_figure():
    from tendon_model.plotting.surfaces import joint_mechanics

    g = paper_gripper()
    q, arm, torque = joint_mechanics(g, g.initial_design, 1, n=5)
    m = mechanics(g, g.initial_design, np.stack([np.full(5, g.design_q[0]), q], axis=-1))
    np.testing.assert_array_equal(arm, m.moment_arm[:, 1])
    np.testing.assert_array_equal(torque, m.torque[:, 1])
    np.testing.assert_allclose(arm, 7.5, atol=1e-12)  # P2 touched over theta2's range
