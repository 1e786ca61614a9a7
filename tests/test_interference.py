"""Interference of link outlines and elements outside their link (tendon_model.review.interference):
each rule fires on a finger made for it, with reaches and areas from closed forms, and the vectorised
computation agrees with a loop of scalar shapely calls."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import shapely

import tendon_model as tm
from tendon_model.cli.app import main
from tendon_model.review.interference import (
    elements_outside,
    joint_neighbourhoods,
    link_overlaps,
    link_polygons,
)
from tendon_model.review.lint import lint_gripper
from tendon_model.specs.grippers import write_gripper


@pytest.fixture(scope="module")
def paper():
    return tm.paper_gripper()


def _grid(g, n=21):
    return tm.stroke_grid(g, n).reshape(-1, g.n_joints)


def test_paper_proximal_link_stands_half_over_the_palm(paper):
    # At theta1 = 0 link B (x in [-10, 10] about the axis at (-20, y_B)) stands upright; its right half
    # covers the palm ([-20, 20] x [-10, 10]) from y_B up to 10: the corner (-10, 10) is the farthest
    # point, sqrt(10^2 + (10 - y_B)^2) from the axis, and the overlap's area is 10 (10 - y_B).
    y_b = paper.joints[0].y
    (o,) = link_overlaps(paper, _grid(paper))
    assert o.links == ("A", "B") and o.joint == "theta1"
    np.testing.assert_allclose(o.q, [0.0, 0.0], atol=0)
    assert o.reach == pytest.approx(math.hypot(10.0, 10.0 - y_b), abs=1e-9)
    assert o.area == pytest.approx(10.0 * (10.0 - y_b), abs=1e-9)
    # both links are 10 mm half-wide at their joints: rho = sqrt(2) 10
    assert joint_neighbourhoods(paper) == pytest.approx({"theta1": 10 * math.sqrt(2), "theta2": 10 * math.sqrt(2)})
    # B and C at theta2 = pi/2 overlap in the 10 x 10 square at the hinge, whose corner is exactly rho away
    # from the axis: the hinge's own overlap, not reported (the one finding above is A/B)
    assert 0 < o.count < len(_grid(paper))


def test_three_phalanx_middle_link_beyond_ninety_degrees():
    g = tm.paper_gripper("three-phalanx")
    (o,) = link_overlaps(g, _grid(g))
    assert o.links == ("B", "C") and o.joint == "pip"
    assert o.q[1] == pytest.approx(g.joints[1].upper, abs=1e-12)  # PIP at 100 deg, its upper end
    # closed form: C's side x = 8 turned by -100 deg about (0, 45) meets B's side x = 9 at
    # y_local = (9 - 8 cos t) / sin t, i.e. at (9, -(8 sin t) + y_local cos t) from the axis
    t = g.joints[1].upper
    y_local = (9 - 8 * math.cos(t)) / math.sin(t)
    corner = (9.0, -8 * math.sin(t) + y_local * math.cos(t))
    assert o.reach == pytest.approx(math.hypot(*corner), abs=1e-9)
    assert o.limit == pytest.approx(9 * math.sqrt(2), abs=1e-12)  # the wider link, B, is 9 mm half-wide


def test_links_not_joined_must_not_overlap(paper):
    # a palm with a tower on its right: link C, folded over it at theta1 = 0, theta2 = pi/2, spans
    # y in [y_B + 37.5, y_B + 57.5] and x in [-20, 27.5]: 20 x 20 mm^2 of it over the tower
    tower = ((-20.0, -10.0), (20.0, -10.0), (20.0, 60.0), (0.0, 60.0), (0.0, 10.0), (-20.0, 10.0))
    g = paper.replace(base_outline=tower)
    q = np.array([[0.0, math.pi / 2], [math.pi / 2, 0.0]])
    overlaps = {o.links: o for o in link_overlaps(g, q)}
    o = overlaps[("A", "C")]
    assert o.joint is None and o.count == 1 and o.total == 2
    np.testing.assert_allclose(o.q, [0.0, math.pi / 2], atol=0)
    assert o.area == pytest.approx(400.0, abs=1e-9)
    finding = next(f for f in lint_gripper(g) if f.subject == "A/C")
    assert finding.code == "link-overlap" and "not joined" in finding.message and "theta1 = 0" in finding.message


def test_vectorised_overlaps_agree_with_a_loop(paper):
    q = _grid(paper, 7)
    polygons = link_polygons(paper, paper.initial_design, q)
    from tendon_model.plotting.routing import link_outlines

    for k, qk in enumerate(q):
        drawn = link_outlines(paper, paper.initial_design, qk)
        for frame, corners in drawn.items():
            assert shapely.equals_exact(polygons[frame][k], shapely.Polygon(corners), tolerance=1e-9)
        area = shapely.Polygon(drawn["A"]).intersection(shapely.Polygon(drawn["B"])).area
        assert shapely.area(shapely.intersection(polygons["A"][k], polygons["B"][k])) == pytest.approx(area, abs=1e-9)


def test_pin_outside_its_link(paper):
    # RP1 at x = -9.5 with radius 1.5 in a link 10 mm half-wide: 1.0 mm out
    design = paper.initial_design.copy()
    design[paper.variable_names.index("x_RP1")] = -9.5
    (e,) = elements_outside(paper, design)
    assert (e.element, e.frame) == ("RP1", "B") and e.overhang == pytest.approx(1.0, abs=1e-12)
    assert elements_outside(paper) == []  # the pulleys on the joint axes lie in the neighbourhoods


def test_element_outside_finding_and_cli(paper, tmp_path, capsys):
    rp3 = next(e for e in paper.route.elements if e.name == "RP3")
    elements = tuple(dataclasses.replace(e, x=-9.0) if e is rp3 else e for e in paper.route.elements)
    variables = tuple(dataclasses.replace(v, initial=-9.0) if v.name == "x_RP3" else v for v in paper.variables)
    g = paper.replace(route=dataclasses.replace(paper.route, elements=elements), variables=variables)
    path = tmp_path / "rp3-out.toml"
    write_gripper(g, path)
    assert main(["check", str(path)]) == 1
    out = capsys.readouterr().out.splitlines()
    line = next(x for x in out if x.endswith("[element-outside]"))
    assert line.startswith(f"{path}: RP3 (route.elements[5]) sticks out of the outline of its link 'C' by 0.5 mm")
    overlap = next(x for x in out if x.endswith("[link-overlap]"))
    assert "links 'A' and 'B'" in overlap and "at theta1 = 0, theta2 = 0 rad" in overlap


def test_an_outline_that_is_no_polygon_is_named_not_a_crash(paper):
    # corners out of order: the edges cross (a bow tie)
    bow_tie = ((-20.0, -10.0), (20.0, 10.0), (20.0, -10.0), (-20.0, 10.0))
    g = paper.replace(base_outline=bow_tie)
    findings = [f for f in lint_gripper(g) if f.code in ("outline-invalid", "link-overlap")]
    assert [(f.code, f.subject) for f in findings] == [("outline-invalid", "base_outline")]
    assert "not a simple polygon" in findings[0].message and "link 'A'" in findings[0].message
    two = paper.replace(base_outline=((0.0, 0.0), (1.0, 1.0)))
    (finding,) = [f for f in lint_gripper(two) if f.code == "outline-invalid"]
    assert "has 2 points" in finding.message
