"""The corrected law: a target's law carried to the original with its first-order error cancelled.

The original grown to P, in its dimensionless form and the target's coordinates, is
M(q; e) q'' + C(q, q'; e) q' + G(q; e) = B(e) u with e = epsilon ~ 1/P
(``checks.derivation.first_order_parts``: the substitution of the growth family, each
entry expanded in epsilon), M = M0 + e M1 + O(e^2) and likewise h = C q' + G and B; the
target is the e^0 part. Under a law u the original's accelerations are

    q'' = f0(u) + e f1(u) + O(e^2),   f0(u) = M0^-1 (B0 u - h0),
                                      f1(u) = M0^-1 (B1 u - h1 - M1 f0(u)),

so the target's law u_t alone leaves the closed loop an O(e) vector field away from the
target's, and the trajectories O(e) apart (the morph's order 1 of the arms and the ball
on the arc). The corrected law u = u_t + e u1 adds the first order of the input:

    q'' = f0(u_t) + e (f1(u_t) + W u1) + O(e^2),   W = M0^-1 B0,

and u1 = -W^+ f1(u_t) cancels f1 wherever it lies in the range of W: exactly where the
pair is fully actuated (W invertible: two_link -> cart_pole_fa, whose closed loops then
agree to O(e^2)); where it is underactuated, u1 is the least-squares projection
(in the accelerations' Euclidean norm) and (I - W W^+) f1 remains, the part of the first-
order difference no input reaches (``remaining``). Only the values of u_t enter, never its
derivatives: a law that is not smooth is corrected as well as any, though the O(e^2)
that is left is then only as good as the law is Lipschitz. A projection that is singular
(W of lower rank than the inputs, somewhere on the run) is a failure the document says.
"""
from __future__ import annotations

import functools

import numpy as np
import sympy as sp

from ..checks.derivation import EPSILON, first_order_parts
from ..errors import InputError
from ..systems import System, lookup

#: W = M0^-1 B0 is singular where its condition number passes this (a double's
#: precision is 1e-16: beyond 1e12 the pseudo-inverse's u1 is mostly rounding)
SINGULAR_CONDITION = 1e12


@functools.lru_cache(maxsize=16)
def _terms(name: str, family: str):
    """(M0, M1, h0, h1, B0, B1 as numpy functions of (q, q', symbols), the symbols, the
    growth substitution): the expansion of the system called ``name`` under ``family``."""
    system = lookup(name)()
    parts, q, qd = first_order_parts(system, family)
    matrices = {"M": parts["M"], "B": parts["B"],
                "h": tuple(c + g for c, g in zip(parts["Cqd"], parts["G"]))}
    symbols = sorted(set().union(*[m.free_symbols for pair in parts.values() for m in pair])
                     - set(q) - set(qd), key=str)
    arguments = (list(q), list(qd), symbols)
    funcs = {}
    for key, pair in matrices.items():
        for power, matrix in enumerate(pair):
            funcs[f"{key}{power}"] = sp.lambdify(arguments, sp.Matrix(matrix), "numpy")
    substitution = system.growth_substitution(family, system.group_symbols("dimensionless"),
                                              EPSILON)
    return funcs, tuple(symbols), substitution


def _symbol_values(original: System, symbols, substitution) -> tuple[float, list[float]]:
    """(epsilon, the symbols' values) of ``original`` (a grown system): its groups, and
    epsilon and the family's own symbols (the arms' delta, iota) solved from the growth
    substitution group = expression(epsilon, ...), one unknown at a time."""
    groups = {k: float(v) for k, v in vars(original.dimensionless_groups()).items()}
    equations = [(groups[str(k)], expr) for k, expr in substitution.items()]
    solved = {}

    def unknowns(expr):
        return [s for s in expr.free_symbols
                if str(s) not in solved and (s == EPSILON or str(s) not in groups)]

    while equations:
        i = next((i for i, (_, e) in enumerate(equations) if len(unknowns(e)) <= 1), None)
        if i is None:
            raise InputError("family", f"the growth substitution {substitution} cannot be "
                                       f"solved for its symbols one at a time")
        value, expr = equations.pop(i)
        for s in unknowns(expr):
            given = {x: solved.get(str(x), groups.get(str(x))) for x in expr.free_symbols
                     if x != s}
            roots = [complex(r) for r in sp.solve(sp.Eq(expr.subs(given), value), s)]
            solved[str(s)] = next(r.real for r in roots
                                  if abs(r.imag) < 1e-12 and (s != EPSILON or r.real > 0))
    numbers = [solved.get(str(s), groups.get(str(s))) for s in symbols]
    return solved["epsilon"], numbers


class CorrectedLaw:
    """u = u_t + epsilon u1 (module docstring) on the original grown to P, a law in the
    original's dimensionless coordinates; ``law_t(t, q, q')`` acts in the target's."""

    def __init__(self, base: System, family: str, original: System, law_t):
        self.funcs, symbols, substitution = _terms(base.name, family)
        self.epsilon, self.values = _symbol_values(original, symbols, substitution)
        self.D = np.array(original.target_signs, float)
        self.law_t = law_t
        self.name = f"{getattr(law_t, 'name', None) or 'law'} (corrected)"

    def _eval(self, key, q, qd):
        return np.asarray(self.funcs[key](q, qd, self.values), float)

    def first_order(self, q, qd, u):
        """(f1(u), W) at the target-coordinate state (q, q') (module docstring)."""
        M0, M1 = self._eval("M0", q, qd), self._eval("M1", q, qd)
        h0, h1 = self._eval("h0", q, qd).ravel(), self._eval("h1", q, qd).ravel()
        B0, B1 = self._eval("B0", q, qd), self._eval("B1", q, qd)
        f0 = np.linalg.solve(M0, B0 @ u - h0)
        f1 = np.linalg.solve(M0, B1 @ u - h1 - M1 @ f0)
        return f1, np.linalg.solve(M0, B0)

    def __call__(self, t, q, qd):
        qt, qdt = self.D * np.asarray(q, float), self.D * np.asarray(qd, float)
        u_t = np.atleast_1d(np.asarray(self.law_t(t, qt, qdt), float))
        f1, W = self.first_order(qt, qdt, u_t)
        u1 = -np.linalg.lstsq(W, f1, rcond=None)[0]
        return u_t + self.epsilon * u1


def diagnose(law: CorrectedLaw, q, qd, u) -> dict:
    """What the correction leaves along the samples (q, q', u) of the target's closed loop
    (target coordinates): ``first_order`` max |f1|, ``remaining`` max |(I - W W^+) f1|
    over it relative to that (0 fully actuated; null where there is no first-order
    difference), ``condition`` the largest condition number of W, and ``failure`` (None, or
    why the correction cannot be trusted: a singular projection)."""
    worst_f1, worst_left, condition = 0.0, 0.0, 1.0
    for qi, qdi, ui in zip(q, qd, u):
        f1, W = law.first_order(qi, qdi, np.atleast_1d(ui))
        left = f1 - W @ np.linalg.lstsq(W, f1, rcond=None)[0]
        worst_f1 = max(worst_f1, float(np.max(np.abs(f1))))
        worst_left = max(worst_left, float(np.max(np.abs(left))))
        condition = max(condition, float(np.linalg.cond(W)))
    nothing = worst_f1 == 0.0
    failure = (f"singular projection: W = M0^-1 B0 reaches condition number {condition:.3g}"
               if condition > SINGULAR_CONDITION else None)
    return {"epsilon": law.epsilon, "first_order": worst_f1,
            "remaining": None if nothing else worst_left / worst_f1,
            "remaining_reason": ("no first-order difference: the morph is O(epsilon^2) and "
                                 "the correction is zero") if nothing else None,
            "condition": condition, "failure": failure}
