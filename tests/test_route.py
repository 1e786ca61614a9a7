"""tendon_model.route: elements and routes as data; the paper's route (model-notes topology)."""

import dataclasses

import numpy as np
import pytest

from tendon_model.gripper import paper_route
from tendon_model.route import CCW, CW, FRAMES, Element, Route


def _pin(name="X", **kw):
    args = {"name": name, "kind": "pin", "frame": "A", "radius": 1.0, "sense": CCW} | kw
    return Element(**args)


def test_sense_constants():
    # tangents.py docstring: +1 counter-clockwise, -1 clockwise
    assert (CCW, CW) == (1, -1)
    assert FRAMES == ("A", "B", "C")


@pytest.mark.parametrize(
    ("field", "value", "word"),
    [
        ("kind", "spring", "kind"),
        ("frame", "D", "frame"),
        ("sense", 0, "sense"),
        ("radius", -1.0, "radius"),
        ("radius", float("nan"), "radius"),
    ],
)
def test_element_rejects_bad_fields(field, value, word):
    with pytest.raises(ValueError, match=word):
        _pin(**{field: value})


def test_element_is_frozen():
    e = _pin()
    with pytest.raises(dataclasses.FrozenInstanceError):
        e.radius = 2.0


def test_route_needs_two_unique_elements():
    with pytest.raises(ValueError, match="two"):
        Route((_pin("a"),))
    with pytest.raises(ValueError, match="unique"):
        Route((_pin("a"), _pin("a")))


def test_route_properties():
    r = Route((_pin("a", design_slot=0), Element("p", "pulley", "B", 5.0, CW), _pin("b", design_slot=2)))
    assert r.names == ("a", "p", "b")
    np.testing.assert_array_equal(r.radii, [1.0, 5.0, 1.0])
    np.testing.assert_array_equal(r.senses, [1.0, -1.0, 1.0])
    assert r.pulley_indices == (1,)
    assert r.n_design == 6  # two numbers per slot, slots 0..2
    assert Route((Element("p", "pulley", "A", 1.0, CCW), Element("q", "pulley", "A", 1.0, CCW))).n_design == 0


def test_paper_route_matches_model_notes_topology():
    r = paper_route()
    # model-notes: entry -> RP0 -> P1 -> RP1 -> RP2 -> P2 -> RP3, senses CCW CCW CW CW CCW CW
    assert r.names == ("RP0", "P1", "RP1", "RP2", "P2", "RP3")
    np.testing.assert_array_equal(r.senses, [CCW, CCW, CW, CW, CCW, CW])
    assert [e.frame for e in r.elements] == ["A", "B", "B", "B", "C", "C"]
    assert [e.kind for e in r.elements] == ["pin", "pulley", "pin", "pin", "pulley", "pin"]
    # Appendix A: pulley radii 7.5 mm, routing point radii 1.5 mm; pulleys at their frames' origins
    np.testing.assert_array_equal(r.radii, [1.5, 7.5, 1.5, 1.5, 7.5, 1.5])
    assert [e.design_slot for e in r.elements] == [0, None, 1, 2, None, 3]
    assert all(e.centre == (0.0, 0.0) for e in r.elements if e.kind == "pulley")
    assert r.pulley_indices == (1, 4)
    assert r.n_design == 8
    # Sec. II-A1: the tendon enters RP0 at its right-most point, angle 0 in frame A
    assert r.entry_angle == 0.0
