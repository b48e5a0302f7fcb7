"""Lagrange's equation (thesis eq 2.2) from stated kinematics and energies, in sympy.

A system's ``lagrangian(p)`` states its kinetic energy T, potential V and
input map B in plain symbols q, q'; from these alone

    M = d^2 T / dq' dq',   h = (d/dq (dT/dq')) q' - dT/dq + dV/dq = C q' + G,

so that Lagrange's equation reads M q'' + h = B u. Nothing here sees a
system's hand-written M, C, G: this is the independent derivation that
``checks.derivation`` holds them against. Only sympy is needed, imported by
the functions that need it, so that finding the systems stays light.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass


@dataclass
class Lagrangian:
    """A derived system: q, q', T, V, the input map B (Q = B u) and, where the joints
    are damped, the matrix D of the dissipative force -D q' (None: undamped)."""

    q: list
    qd: list
    T: object
    V: object
    B: object
    damping: object = None

    @functools.cached_property
    def mass_matrix(self):
        import sympy as sp

        return sp.simplify(sp.hessian(self.T, self.qd))

    @functools.cached_property
    def bias(self):
        """C(q, q') q' + G(q) = (d/dq dT/dq') q' - dT/dq + dV/dq."""
        import sympy as sp

        dT = [sp.diff(self.T, v) for v in self.qd]
        h = [sum(sp.diff(dT[i], qj) * vj for qj, vj in zip(self.q, self.qd))
             - sp.diff(self.T, self.q[i]) + sp.diff(self.V, self.q[i]) for i in range(len(self.q))]
        return sp.Matrix(h)

    @functools.cached_property
    def gravity(self):
        import sympy as sp

        return sp.Matrix([sp.diff(self.V, qi) for qi in self.q])


def coordinates(*names: str):
    """Real symbols q and q' (named ``<name>_d``) for the coordinates ``names``."""
    import sympy as sp

    q = [sp.Symbol(n, real=True) for n in names]
    return q, [sp.Symbol(f"{n}_d", real=True) for n in names]


def speed2(position, q, qd):
    """|d position / dt|^2 for a position vector in the coordinates q."""
    import sympy as sp

    v = sp.Matrix(position).jacobian(q) * sp.Matrix(qd)
    return (v.T * v)[0]


def rate(angle, q, qd):
    """d angle / dt for an angle written in the coordinates q."""
    return sum(angle.diff(qi) * vi for qi, vi in zip(q, qd))
