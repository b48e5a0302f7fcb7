"""The equations of motion of a described mechanism, by Lagrange (thesis eq 2.2).

Forward kinematics. Every body lives in a vertical plane: the world's (3-D x
right, z up, which are the description's X and Y; MuJoCo's axes) or, under a
``Turntable``, a plane turning about the vertical; a plane of heading h has X
axis e(h) = (cos h, sin h, 0) and Y axis e_z. A body's ``Frame`` (``frames``)
is its origin (a 3-D ``Vector``), its axis angle psi in its plane and the
plane's heading. Each joint places its child in the frame its parent offers
(``description``):

* a hinge turns the axis by zero +- q; a slide moves the origin q along
  ``direction``; both attach the child at ``at``;
* a roll puts the ball's centre on its track and turns the ball by rolling,
  -q/R_o on a straight track (eq 3.1.15), (R + R_o)/R_o times the angle
  travelled outside a circle (eq 3.2.16);
* a turntable gives its arm the plane of heading zero +- q through the origin
  (the arm along that plane's X); the arm offers its children the plane through
  its tip turned a further +-pi/2, so that X is the tip's direction of travel.

A ``Vector`` is a sum of terms c (cos(theta) e(h) + sin(theta) e_z): a length c
at the angle theta in the plane of heading h. Its rate is again such a sum,
and the dot product of two terms of one plane is c c' cos(theta - theta'),
where sympy cancels theta - theta' to the relative coordinates by itself: the
kinetic energy comes out in cos(q2), not in products of cos(q1) and
cos(q1 + q2), and M needs little simplification.

Energies. From each body's 3-D mass centre c_b and its angular velocity
omega_b = h_b' e_z + psi_b' n_b, with n_b = X x Y its plane's normal
(horizontal, so that |omega_b|^2 = h_b'^2 + psi_b'^2),

    T = sum_b (m_b |c_b'|^2 + I_b |omega_b|^2) / 2,    V = sum_b m_b g z(c_b),

plus each joint's armature a_j q_j'^2 / 2. I_b is the one centroidal inertia
a description gives, taken isotropic, as MuJoCo's diaginertia (I, I, I) of
``mjcf_util.rigid_inertia`` makes it. In a fixed plane a body turns about the
normal alone, so the isotropy assumes nothing; only under a turntable does a
body turn about two axes (the vertical and its plane's normal), and only there
does I_b |omega_b|^2 rest on it. The input map B comes from the actuators'
virtual work: an actuator of gear k on joint j does dW = k u dq_j, so its
column is k dq_j/dq. A joint spring of stiffness k_j adds k_j (q_j - q_ref,j)^2 / 2 to V
(``springs``). Joint damping d_j adds the generalized force -d_j q_j'
(``Lagrangian.damping``, the diagonal D). ``lagrange.Lagrangian`` turns these
into M = d^2T/dq'dq' and C q' + G by Lagrange's equation (sympy.physics.mechanics'
``LagrangesMethod``) and writes C as a matrix by the Christoffel symbols of M
(``Lagrangian.coriolis_matrix``).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import NamedTuple

from ..errors import InputError
from ..systems.lagrange import Lagrangian, coordinates, rate
from .description import WORLD, Hinge, Link, Mechanism, Roll, Slide, Turntable


def _sign(sense: str) -> int:
    return 1 if sense == "ccw" else -1


@dataclass(frozen=True)
class Vector:
    """A 3-D vector: the sum of ``terms`` (c, theta, h), each c (cos(theta) e(h) + sin(theta)
    e_z) with e(h) = (cos h, sin h, 0) (module docstring); terms of one (theta, h) merged."""

    terms: tuple = ()

    def __post_init__(self):
        merged = {}
        for c, theta, h in self.terms:
            merged[theta, h] = merged.get((theta, h), 0) + c
        kept = tuple((c, t, h) for (t, h), c in merged.items() if c != 0)
        object.__setattr__(self, "terms", kept)

    def __add__(self, other: "Vector") -> "Vector":
        return Vector(self.terms + other.terms)

    def rate(self, q, qd) -> "Vector":
        """d/dt, with d e(h)/dt = h' e(h + pi/2)."""
        import sympy as sp

        out = []
        for c, theta, h in self.terms:
            out += [(rate(c, q, qd), theta, h), (c * rate(theta, q, qd), theta + sp.pi / 2, h),
                    (c * sp.cos(theta) * rate(h, q, qd), 0, h + sp.pi / 2)]
        return Vector(tuple(out))

    def square(self):
        """|v|^2: c c' cos(theta - theta') for two terms of one plane."""
        import sympy as sp

        total = 0
        for i, (c, t, h) in enumerate(self.terms):
            for k, (c2, t2, h2) in enumerate(self.terms[i:]):
                dot = c * c2 * (sp.cos(t - t2) if h == h2 else
                                sp.cos(t) * sp.cos(t2) * sp.cos(h - h2) + sp.sin(t) * sp.sin(t2))
                total += dot if k == 0 else 2 * dot
        return total

    def cartesian(self) -> list:
        """[x, y, z]."""
        import sympy as sp

        x = y = z = sp.Integer(0)
        for c, t, h in self.terms:
            x += c * sp.cos(t) * sp.cos(h)
            y += c * sp.cos(t) * sp.sin(h)
            z += c * sp.sin(t)
        return [x, y, z]


class Frame(NamedTuple):
    """A body's frame: its ``origin``, its axis ``angle`` in its plane and the plane's
    ``heading``."""

    origin: Vector
    angle: object
    heading: object

    def point(self, along, across) -> Vector:
        """The point (along, across) of this frame."""
        import sympy as sp

        return self.origin + Vector(((along, self.angle, self.heading),
                                     (across, self.angle + sp.pi / 2, self.heading)))

    def turned(self, angle, origin: Vector | None = None) -> "Frame":
        """A frame of the same plane with axis ``angle`` (and ``origin``)."""
        return self._replace(angle=angle, origin=self.origin if origin is None else origin)


def frames(mech: Mechanism, q) -> dict:
    """Body name -> its ``Frame``, sympy expressions of the coordinates q."""
    import sympy as sp

    out = {WORLD: Frame(Vector(), sp.Integer(0), sp.Integer(0))}
    for j, qj in zip(mech.joints, q):
        out[j.child] = _PLACE[type(j)](mech, j, qj, _offered(mech, out, j.parent))
    return out


def _offered(mech: Mechanism, known: dict, name: str) -> Frame:
    """The frame ``name`` offers its children: its own, or a turntable arm's tip plane."""
    import sympy as sp

    frame, joint = known[name], mech.parent_joint(name)
    if not isinstance(joint, Turntable):
        return frame
    tip = frame.point(mech.expression(mech.body(name).length), 0)
    return Frame(tip, sp.Integer(0), frame.heading + _sign(joint.sense) * sp.pi / 2)


def _at(mech: Mechanism, j, parent: Frame) -> Vector:
    where = f"joint {j.coordinate!r}: at"
    return parent.point(*[mech.expression(v, where) for v in mech.attach(j)])


def _hinge(mech, j: Hinge, q, parent: Frame) -> Frame:
    angle = parent.angle + mech.expression(j.zero) + _sign(j.sense) * q
    return parent.turned(angle, _at(mech, j, parent))


def _slide(mech, j: Slide, q, parent: Frame) -> Frame:
    travel = Vector(((q, parent.angle + mech.expression(j.direction), parent.heading),))
    return parent.turned(parent.angle, _at(mech, j, parent) + travel)


def _roll(mech, j: Roll, q, parent: Frame) -> Frame:
    """The ball's centre and turn against the parent (``Roll``; eqs 3.1.5-3.1.6, 3.1.15 and
    3.2.1-3.2.2, 3.2.16)."""
    Ro, H = mech.expression(j.radius), mech.expression(j.surface)
    side = 1 if j.side == "outside" else -1
    if j.straight:
        return parent.turned(parent.angle - side * q / Ro, parent.point(q, H + side * Ro))
    zero, sense = j.circle
    R, z = mech.expression(j.track), mech.expression(zero)
    rho, travel = R + side * Ro, _sign(sense) * q
    a, h = parent.angle, parent.heading
    centre = parent.point(0, H) + Vector(((-R, a + z, h), (rho, a + z + travel, h)))
    return parent.turned(a + side * rho * travel / Ro, centre)


def _turntable(mech, j: Turntable, q, parent: Frame) -> Frame:
    return parent._replace(heading=mech.expression(j.zero) + _sign(j.sense) * q)


_PLACE = {Hinge: _hinge, Slide: _slide, Roll: _roll, Turntable: _turntable}


def _centres(mech: Mechanism, known: dict) -> dict:
    return {b.name: known[b.name].point(*[mech.expression(v) for v in b.centre])
            if isinstance(b, Link) else known[b.name].origin for b in mech.bodies}


def mass_centres(mech: Mechanism, q) -> dict:
    """Body name -> its 3-D mass centre [x, y, z] (z up; (X, 0, Y) in the world's plane),
    by ``spatial`` for a description with 3-D features."""
    if mech.spatial:
        from . import spatial

        return spatial.mass_centres(mech, q)
    return {name: c.cartesian() for name, c in _centres(mech, frames(mech, q)).items()}


def planar_energies(mech: Mechanism, q, qd) -> tuple:
    """T (without the armatures) and V (without the springs) of a planar description
    (module docstring) in the symbols q, q'."""
    import sympy as sp

    f = frames(mech, q)
    centres = _centres(mech, f)
    g = mech.expression(mech.gravity)
    T = V = sp.Integer(0)
    for body in mech.bodies:
        m, c = mech.expression(body.mass), centres[body.name]
        T += m * c.rate(q, qd).square() / 2
        if isinstance(body, Link):
            spin2 = rate(f[body.name].heading, q, qd) ** 2 + rate(f[body.name].angle, q, qd) ** 2
            T += mech.expression(body.inertia) * spin2 / 2
        V += m * g * c.cartesian()[2]
    return T, V


def springs(mech: Mechanism, q):
    """The joint springs' potential, sum_j k_j (q_j - q_ref,j)^2 / 2 over the joints with
    a nonzero ``stiffness`` (MuJoCo's joint ``stiffness`` and ``springref``)."""
    import sympy as sp

    V = sp.Integer(0)
    for j, x in zip(mech.joints, q):
        k = mech.expression(getattr(j, "stiffness", 0))
        if k != 0:
            V += k * (x - mech.expression(j.springref)) ** 2 / 2
    return V


def refuse_quaternions(mech: Mechanism) -> None:
    """An InputError for a description with a ball or free joint: its qpos (a quaternion)
    has more entries than its qvel, and Lagrange's equation in q, q' (and every command
    built on it) needs one velocity per coordinate; ``kane.crosscheck`` compares it."""
    from .description import Ball, Free

    found = [j.coordinate for j in mech.joints if isinstance(j, (Ball, Free))]
    if found:
        raise InputError(f"mechanism {mech.name!r}: joint {found[0]!r}",
                         "a ball or free joint has a quaternion in qpos and an angular velocity "
                         "in qvel (more positions than velocities), which derive and the commands "
                         "built on it do not handle; mechanism.kane.crosscheck compares it with "
                         "MuJoCo")


@functools.lru_cache(maxsize=None)
def derive(mech: Mechanism) -> Lagrangian:
    """T, V and B of ``mech`` in its parameter symbols (``Mechanism.symbols``); cached per
    description (a frozen, hashable value), as every form and the morph start here. A
    description with 3-D features has its T and V from ``spatial.energies``, a planar
    one from ``planar_energies``."""
    import sympy as sp

    refuse_quaternions(mech)
    q, qd = coordinates(*mech.coordinates)
    if mech.spatial:
        from .spatial import energies
    else:
        energies = planar_energies
    T, V = energies(mech, q, qd)
    for j, v in zip(mech.joints, qd):
        T += mech.expression(j.armature) * v ** 2 / 2
    V += springs(mech, q)
    columns = [[mech.expression(a.gear) * sp.diff(q[mech.coordinates.index(a.joint)], qi)
                for qi in q] for a in mech.actuators]
    B = sp.Matrix(columns).T if columns else sp.zeros(len(q), 0)
    D = sp.diag(*[mech.expression(j.damping) for j in mech.joints])
    return Lagrangian(q, qd, sp.expand(T), sp.expand(V), B, damping=D)

