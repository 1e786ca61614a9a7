"""A gripper and one design as a MuJoCo model (MJCF text): bodies, hinges, pulleys, pins, a spatial tendon.

The conversion ``tendon export --format mjcf`` writes, and the one the tests build to check the
route model against MuJoCo's spatial tendons (tests/test_mujoco_peer.py). Text only: no file is
written here and MuJoCo is not imported (the tests and the user load the text).

- **Bodies and hinges.** One body per joint frame, at the joint's origin in its parent's body
  (the base frame is the world), with a hinge about z through it whose axis is ``0 0 sense``, so
  MuJoCo's ``qpos`` is the model's ``q``; the joint's range as its ``range``; a keyframe
  ``design`` at the configuration exported. Each body has a unit inertia (MuJoCo needs a mass on
  a moving body; the tendon's length does not depend on it).
- **Pulleys** are cylinders (axis z, the pulley's radius, no collisions) in the body of their
  frame, each with a *side site* at twice its radius from its centre on the side where its wrap
  sense puts the tendon, seen from its neighbours on the tendon at that configuration
  (:func:`side_sites`): MuJoCo wraps a cylinder the way homotopic to the path through its side
  site, and not at all where the straight piece clears it on that side. A site fixed in a body
  keeps that side while both neighbours stay within a half-turn of it.
- **Pins** are sites at their centres, whatever their radius: MuJoCo's spatial tendon wraps a
  geom only between two sites, and two pins follow each other on most routes (RP1, RP2 on the
  paper's finger), so a pin cannot be a cylinder there. With pins of radius 0 the tendon is the
  model's path exactly; with a pin radius ``r`` the path runs through the pin's centre instead of
  round its circle (the difference is bounded in :func:`mjcf_text`).
- **The tendon** is a spatial tendon through the elements the taut tendon touches at that
  configuration, and through every pulley between two pins (MuJoCo decides whether it wraps it).
  A site is always on the path, so the file describes the route where the same pins are touched:
  an exported finger whose pins the tendon leaves elsewhere in the stroke is the model's path
  only where they are touched.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

import numpy as np

from ..model.evaluation import evaluate
from ..model.geometry import centre_components, design_parameters, frame_poses
from ..model.gripper import Gripper

__all__ = ["SIDE_SITE_DISTANCE", "point_pins", "tendon_elements", "side_sites", "mjcf_text"]

SIDE_SITE_DISTANCE = 2.0
"""A pulley's side site sits this many radii from its centre: outside the cylinder (a side site
inside it makes MuJoCo wrap whatever the path)."""

CYLINDER_HALF_HEIGHT_MM = 1.0
"""Half the height of a pulley's cylinder (mm): the route is planar, so it only sets the drawing."""


def point_pins(gripper: Gripper) -> Gripper:
    """The gripper with every pin's radius 0: the case in which a MuJoCo site is the model's pin."""
    data = gripper.to_dict()
    for e in data["route"]["elements"]:
        if e["kind"] == "pin":
            e["radius"] = 0.0
    return Gripper.from_dict(data, gripper.name)


def tendon_elements(gripper: Gripper, touched) -> tuple[int, ...]:
    """Route indices of the spatial tendon's elements, given which elements the taut tendon touches:
    every touched pin and pulley, and every untouched pulley whose neighbours in that list are
    both pins (MuJoCo's site - geom - site: it decides whether the tendon wraps the pulley)."""
    kinds = [e.kind for e in gripper.route.elements]
    chosen = [i for i, k in enumerate(kinds) if touched[i] or k == "pulley"]
    changed = True
    while changed:  # an untouched pulley next to another pulley is left out
        changed = False
        for n, i in enumerate(chosen):
            if touched[i]:
                continue
            neighbours = [chosen[m] for m in (n - 1, n + 1) if 0 <= m < len(chosen)]
            if len(neighbours) < 2 or any(kinds[j] == "pulley" for j in neighbours):
                chosen.pop(n)
                changed = True
                break
    return tuple(chosen)


def side_sites(gripper: Gripper, design, q, elements) -> np.ndarray:
    """Each pulley's side site in its own frame (mm), shape ``(n_pulleys, 2)``, at one configuration
    ``q`` for a tendon through ``elements`` (route indices), ``SIDE_SITE_DISTANCE`` radii from the
    centre. Where the taut tendon wraps the pulley by at most pi: on the bisector of that arc (MuJoCo
    picks, of its two tangent pairs, the one whose points lie toward the side site). Elsewhere (a
    larger wrap, or not touched): on the side the pulley's wrap sense puts the tendon, seen from
    the pulley's neighbours on the tendon (for ``"ccw"``, right of the line from the one before it
    to the one after it), which is the bisector's side too while the wrap is below pi; so MuJoCo
    wraps the pulley where the straight piece between its neighbours cuts it or passes on its
    wrong side, and not where it clears it. A pulley not in ``elements`` gets a site beside it."""
    design = np.asarray(design, dtype=float)
    q = np.asarray(q, dtype=float)
    params = design_parameters(gripper, design)
    poses = frame_poses(gripper, design, q)
    route = gripper.route
    r = evaluate(gripper, design, q)
    centres = np.array([(float(x), float(y)) for x, y in centre_components(gripper, design, q)])
    order = list(elements)
    out = np.empty((len(route.pulley_indices), 2))
    for p, i in enumerate(route.pulley_indices):
        e = route.elements[i]
        radius = float(params.get(f"{e.name}.radius", e.radius))
        u = np.array([1.0, 0.0])
        wrap = float(r.wrap[i])
        if r.touched[i] and wrap <= math.pi:
            a = (r.arrival[i] - r.centres[i]) / radius
            half = e.sense * wrap / 2
            u = np.array([math.cos(half) * a[0] - math.sin(half) * a[1], math.sin(half) * a[0] + math.cos(half) * a[1]])
        elif i in order and 0 < order.index(i) < len(order) - 1:
            k = order.index(i)
            chord = centres[order[k + 1]] - centres[order[k - 1]]
            u = -e.sense * np.array([-chord[1], chord[0]]) / math.hypot(*chord)  # right of travel for ccw
        angle = float(poses[e.frame][2]) if e.frame != gripper.base_frame else 0.0
        ca, sa = math.cos(angle), math.sin(angle)
        out[p, 0] = float(params.get(f"{e.name}.x", e.x)) + SIDE_SITE_DISTANCE * radius * (ca * u[0] + sa * u[1])
        out[p, 1] = float(params.get(f"{e.name}.y", e.y)) + SIDE_SITE_DISTANCE * radius * (-sa * u[0] + ca * u[1])
    return out


def _num(x: float) -> str:
    return repr(float(x))


def mjcf_text(gripper: Gripper, design, q=None, elements=None, *, model_name: str | None = None) -> str:
    """The MJCF text of ``gripper`` at ``design`` (module docstring), its side sites and tendon at ``q``.

    Parameters
    ----------
    gripper : Gripper
    design : array_like, shape (n_variables,)
    q : array_like, shape (n_joints,), optional
        The configuration of the side sites, of the tendon's elements and of the keyframe
        ``design`` (default: the gripper's design configuration). The bodies' own pose (qpos 0) is
        q = 0.
    elements : sequence of int, optional
        Route indices of the tendon's elements (default :func:`tendon_elements` of the elements
        the taut tendon touches at ``q``). They must start and end with a pin.

    Notes
    -----
    With every pin of radius 0 MuJoCo's ``ten_length`` at ``q`` is ``tendon_model.mechanics``'
    ``length`` and ``ten_J`` minus its moment arms (tests/test_mujoco_peer.py: within 1e-9 mm and
    1e-9 relative). With a pin of radius ``r`` wrapped by ``w`` the path runs through its centre:
    replacing the model's arc ``r w`` by the two radii to the centre is a path through the sites,
    so MuJoCo's length is at most ``(2 - w) r`` longer per touched pin; on the paper's finger it
    is shorter (2.50 mm at its optimum with the 1.5 mm pins), and the tests bound the difference
    either way by ``2 r`` per touched pin.
    """
    design = np.asarray(design, dtype=float)
    q = np.asarray(gripper.design_q if q is None else q, dtype=float)
    params = design_parameters(gripper, design)
    route = gripper.route
    if elements is None:
        r = evaluate(gripper, design, q)
        if not r.valid:
            where = ", ".join(f"{n} = {a:.6g}" for n, a in zip(gripper.joint_names, q, strict=True))
            raise ValueError(f"gripper {gripper.name!r}: no tendon path at {where} (rad): no MuJoCo tendon to write")
        elements = tendon_elements(gripper, r.touched)
    kinds = [route.elements[i].kind for i in elements]
    if not elements or kinds[0] != "pin" or kinds[-1] != "pin":
        raise ValueError(f"elements must start and end with a pin (MuJoCo's site); got kinds {kinds}")
    sides = side_sites(gripper, design, q, elements)
    pulley_slot = {i: p for p, i in enumerate(route.pulley_indices)}

    def value(owner, key, default):
        return float(params.get(f"{owner}.{key}", default))

    children: dict[str, list[str]] = {gripper.base_frame: []}
    for j in gripper.joints:
        children[j.frame] = []
    for i, e in enumerate(route.elements):
        x, y = value(e.name, "x", e.x), value(e.name, "y", e.y)
        name = quoteattr(e.name)
        if e.kind == "pulley":
            radius = value(e.name, "radius", e.radius)
            sx, sy = sides[pulley_slot[i]]
            children[e.frame].append(
                f'<geom name={name} type="cylinder" pos="{_num(x)} {_num(y)} 0" '
                f'size="{_num(radius)} {_num(CYLINDER_HALF_HEIGHT_MM)}" contype="0" conaffinity="0"/>'
            )
            children[e.frame].append(
                f'<site name={quoteattr(e.name + "_side")} pos="{_num(sx)} {_num(sy)} 0" size="0.2"/>'
            )
        else:
            children[e.frame].append(f'<site name={name} pos="{_num(x)} {_num(y)} 0" size="0.3"/>')

    def body(frame: str, depth: int) -> list[str]:
        pad = "  " * depth
        lines = [pad + line for line in children[frame]]
        for j in gripper.joints:
            if j.parent != frame:
                continue
            jx, jy = value(j.name, "x", j.x), value(j.name, "y", j.y)
            lines.append(f'{pad}<body name={quoteattr(j.frame)} pos="{_num(jx)} {_num(jy)} 0">')
            lines.append(f'{pad}  <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>')
            lines.append(
                f'{pad}  <joint name={quoteattr(j.name)} type="hinge" pos="0 0 0" axis="0 0 {j.sense}" '
                f'range="{_num(j.lower)} {_num(j.upper)}"/>'
            )
            lines += body(j.frame, depth + 1)
            lines.append(f"{pad}</body>")
        return lines

    path = []
    for i in elements:
        e = route.elements[i]
        if e.kind == "pulley":
            path.append(f"      <geom geom={quoteattr(e.name)} sidesite={quoteattr(e.name + '_side')}/>")
        else:
            path.append(f"      <site site={quoteattr(e.name)}/>")
    qpos = " ".join(_num(a) for a in q)
    name = quoteattr(model_name or gripper.name)
    return "\n".join(
        [
            f"<mujoco model={name}>",
            '  <compiler angle="radian" autolimits="true"/>',
            '  <option gravity="0 0 0" jacobian="dense"/>',
            "  <worldbody>",
            *body(gripper.base_frame, 2),
            "  </worldbody>",
            "  <tendon>",
            '    <spatial name="tendon" width="0.2">',
            *path,
            "    </spatial>",
            "  </tendon>",
            "  <keyframe>",
            f'    <key name="design" qpos="{qpos}"/>',
            "  </keyframe>",
            "</mujoco>",
            "",
        ]
    )
