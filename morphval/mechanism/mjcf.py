"""The MuJoCo model of a described mechanism at numeric parameter values.

It obeys the model contract (docs/contracts.md section 3): the first joints are
the coordinates in the description's (depth-first) order, sign and unit; a
rolling ball adds one more, its spin, which validation makes the very last
joint (the roll is the last joint and its ball a leaf), tied to the roll's
coordinate by a joint equality (``mjcf_util.tie``). Each body's MuJoCo frame is
its description frame: origin at its joint, x along its axis, its plane the
frame's x-z plane. The world's plane is MuJoCo's x-z plane; a child is placed
by ``pos`` and ``xyaxes`` in the plane its parent offers (``_Offered``), a hinge's
axis CCW or CW as its sense (``mjcf_util.CCW``), a slide's along its direction.

* A turntable is a hinge about the world's z (+z for ``"ccw"``), its arm's body
  turned by ``zero`` about z with the arm along x; the arm offers its children
  the plane at its tip whose x is the tip's direction of travel and z is up.
* A roll is built as the thesis systems' ``joint`` variants are: on a straight
  track the ball's body sits at the centre's height with a slide along the
  track (``BallBeam.mjcf``); on a circular one it sits at the circle's centre
  with a hinge about it, the ball's centre R +- R_o away (``BallArc.mjcf``).
  Either way a ``<ball>_spin`` hinge at the ball's centre is tied to the
  coordinate so that the ball turns by rolling: spin = -side q/R_o on the
  straight track, spin = sense side (R/R_o) q on the circle, where the hinge
  already turns the ball by sense q (side +1 outside, -1 inside; sense +1 ccw).

A link carries its mass at ``com`` with centroidal inertia max(I,
``mjcf_util.point_inertia``(m, L)) as an isotropic diaginertia, a point mass the
point inertia at its origin (L the mechanism's longest link); joints carry
their damping and armature (the spin neither); the actuators are unlimited
motors with the described gear (1 by default) on their joints;
``mjcf_util.new_model`` sets the options. The model sees only geometry, masses
and inertias: no equation.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..systems import mjcf_util as mu
from .description import WORLD, Ball, Free, Hinge, Link, Mechanism, Roll, Slide, Turntable


def _number(mech: Mechanism, value, values: dict, where: str) -> float:
    return _float(mech, mech.expression(value, where), values, where)


def _float(mech: Mechanism, expr, values: dict, where: str) -> float:
    """A sympy expression of the parameters at ``values``, a finite float."""
    symbols = mech.symbols()
    x = float(expr.xreplace({symbols[k]: v for k, v in values.items()}))
    if not math.isfinite(x):
        raise InputError(where, f"is not finite at these parameters, got {x}")
    return x


def _lengths(mech: Mechanism, values: dict) -> list:
    lengths = [_number(mech, b.length, values, f"body {b.name!r}: length")
               for b in mech.bodies if isinstance(b, Link)]
    return [x for x in lengths if x > 0]


def scale(mech: Mechanism, values: dict) -> float:
    """The length that sizes point masses' inertia: the longest link (or 1 m)."""
    return max(_lengths(mech, values), default=1.0)


def marker(mech: Mechanism, values: dict) -> float:
    """The length that sizes the mass-centre spheres: the shortest link (or 1 m), so that a
    grown link's sphere does not fill the view of the bob."""
    return min(_lengths(mech, values), default=1.0)


class _Offered(NamedTuple):
    """The plane a body offers its children, in the body's MuJoCo frame: origin, X, Y."""

    origin: np.ndarray
    x: np.ndarray
    y: np.ndarray

    def at(self, along, across) -> tuple:
        return tuple(self.origin + along * self.x + across * self.y)

    def placed(self, along, across, angle) -> dict:
        """``pos`` and ``xyaxes`` of a frame at (along, across) with axis ``angle``."""
        x = math.cos(angle) * self.x + math.sin(angle) * self.y
        return dict(pos=self.at(along, across), xyaxes=tuple(x) + tuple(-np.cross(self.x, self.y)))


def _offered(mech: Mechanism, name: str, num) -> _Offered:
    joint = mech.parent_joint(name)
    if isinstance(joint, Turntable):
        arm = num(mech.body(name).length, f"body {name!r}: length")
        sense = 1.0 if joint.sense == "ccw" else -1.0
        return _Offered(np.array([arm, 0.0, 0.0]), np.array([0.0, sense, 0.0]),
                        np.array([0.0, 0.0, 1.0]))
    return _Offered(np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0]))


def build(mech: Mechanism, values: dict, *, quaternions: bool = False):
    """The PyMJCF root of ``mech`` with parameters ``values`` (name -> SI number). A ball or
    free joint's model (more positions than velocities) only where ``quaternions`` says
    its caller handles one (``kane.crosscheck``); otherwise ``derive.refuse_quaternions``'
    one line, as the commands that simulate or reduce a model cannot."""
    from .derive import refuse_quaternions

    if not quaternions:
        refuse_quaternions(mech)
    num = lambda v, where: _number(mech, v, values, where)  # noqa: E731
    L = scale(mech, values)
    root = mu.new_model(mech.name, num(mech.gravity, "gravity"))
    elements, joints = {WORLD: root.worldbody}, {}
    for j in mech.joints:
        w = f"joint {j.coordinate!r}"
        passive = dict(damping=num(j.damping, f"{w}: damping"),
                       armature=num(j.armature, f"{w}: armature"))
        passive.update(_spring(j, num, w))
        if mech.parent_joint(j.child) is not j:  # a body's later joint (description)
            joints[j.coordinate] = elements[j.child].add(
                "joint", name=j.coordinate, **_axis(mech, j, values), **passive)
            continue
        build_joint = _BUILD[type(j)]
        body, joints[j.coordinate], centre = build_joint(
            root, elements[j.parent], _offered(mech, j.parent, num), mech, j, num, passive, values)
        elements[j.child] = body
        _inertial(mech, body, mech.body(j.child), num, L, centre)
        if not isinstance(j, Roll):
            _visuals(body, mech.body(j.child), num, marker(mech, values),
                     leaf=all(k.parent != j.child for k in mech.joints))
    for a in mech.actuators:
        mu.motor(root, a.name, joints[a.joint], gear=num(a.gear, f"actuator {a.name!r}: gear"))
    return root


def _spring(j, num, w: str) -> dict:
    """MuJoCo's ``stiffness`` and ``springref`` of a sprung hinge or slide (none where the
    stiffness is 0, so that an unsprung joint's MJCF is as it always was)."""
    k = num(getattr(j, "stiffness", 0.0), f"{w}: stiffness")
    return dict(stiffness=k, springref=num(j.springref, f"{w}: springref")) if k else {}


def _axis(mech: Mechanism, j, values: dict) -> dict:
    """``type`` and ``axis`` of a hinge or slide in its body's frame: the planar ones, or
    a stated axis turned back by the body's zero (``spatial.axis_in_body``) times the
    hinge's sense."""
    from .spatial import axis_in_body, body_zero

    kind = "hinge" if isinstance(j, Hinge) else "slide"
    if j.axis is None and mech.parent_joint(j.child) is j:
        if kind == "hinge":
            return dict(type=kind, axis=mu.CCW if j.sense == "ccw" else mu.CW)
        d = _number(mech, j.direction, values, f"joint {j.coordinate!r}: direction")
        return dict(type=kind, axis=(math.cos(d), 0.0, math.sin(d)))
    b = [_float(mech, x, values, f"joint {j.coordinate!r}: axis")
         for x in axis_in_body(mech, j, body_zero(mech, j.child))]
    sign = -1.0 if kind == "hinge" and j.sense == "cw" else 1.0
    return dict(type=kind, axis=tuple(sign * x for x in b))


def _hinge(root, parent, plane, mech, j: Hinge, num, passive, values):
    w = f"joint {j.coordinate!r}"
    at = [num(v, f"{w}: at") for v in mech.attach(j)]
    body = parent.add("body", name=j.child, **plane.placed(*at, num(j.zero, f"{w}: zero")))
    joint = body.add("joint", name=j.coordinate, **_axis(mech, j, values), **passive)
    return body, joint, (0, 0, 0)


def _slide(root, parent, plane, mech, j: Slide, num, passive, values):
    w = f"joint {j.coordinate!r}"
    at = [num(v, f"{w}: at") for v in mech.attach(j)]
    body = parent.add("body", name=j.child, **plane.placed(*at, 0.0))
    joint = body.add("joint", name=j.coordinate, **_axis(mech, j, values), **passive)
    return body, joint, (0, 0, 0)


def _turntable(root, parent, plane, mech, j: Turntable, num, passive, values):
    z = num(j.zero, f"joint {j.coordinate!r}: zero")
    body = parent.add("body", name=j.child,
                      xyaxes=(math.cos(z), math.sin(z), 0.0, -math.sin(z), math.cos(z), 0.0))
    axis = (0, 0, 1) if j.sense == "ccw" else (0, 0, -1)
    return body, body.add("joint", name=j.coordinate, type="hinge", axis=axis, **passive), (0, 0, 0)


def _roll(root, parent, plane, mech, j: Roll, num, passive, values):
    w = f"joint {j.coordinate!r}"
    Ro, H = num(j.radius, f"{w}: radius"), num(j.surface, f"{w}: surface")
    side = 1.0 if j.side == "outside" else -1.0
    if j.straight:
        body = parent.add("body", name=j.child, **plane.placed(0.0, H + side * Ro, 0.0))
        joint = body.add("joint", name=j.coordinate, type="slide", axis=(1, 0, 0), **passive)
        centre, ratio = (0.0, 0.0, 0.0), -side / Ro
        lo, hi = j.range
        mu.visual(parent, type="capsule", fromto=plane.at(lo, H - side * 0.1 * Ro)
                  + plane.at(hi, H - side * 0.1 * Ro), size=(0.1 * Ro,), rgba=(0.7, 0.6, 0.4, 1))
    else:
        zero, sense = j.circle
        R, z = num(j.track, f"{w}: track"), num(zero, f"{w}: zero")
        rho, turn = R + side * Ro, 1.0 if sense == "ccw" else -1.0
        c = (-R * math.cos(z), H - R * math.sin(z))
        body = parent.add("body", name=j.child, **plane.placed(*c, 0.0))
        joint = body.add("joint", name=j.coordinate, type="hinge",
                         axis=mu.CCW if sense == "ccw" else mu.CW, **passive)
        centre, ratio = (rho * math.cos(z), 0.0, rho * math.sin(z)), turn * side * R / Ro
        normal = np.cross(plane.x, plane.y)
        mu.visual(parent, type="cylinder", size=(R,), rgba=(0.7, 0.6, 0.4, 1 if side > 0 else 0.3),
                  fromto=tuple(np.array(plane.at(*c)) - 0.03 * normal)
                  + tuple(np.array(plane.at(*c)) + 0.03 * normal))
    spin = body.add("joint", name=j.spin_joint, type="hinge", axis=mu.CCW, pos=centre)
    mu.tie(root, spin, joint, ratio)
    mu.visual(body, type="sphere", pos=centre, size=(Ro,), rgba=(0.8, 0.2, 0.2, 1))
    return body, joint, centre


def _ball(root, parent, plane, mech, j, num, passive, values):
    """A ball joint at ``at`` (the body unturned), or a free joint (the body at the
    world's origin: its qpos holds the pose)."""
    w = f"joint {j.coordinate!r}"
    place = plane.placed(*[num(v, f"{w}: at") for v in mech.attach(j)], 0.0) \
        if isinstance(j, Ball) else {}
    body = parent.add("body", name=j.child, **place)
    kind = "ball" if isinstance(j, Ball) else "free"
    return body, body.add("joint", name=j.coordinate, type=kind, **passive), (0, 0, 0)


_BUILD = {Hinge: _hinge, Slide: _slide, Roll: _roll, Turntable: _turntable, Ball: _ball,
          Free: _ball}


def _inertial(mech, element, body, num, L, origin) -> None:
    """Mass and isotropic centroidal inertia, the frame's origin at ``origin`` of the element."""
    w = f"body {body.name!r}"
    m = num(body.mass, f"{w}: mass")
    if m < 0:
        raise InputError(f"{w}: mass", f"must be >= 0, got {m:g}")
    if not isinstance(body, Link):
        mu.point_mass(element, origin, m, L)
        return
    along, across = (num(v, f"{w}: com") for v in body.centre)
    pos = tuple(np.add(origin, (along, 0, across)))
    if isinstance(body.inertia, (tuple, list)):
        _tensor(element, body, pos, m, num)
        return
    length, inertia = (num(getattr(body, f), f"{w}: {f}") for f in ("length", "inertia"))
    if length < 0 or inertia < 0:
        raise InputError(w, f"length and inertia must be >= 0, got {length:g} and {inertia:g}")
    floor = mu.point_inertia(m, length if length > 0 else L)
    mu.rigid_inertia(element, pos, m, max(inertia, floor))


def _tensor(element, body: Link, pos, mass: float, num) -> None:
    """A full inertia tensor (``Link.inertia``): MuJoCo's ``fullinertia`` of six
    components, or ``diaginertia`` with the inertial's ``quat`` (``inertia_frame``),
    checked at these parameters as the description's defaults are (``check_tensor``)."""
    from .validate import check_tensor

    w = f"body {body.name!r}: inertia"
    values = tuple(num(v, w) for v in body.inertia)
    check_tensor(w, values)
    if len(values) == 6:
        element.add("inertial", pos=pos, mass=mass, fullinertia=values)
        return
    element.add("inertial", pos=pos, mass=mass, diaginertia=values,
                quat=tuple(float(x) for x in body.inertia_frame or (1, 0, 0, 0)))


#: a link's rod is 0.02 of its length in radius, but no thicker than that of a link
#: ROD_CAP times the shortest: a 10 m boom drawn 0.2 m thick hid its 2 m cable and load
ROD_CAP = 2.0


def _visuals(element, body, num, small, leaf: bool) -> None:
    """A rod ``<body>_rod`` along a link, drawn as ``Link.drawn`` says, and a sphere
    ``<body>_com`` at its mass centre (or at a point mass), sized by the shortest link
    ``small``: the cameras frame the mass centres (``system.described``'s framing); a
    leaf's (the tip, the bob) is red and as large as the thesis models' bob, the others
    orange, and a leaf's rod light grey like the thesis arms' swinging link (the others
    blue), so that it shows against the link it hangs from."""
    rgba = (0.8, 0.2, 0.2, 1) if leaf else (0.9, 0.6, 0.2, 1)
    size = ((0.08 if leaf else 0.05) * small,)
    if not isinstance(body, Link):
        mu.visual(element, name=f"{body.name}_com", type="sphere", size=size, rgba=rgba)
        return
    length = num(body.length, f"body {body.name!r}: length")
    along, across = (num(v, f"body {body.name!r}: com") for v in body.centre)
    if length > 0:
        _drawing(element, body, length, small, (0.8, 0.8, 0.8, 1) if leaf else (0.3, 0.5, 0.8, 1))
    mu.visual(element, name=f"{body.name}_com", type="sphere", pos=(along, 0, across),
              size=size, rgba=rgba)


def _drawing(element, body: Link, length: float, small: float, rgba) -> None:
    """The visual geoms of ``body.drawn`` (description.DRAWINGS) on a link of ``length``:
    the plane is the body's x-z, its normal y."""
    radius = 0.02 * min(length, ROD_CAP * small)
    if body.drawn == "box":
        mu.visual(element, name=f"{body.name}_rod", type="box", pos=(length / 2, 0, 0),
                  size=(length / 2, length / 10, length / 10), rgba=rgba)
        return
    mu.visual(element, name=f"{body.name}_rod", type="capsule", fromto=(0, 0, 0, length, 0, 0),
              size=(radius,), rgba=rgba)
    if body.drawn == "disk":  # behind its spoke (the rod), translucent: seen from either side
        mu.visual(element, name=f"{body.name}_disk", type="cylinder", size=(length,),
                  fromto=(0, radius, 0, 0, 3 * radius, 0), rgba=rgba[:3] + (0.6,))
