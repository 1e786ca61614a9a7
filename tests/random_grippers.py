"""Hypothesis strategies for random valid grippers: 1 to 3 joints, pins and pulleys, any senses.

A drawn gripper is a dict in the file format (``Gripper.from_dict``), so every example also goes
through the reader. It is valid by construction at every configuration, for every design within
its bounds: each joint frame carries a pulley near its origin (offset up to ``OFFSET`` mm), the
pins of a link sit between that link's pulley and the next one, with ``MARGIN`` mm of clearance
beyond the largest radii the design space allows, and pins of one link are ``MARGIN`` mm apart
beyond their radii. So no two consecutive elements can overlap whatever the joint angles.

The design space moves every pin's x and y by up to ``SPAN`` mm and, when ``radius_variable`` is
drawn, one radius shared by one or two pulleys (one variable, several
parameters).
"""

from __future__ import annotations

import math

from hypothesis import strategies as st

OFFSET = 1.5
MARGIN = 1.0
SPAN = 0.4
RADIUS_SPAN = 0.5


def _sense(draw):
    return draw(st.sampled_from(["ccw", "cw"]))


@st.composite
def gripper_dicts(draw, n_joints=None, radius_variable=None):
    """A random valid gripper as a dict (see the module docstring)."""
    n = draw(st.integers(1, 3)) if n_joints is None else n_joints
    joints, pulleys, elements = [], [], []
    lengths = [draw(st.floats(40.0, 60.0)) for _ in range(n)]
    # pulleys first: their radii bound where pins may go
    for k in range(n):
        r = draw(st.floats(2.0, 8.0))
        pulleys.append(
            {
                "name": f"P{k + 1}",
                "kind": "pulley",
                "frame": f"F{k + 1}",
                "sense": _sense(draw),
                "x": draw(st.floats(-OFFSET / math.sqrt(2), OFFSET / math.sqrt(2))),
                "y": draw(st.floats(-OFFSET / math.sqrt(2), OFFSET / math.sqrt(2))),
                "radius": r,
                # below the smallest radius the design space allows (2.0 - RADIUS_SPAN): a journal
                # turns inside its pulley
                "journal_radius": draw(st.floats(0.5, 1.4)),
                "mu_bushing": draw(st.floats(0.02, 0.12)),
            }
        )
    shared = draw(st.booleans()) if radius_variable is None else radius_variable
    shared_pulleys = draw(st.sampled_from([[0], [0, n - 1]] if n > 1 else [[0]])) if shared else []
    for k in shared_pulleys:  # one radius for them all, before the clearances are worked out
        pulleys[k]["radius"] = pulleys[shared_pulleys[0]]["radius"]
    # the largest radius a pulley can reach in the design space
    reach = [p["radius"] + (RADIUS_SPAN if k in shared_pulleys else 0.0) for k, p in enumerate(pulleys)]
    base_x, base_y = draw(st.floats(-20.0, 20.0)), draw(st.floats(-20.0, 20.0))
    for k in range(n):
        joints.append(
            {
                "name": f"q{k + 1}",
                "frame": f"F{k + 1}",
                "parent": "A" if k == 0 else f"F{k}",
                "x": base_x if k == 0 else draw(st.floats(-3.0, 3.0)),
                "y": base_y if k == 0 else lengths[k - 1],
                "sense": _sense(draw),
                "range": [draw(st.floats(-1.0, 0.0)), draw(st.floats(0.3, 1.6))],
            }
        )

    def pins(frame, count, y_low, y_high, x_range, prefix):
        """``count`` pins at y in [y_low, y_high] (allowing for their radii), MARGIN apart."""
        out = []
        y = y_low
        for i in range(count):
            r = draw(st.sampled_from([0.0, draw(st.floats(0.3, 2.0))]))
            room = (y_high - r - SPAN) - (y + r + SPAN)
            if room <= 0:
                break
            # leave room for the pins still to come
            share = room / (count - i)
            y_pin = y + r + SPAN + draw(st.floats(0.0, share))
            out.append(
                {
                    "name": f"{prefix}{i}",
                    "kind": "pin",
                    "frame": frame,
                    "sense": _sense(draw),
                    "x": draw(st.floats(*x_range)),
                    "y": y_pin,
                    "radius": r,
                    "mu": draw(st.floats(0.0, 0.4)),
                }
            )
            y = y_pin + r + SPAN + MARGIN
        return out

    # base pins: below the first joint's pulley, in the base frame
    below = base_y - OFFSET - reach[0] - MARGIN
    base = pins("A", draw(st.integers(1, 2)), below - 25.0, below, (base_x - 12.0, base_x + 12.0), "B")
    elements += base
    for k in range(n):
        elements.append(pulleys[k])
        low = OFFSET + reach[k] + MARGIN
        last = k == n - 1
        high = lengths[k] - 5.0 if last else lengths[k] - OFFSET - reach[k + 1] - MARGIN
        count = draw(st.integers(1, 2)) if last else draw(st.integers(0, 2))
        link = pins(f"F{k + 1}", count, low, high, (-8.0, 8.0), f"L{k + 1}_")
        elements += link
    if elements[-1]["kind"] != "pin":  # the attachment: a point at the tip
        elements.append(
            {"name": "tip", "kind": "pin", "frame": f"F{n}", "sense": "cw", "x": 0.0, "y": lengths[-1], "radius": 0.0}
            | {"mu": 0.2}
        )
    variables = []
    for e in elements:
        if e["kind"] == "pin" and e["name"] != "tip":
            for axis in ("x", "y"):
                value = e[axis]
                variables.append(
                    {
                        "name": f"{axis}_{e['name']}",
                        "targets": [f"{e['name']}.{axis}"],
                        "lower": value - SPAN,
                        "upper": value + SPAN,
                        "initial": value,
                    }
                )
    if shared_pulleys:
        r = pulleys[shared_pulleys[0]]["radius"]
        variables.append(
            {
                "name": "pulley_radius",
                "targets": [f"P{k + 1}.radius" for k in shared_pulleys],
                "lower": r - RADIUS_SPAN,
                "upper": r + RADIUS_SPAN,
                "initial": r,
            }
        )
    design_q = [draw(st.floats(j["range"][0], j["range"][1])) for j in joints]
    return {
        "name": "random",
        "design_q": design_q,
        "joints": joints,
        "route": {"entry_angle": draw(st.floats(-math.pi, math.pi)), "elements": elements},
        "variables": variables,
    }


@st.composite
def designs_and_q(draw, gripper, max_rows=4):
    """Designs within the gripper's bounds and configurations within its joints' ranges."""
    import numpy as np

    count = draw(st.integers(1, max_rows))
    designs = [[draw(st.floats(v.lower, v.upper)) for v in gripper.variables] for _ in range(count)]
    q = [[draw(st.floats(j.lower, j.upper)) for j in gripper.joints] for _ in range(count)]
    return np.array(designs, dtype=float).reshape(count, gripper.n_variables), np.array(q, dtype=float)


@st.composite
def cases(draw):
    """``(gripper, designs, q)``: a random gripper with designs and configurations of it."""
    from tendon_model import Gripper

    g = Gripper.from_dict(draw(gripper_dicts()), "random")
    designs, q = draw(designs_and_q(g))
    return g, designs, q
