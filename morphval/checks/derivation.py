"""The independent symbolic derivation: Lagrange's equation (2.2) from each
system's stated kinematics and energies, and the symbolic checks of every
form the code implements against it.

Nothing here uses the system modules' equations: only the parameter names and
the kinematics the thesis states (eqs 3.1.5-3.1.6 and 3.1.15-3.1.16,
3.1.26-3.1.28; 3.2.1-3.2.4, 3.2.14, 3.2.26-3.2.28; 4.1.1-4.1.2; 4.2.1-4.2.2;
5.1.1-5.1.10; 6.1.1-6.1.10). With q and q' as plain symbols,

    M = d^2 T / dq' dq',   h = (d/dq (dT/dq')) q' - dT/dq + dV/dq = C q' + G,

so that Lagrange's equation reads M q'' + h = Q, Q the generalized inputs
(found from the inputs' virtual work). Checks compare C only through C q',
since C itself is not unique.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from ..systems import SYSTEMS, System
from ..systems.base import sympy_backend


@dataclass
class Lagrangian:
    """A derived system: q, q', T, V and the input map B (Q = B u)."""

    q: list
    qd: list
    T: sp.Expr
    V: sp.Expr
    B: sp.Matrix

    @functools.cached_property
    def mass_matrix(self) -> sp.Matrix:
        return sp.simplify(sp.hessian(self.T, self.qd))

    @functools.cached_property
    def bias(self) -> sp.Matrix:
        """C(q, q') q' + G(q) = (d/dq dT/dq') q' - dT/dq + dV/dq."""
        dT = [sp.diff(self.T, v) for v in self.qd]
        h = [sum(sp.diff(dT[i], qj) * vj for qj, vj in zip(self.q, self.qd))
             - sp.diff(self.T, self.q[i]) + sp.diff(self.V, self.q[i]) for i in range(len(self.q))]
        return sp.Matrix(h)

    @functools.cached_property
    def gravity(self) -> sp.Matrix:
        return sp.Matrix([sp.diff(self.V, qi) for qi in self.q])


def speed2(position, q, qd):
    """|d position / dt|^2 for a position vector in the coordinates q."""
    v = sp.Matrix(position).jacobian(q) * sp.Matrix(qd)
    return (v.T * v)[0]


def rate(angle, q, qd):
    return sum(sp.diff(angle, qi) * vi for qi, vi in zip(q, qd))


def derive(name: str) -> Lagrangian:
    """Lagrange's equation for the system ``name`` from its stated kinematics."""
    p = SYSTEMS[name].Params.symbols()
    return _DERIVATIONS[name](p)


def _ball_beam(p):
    theta, r, thd, rd = sp.symbols("theta r theta_d r_d", real=True)
    q, qd = [theta, r], [thd, rd]
    centre = [r * sp.cos(theta) - (p.R_o + p.H) * sp.sin(theta),      # eq 3.1.5
              r * sp.sin(theta) + (p.R_o + p.H) * sp.cos(theta)]      # eq 3.1.6
    theta_B = theta - r / p.R_o                                       # eq 3.1.15
    T = (p.J_beam * thd ** 2 + p.J_B * rate(theta_B, q, qd) ** 2
         + p.m * speed2(centre, q, qd)) / 2                          # eq 3.1.26
    V = p.m * p.g * centre[1] + p.m_B * p.g * p.l_beam * sp.cos(theta)  # eq 3.1.28
    return Lagrangian(q, qd, T, V, sp.Matrix([[1], [0]]))


def _ball_arc(p):
    theta, phi, thd, phd = sp.symbols("theta phi theta_d phi_d", real=True)
    q, qd = [theta, phi], [thd, phd]
    centre = [(p.R + p.R_o) * sp.sin(phi - theta) + (p.R - p.H) * sp.sin(theta),   # eq 3.2.1
              (p.R + p.R_o) * sp.cos(phi - theta) - (p.R - p.H) * sp.cos(theta)]  # eq 3.2.2
    theta_BA = theta - phi * (p.R + p.R_o) / p.R_o                                  # eq 3.2.16
    T = (p.J_arc * thd ** 2 + p.J_B * rate(theta_BA, q, qd) ** 2
         + p.m * speed2(centre, q, qd)) / 2                                        # eq 3.2.26
    V = p.m * p.g * centre[1] + p.m_a * p.g * p.l_arc * sp.cos(theta)               # eq 3.2.28
    return Lagrangian(q, qd, T, V, sp.Matrix([[1], [0]]))


def _cart_pole(p, B=((1,), (0,))):
    x, theta, xd, thd = sp.symbols("x theta x_d theta_d", real=True)
    q, qd = [x, theta], [xd, thd]
    bob = [x + p.l * sp.sin(theta), p.l * sp.cos(theta)]
    T = (p.m_c * xd ** 2 + p.m_p * speed2(bob, q, qd)) / 2          # eq 4.1.1
    V = p.m_p * p.g * bob[1]                                          # eq 4.1.2
    return Lagrangian(q, qd, T, V, sp.Matrix(B))


def _rotary_pendulum(p):
    phi, theta, phd, thd = sp.symbols("phi theta phi_d theta_d", real=True)
    q, qd = [phi, theta], [phd, thd]
    radial = sp.Matrix([sp.cos(phi), sp.sin(phi), 0])
    tangent = sp.Matrix([-sp.sin(phi), sp.cos(phi), 0])
    up = sp.Matrix([0, 0, 1])
    tip = p.R * radial
    bob = tip + p.l * sp.sin(theta) * tangent + p.l * sp.cos(theta) * up
    T = (p.m_a * speed2(tip, q, qd) + p.m_p * speed2(bob, q, qd)) / 2   # eq 4.2.1
    V = p.m_p * p.g * bob[2]                                               # eq 4.2.2
    return Lagrangian(q, qd, T, V, sp.Matrix([[1], [0]]))


def _arm(p, link1_dir, B):
    """Eqs 5.1.1-5.1.10 and 6.1.1-6.1.10; ``link1_dir`` the unit vector of link 1 at q1."""
    q1, q2, q1d, q2d = sp.symbols("q1 q2 q1_d q2_d", real=True)
    q, qd = [q1, q2], [q1d, q2d]
    c1 = [p.Lc1 * e for e in link1_dir(q1)]
    c2 = [p.L1 * a + p.Lc2 * b for a, b in zip(link1_dir(q1), link1_dir(q1 + q2))]
    T = (p.I1 * q1d ** 2 + p.m1 * speed2(c1, q, qd) + p.m2 * speed2(c2, q, qd)
         + p.I2 * (q1d + q2d) ** 2) / 2
    V = p.m1 * p.g * c1[1] + p.m2 * p.g * c2[1]
    return Lagrangian(q, qd, T, V, sp.Matrix(B))


_DERIVATIONS = {
    "ball_beam": _ball_beam,
    "ball_arc": _ball_arc,
    "cart_pole": _cart_pole,
    "cart_pole_fa": lambda p: _cart_pole(p, B=((1, 0), (0, 1))),
    "rotary_pendulum": _rotary_pendulum,
    "pendubot": lambda p: _arm(p, lambda a: [sp.sin(a), -sp.cos(a)], ((1,), (0,))),
    "two_link": lambda p: _arm(p, lambda a: [sp.cos(a), sp.sin(a)], ((1, 0), (0, 1))),
}


# --------------------------------------------------------------------------
# Checks of the code's forms against the derivation
def is_zero(expr) -> bool:
    """True when a sympy expression (or Matrix) simplifies to zero."""
    items = expr if isinstance(expr, sp.MatrixBase) else [expr]
    return all(sp.simplify(sp.expand_trig(sp.expand(e))) == 0 for e in items)


def check_full(system: System) -> dict[str, bool]:
    """The code's full M, C q' + G, G and B against Lagrange's equation."""
    d = derive(system.name)
    e = system.equations("full", symbolic=True)
    return {"M": is_zero(e.mass_matrix(d.q) - d.mass_matrix),
            "Cqd+G": is_zero(e.bias(d.q, d.qd) - d.bias),
            "G": is_zero(e.gravity(d.q) - d.gravity),
            "B": is_zero(e.input_matrix() - d.B)}


def dimensionless_substitution(system: System):
    """(groups -> parameters, dimensionless state -> dimensional) for ``system``."""
    d = derive(system.name)
    p = system.Params.symbols()
    xp = sympy_backend()
    groups = system.groups(p, xp)
    k = system.group_symbols("dimensionless")
    terms = system.scaling_terms(p, xp)
    gamma = groups["gamma"]
    qn = [s * (qi - q0) for s, qi, q0 in zip(terms["S"], d.q, terms["q0"])]
    qnd = [gamma * s * v for s, v in zip(terms["S"], d.qd)]
    to_params = {getattr(k, n): v for n, v in groups.items() if n != "gamma"}
    return d, k, to_params, qn, qnd, terms, gamma


def check_dimensionless(system: System) -> dict[str, bool]:
    """The code's dimensionless form is the derived full one rescaled (module docstring of base).

    M_n = E M S^-1, C_n qn' qn' = gamma^2 E (C q' q'), G_n = gamma^2 E G,
    B_n s_u = gamma^2 E B: exact identities in the parameters.
    """
    d, k, to_params, qn, qnd, terms, gamma = dimensionless_substitution(system)
    p = system.Params.symbols()
    if hasattr(p, "Lc2"):  # the dimensionless arms have a point-mass second link
        point = {p.Lc2: p.L2, p.I2: 0}
        d = Lagrangian(d.q, d.qd, d.T.subs(point), d.V.subs(point), d.B)
    e = system.equations("dimensionless", symbolic=True)
    E = sp.diag(*terms["E"])
    S_inv = sp.diag(*[1 / s for s in terms["S"]])
    Mn = e.mass_matrix(qn).subs(to_params)
    Gn = e.gravity(qn).subs(to_params)
    Cn = (e.bias(qn, qnd) - e.gravity(qn)).subs(to_params)
    Bn = e.input_matrix().subs(to_params)
    return {"M": is_zero(Mn - E * d.mass_matrix * S_inv),
            "Cqd": is_zero(Cn - gamma ** 2 * E * (d.bias - d.gravity)),
            "G": is_zero(Gn - gamma ** 2 * E * d.gravity),
            "B": is_zero(Bn * sp.diag(*terms["s_u"]) - gamma ** 2 * E * d.B)}


# --------------------------------------------------------------------------
# The morph: the limit of the dimensionless form as the growth parameter grows
EPSILON = sp.Symbol("epsilon", positive=True)


def growth_substitution(system: System, family: str):
    """The groups in terms of epsilon ~ 1/P (P = R or L1) under ``family``.

    ball_arc: k7 = R/R_o = 1/epsilon; rotary_pendulum: k2 = l/R = epsilon;
    arms: k2 = L2/L1 = epsilon with, for ``tip`` (L1 - Lc1 = delta L2 and I1 =
    iota m2 L2^2 fixed), k9 = 1 - delta epsilon and k8 = iota epsilon^2, and for
    ``uniform_rod`` k9 = 1/2 and k8 = k1/12.
    """
    k = system.group_symbols("dimensionless")
    if system.name == "ball_arc":
        return {k.k7: 1 / EPSILON}
    if system.name == "rotary_pendulum":
        return {k.k2: EPSILON}
    if family == "tip":
        delta, iota = sp.symbols("delta iota", positive=True)
        return {k.k2: EPSILON, k.k9: 1 - delta * EPSILON, k.k8: iota * EPSILON ** 2}
    return {k.k2: EPSILON, k.k9: sp.Rational(1, 2), k.k8: k.k1 / 12}


def _in_target_coordinates(system: System, family: str):
    """The original's dimensionless M, C q', G, B at the target's coordinates.

    q_original = D q_target with D = diag(target_signs); each row i is also
    multiplied by D_ii (the pendubot's "multiply the bottom row by -1").
    """
    e = system.equations("dimensionless", symbolic=True)
    target = SYSTEMS[system.target]()
    t = target.equations("dimensionless", symbolic=True)
    q = [sp.Symbol(n, real=True) for n in target.dimensionless_coordinates]
    qd = [sp.Symbol(n + "_d", real=True) for n in target.dimensionless_coordinates]
    D = sp.diag(*system.target_signs)
    qo, qdo = list(D * sp.Matrix(q)), list(D * sp.Matrix(qd))
    sub = growth_substitution(system, family)
    parts = {"M": D * e.mass_matrix(qo) * D, "Cqd": D * (e.bias(qo, qdo) - e.gravity(qo)),
             "G": D * e.gravity(qo), "B": D * e.input_matrix()}
    return {n: v.subs(sub) for n, v in parts.items()}, q, qd


def check_morph(system: System, family: str) -> dict[str, bool]:
    """lim (epsilon -> 0) of the dimensionless form equals the code's morphed form,
    and the morphed form equals the target's dimensionless form (with the
    target's mass ratio k1 = lim k1 k9^2 + k8 for the arms)."""
    parts, q, qd = _in_target_coordinates(system, family)
    k = system.group_symbols("dimensionless")
    mass_ratio = {}
    if hasattr(k, "k9"):
        sub = growth_substitution(system, family)
        mass_ratio = {k.k1: sp.limit((k.k1 * k.k9 ** 2 + k.k8).subs(sub), EPSILON, 0)}
    m = system.equations("morphed", symbolic=True)
    morphed = {"M": m.mass_matrix(q), "Cqd": m.bias(q, qd) - m.gravity(q),
               "G": m.gravity(q), "B": m.input_matrix()}
    morphed = {n: v.subs(mass_ratio, simultaneous=True) for n, v in morphed.items()}
    t = SYSTEMS[system.target]().equations("dimensionless", symbolic=True)
    target = {"M": t.mass_matrix(q), "Cqd": t.bias(q, qd) - t.gravity(q),
              "G": t.gravity(q), "B": t.input_matrix()}
    result = {}
    for n, v in parts.items():
        lim = v.applyfunc(lambda a: sp.limit(a, EPSILON, 0))
        result[f"lim {n} = morphed"] = is_zero(lim - morphed[n])
        result[f"morphed {n} = target"] = is_zero(
            morphed[n] - target[n].subs(mass_ratio, simultaneous=True))
    return result


def leading_order(expr, max_order: int = 4):
    """The lowest power p of epsilon in ``expr`` (None where expr -> 0 identically)."""
    if is_zero(expr):
        return None
    for p in range(0, max_order + 1):
        if sp.simplify(sp.limit(expr / EPSILON ** p, EPSILON, 0)) != 0:
            return p
    raise ArithmeticError(f"no nonzero term up to epsilon^{max_order} in {expr}")


def convergence_order(system: System, family: str) -> int:
    """The order p of the vector-field error |qn''(P) - qn''(oo)| ~ P^-p, derived.

    The accelerations M^-1 (B u - C q' - G) differ from their limit by terms of
    the lowest order at which any of M, C q' or G differs from its limit
    (at a generic state and input, no cancellation between them), so p is the
    smallest leading power of epsilon ~ 1/P among those differences.
    """
    parts, _, _ = _in_target_coordinates(system, family)
    orders = []
    for v in parts.values():
        for a in v:
            p = leading_order(a - sp.limit(a, EPSILON, 0))
            if p is not None:
                orders.append(p)
    return min(orders)
