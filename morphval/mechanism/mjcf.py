"""The MuJoCo model of a described mechanism at numeric parameter values.

It obeys the model contract (docs/contracts.md section 3): the joints are the
coordinates in the description's (depth-first) order, sign and unit; each
body's frame is its description frame (origin at its joint, x along its axis,
the thesis's plane MuJoCo's x-z plane), turned from its parent's by the
hinge's zero angle about (0, -1, 0) (``mjcf_util.CCW``), with a hinge axis
CCW or CW as its sense; a link carries its mass at ``com`` with centroidal
inertia max(I, ``mjcf_util.point_inertia``(m, L)), a point mass the point
inertia at its origin (L the mechanism's longest link); joints carry their
damping and armature; the actuators are unlimited motors with the described
gear (1 by default) on their joints; ``mjcf_util.new_model`` sets the
options. The model sees only geometry, masses and inertias: no equation.
"""
from __future__ import annotations

import math

from ..errors import InputError
from ..systems import mjcf_util as mu
from .description import WORLD, Hinge, Link, Mechanism


def _number(mech: Mechanism, value, values: dict, where: str) -> float:
    symbols = mech.symbols()
    expr = mech.expression(value, where).xreplace({symbols[k]: v for k, v in values.items()})
    x = float(expr)
    if not math.isfinite(x):
        raise InputError(where, f"is not finite at these parameters, got {x}")
    return x


def scale(mech: Mechanism, values: dict) -> float:
    """The length that sizes point masses' inertia and the visuals: the longest link (or 1 m)."""
    lengths = [_number(mech, b.length, values, f"body {b.name!r}: length")
               for b in mech.bodies if isinstance(b, Link)]
    return max([x for x in lengths if x > 0], default=1.0)


def build(mech: Mechanism, values: dict):
    """The PyMJCF root of ``mech`` with parameters ``values`` (name -> SI number)."""
    num = lambda v, where: _number(mech, v, values, where)  # noqa: E731
    L = scale(mech, values)
    root = mu.new_model(mech.name, num(mech.gravity, "gravity"))
    elements, joints = {WORLD: root.worldbody}, {}
    for j in mech.joints:
        w = f"joint {j.coordinate!r}"
        along, across = (num(v, f"{w}: at") for v in mech.attach(j))
        pos = (along, 0.0, across)
        passive = dict(damping=num(j.damping, f"{w}: damping"),
                       armature=num(j.armature, f"{w}: armature"))
        if isinstance(j, Hinge):
            zero = num(j.zero, f"{w}: zero")
            body = elements[j.parent].add("body", name=j.child, pos=pos,
                                          axisangle=mu.CCW + (zero,))
            axis = mu.CCW if j.sense == "ccw" else mu.CW
            joints[j.coordinate] = body.add("joint", name=j.coordinate, type="hinge", axis=axis,
                                            **passive)
        else:
            d = num(j.direction, f"{w}: direction")
            body = elements[j.parent].add("body", name=j.child, pos=pos)
            joints[j.coordinate] = body.add("joint", name=j.coordinate, type="slide",
                                            axis=(math.cos(d), 0.0, math.sin(d)), **passive)
        elements[j.child] = body
        _inertial(mech, body, mech.body(j.child), num, L)
    for a in mech.actuators:
        mu.motor(root, a.name, joints[a.joint], gear=num(a.gear, f"actuator {a.name!r}: gear"))
    return root


def _inertial(mech, element, body, num, L) -> None:
    w = f"body {body.name!r}"
    m = num(body.mass, f"{w}: mass")
    if m < 0:
        raise InputError(f"{w}: mass", f"must be >= 0, got {m:g}")
    if not isinstance(body, Link):
        mu.point_mass(element, (0, 0, 0), m, L)
        mu.visual(element, type="sphere", size=(0.06 * L,), rgba=(0.8, 0.2, 0.2, 1))
        return
    length, inertia = (num(getattr(body, f), f"{w}: {f}") for f in ("length", "inertia"))
    if length < 0 or inertia < 0:
        raise InputError(w, f"length and inertia must be >= 0, got {length:g} and {inertia:g}")
    along, across = (num(v, f"{w}: com") for v in body.centre)
    size = length if length > 0 else L
    mu.rigid_inertia(element, (along, 0, across), m, max(inertia, mu.point_inertia(m, size)))
    if length > 0:
        mu.visual(element, type="capsule", fromto=(0, 0, 0, length, 0, 0),
                  size=(0.02 * length,), rgba=(0.3, 0.5, 0.8, 1))
    mu.visual(element, type="sphere", pos=(along, 0, across), size=(0.04 * size,),
              rgba=(0.8, 0.2, 0.2, 1))
