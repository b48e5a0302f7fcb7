"""The equations of motion of a described mechanism, by Lagrange (thesis eq 2.2).

Forward kinematics in the plane (X right, Y up): the world frame is the origin
with axis angle 0; a joint attaches its child at ``at`` in the parent's frame,
a hinge turns the child's axis by zero +- q, a slide moves it by q along
``direction`` (``description``). From the mass centres c_b and axis angles
phi_b of every body,

    T = sum_b (m_b |c_b'|^2 + I_b phi_b'^2) / 2,    V = sum_b m_b g Y(c_b),

plus each joint's armature a_j q_j'^2 / 2, and the input map B from the
actuators' virtual work: an actuator of gear k on joint j does dW = k u dq_j,
so its column is k dq_j/dq. Joint damping d_j adds the generalized force
-d_j q_j' (``Lagrangian.damping``, the diagonal D). ``lagrange.Lagrangian`` turns
these into M = d^2T/dq'dq' and C q' + G; ``coriolis`` writes C as a matrix by
the Christoffel symbols of the first kind (Spong, Hutchinson & Vidyasagar,
*Robot Modeling and Control*, eq 7.51):

    C_ij = sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) q'_k / 2.
"""
from __future__ import annotations

from ..systems.lagrange import Lagrangian, coordinates, rate, speed2
from .description import WORLD, Hinge, Link, Mechanism


def _rotate(angle, vector):
    import sympy as sp

    a, b = vector
    return [a * sp.cos(angle) - b * sp.sin(angle), a * sp.sin(angle) + b * sp.cos(angle)]


def frames(mech: Mechanism, q) -> dict:
    """Body name -> (origin [X, Y], axis angle) as sympy expressions of the coordinates q."""
    import sympy as sp

    out = {WORLD: ([sp.Integer(0), sp.Integer(0)], sp.Integer(0))}
    for j, qj in zip(mech.joints, q):
        origin, phi = out[j.parent]
        at = [mech.expression(v, f"joint {j.coordinate!r}: at") for v in mech.attach(j)]
        point = [o + d for o, d in zip(origin, _rotate(phi, at))]
        if isinstance(j, Hinge):
            sign = 1 if j.sense == "ccw" else -1
            out[j.child] = (point, phi + mech.expression(j.zero) + sign * qj)
        else:
            axis = phi + mech.expression(j.direction)
            out[j.child] = ([point[0] + qj * sp.cos(axis), point[1] + qj * sp.sin(axis)], phi)
    return out


def mass_centres(mech: Mechanism, q) -> dict:
    """Body name -> its mass centre [X, Y] in the coordinates q."""
    import sympy as sp

    centres = {}
    for name, (origin, phi) in frames(mech, q).items():
        if name == WORLD:
            continue
        body = mech.body(name)
        com = [mech.expression(v) for v in body.centre] if isinstance(body, Link) else [0, 0]
        centres[name] = [o + d for o, d in zip(origin, _rotate(phi, com))]
    return centres


def derive(mech: Mechanism) -> Lagrangian:
    """T, V and B of ``mech`` in its parameter symbols (``Mechanism.symbols``)."""
    import sympy as sp

    q, qd = coordinates(*mech.coordinates)
    f = frames(mech, q)
    centres = mass_centres(mech, q)
    g = mech.expression(mech.gravity)
    T = V = sp.Integer(0)
    for body in mech.bodies:
        m = mech.expression(body.mass)
        T += m * speed2(centres[body.name], q, qd) / 2
        if isinstance(body, Link):
            T += mech.expression(body.inertia) * rate(f[body.name][1], q, qd) ** 2 / 2
        V += m * g * centres[body.name][1]
    for j, v in zip(mech.joints, qd):
        T += mech.expression(j.armature) * v ** 2 / 2
    columns = [[mech.expression(a.gear) * sp.diff(q[mech.coordinates.index(a.joint)], qi)
                for qi in q] for a in mech.actuators]
    B = sp.Matrix(columns).T if columns else sp.zeros(len(q), 0)
    D = sp.diag(*[mech.expression(j.damping) for j in mech.joints])
    return Lagrangian(q, qd, sp.expand(T), sp.expand(V), B, damping=D)


def coriolis(lag: Lagrangian):
    """C(q, q') from the Christoffel symbols of M (module docstring): C q' = bias - G."""
    import sympy as sp

    M, q, qd = lag.mass_matrix, lag.q, lag.qd
    n = len(q)
    return sp.Matrix(n, n, lambda i, j: sp.simplify(sum(
        (M[i, j].diff(q[k]) + M[i, k].diff(q[j]) - M[j, k].diff(q[i])) * qd[k]
        for k in range(n)) / 2))
