"""The independent symbolic derivation and the symbolic checks of every form the
code implements against it.

Each system states its kinematics and energies (``System.lagrangian``, citing
the thesis's equations); ``systems.lagrange`` turns them into M and C q' + G
by Lagrange's equation (2.2) without ever seeing the hand-written M, C, G.
Checks compare C only through C q', since C itself is not unique.
"""
from __future__ import annotations

import functools

import sympy as sp
from sympy.matrices.normalforms import hermite_normal_form

from .. import cache
from ..systems import System, lookup
from ..systems.base import sympy_backend
from ..systems.lagrange import Lagrangian


def derive(system) -> Lagrangian:
    """Lagrange's equation for ``system`` (a System, its class or its name) from its
    stated kinematics, in symbols; one derivation per system class (the symbols, and so
    the equations, do not depend on the parameters' values), shared by every check."""
    if isinstance(system, str):
        system = lookup(system)
    return _derived(system if isinstance(system, type) else type(system))


@functools.lru_cache(maxsize=None)
def _derived(cls) -> Lagrangian:
    return stored(cls.lagrangian(cls.Params.symbols()))


def _stored_term(name: str):
    """The ``Lagrangian`` term ``name`` read from the on-disk cache, or derived and stored."""
    derive_term = getattr(Lagrangian, name).func

    def term(self):
        key = (self.q, self.qd, self.T, self.V, self.B, self.damping)
        return cache.stored(f"lagrangian.{name}", key, functools.partial(derive_term, self))
    term.__doc__ = getattr(Lagrangian, name).__doc__
    return functools.cached_property(term)


class StoredLagrangian(Lagrangian):
    """A ``Lagrangian`` whose M, G, C and C q' + G are each read from the on-disk cache
    (``morphval.cache``, keyed by q, q', T, V, B and the damping) when first asked for, or
    derived and stored there: one derivation for every process. M is the simplified one:
    a described system's equations are evaluated from it (``mechanism.system``), and the
    Hessian as it comes rounds differently (the report's cross-check errors and the
    cranes' LQR gains moved in their last digits)."""

    mass_matrix = _stored_term("mass_matrix")
    gravity = _stored_term("gravity")
    coriolis_matrix = _stored_term("coriolis_matrix")
    bias = _stored_term("bias")


def stored(lag: Lagrangian) -> StoredLagrangian:
    """``lag`` with its terms shared through the on-disk cache (``StoredLagrangian``)."""
    return StoredLagrangian(lag.q, lag.qd, lag.T, lag.V, lag.B, lag.damping)


# --------------------------------------------------------------------------
# Checks of the code's forms against the derivation
def is_zero(expr) -> bool:
    """True when a sympy expression (or Matrix) vanishes identically: not where it is
    nonzero at a point (``nonzero_somewhere``, cheap either way), and proved by
    ``trig_polynomial_zero`` or, failing that, simplified to zero."""
    items = expr if isinstance(expr, sp.MatrixBase) else [expr]
    return all(not nonzero_somewhere(e) and (
        trig_polynomial_zero(e) or sp.simplify(sp.expand_trig(sp.expand(e))) == 0)
        for e in items)


#: a value above this at a point, evaluated in 30-digit arithmetic, is not roundoff: an
#: identity's residual there is the rounding of its terms, about 1e-30 times the largest,
#: and terms would have to exceed 1e18 to reach it (the points' values lie in (1/3, 14),
#: the checks' powers below 10)
NONZERO = 1e-12


def nonzero_somewhere(e, points: int = 2) -> bool:
    """Whether ``e`` is nonzero at one of ``points`` rational points (each symbol a fixed
    pseudo-random value in (1/3, 14)), evaluated in 30-digit floating point (mpmath, at a
    fixed precision, so as cheap where ``e`` vanishes as elsewhere): a proof that it does
    not vanish identically, and far cheaper than failing to prove or simplify it to zero.
    A point where ``e`` cannot be evaluated (a pole, a function mpmath lacks) proves
    nothing."""
    import random

    import mpmath

    e = sp.sympify(e)
    free = sorted(e.free_symbols, key=str)
    draw = random.Random(len(free))
    with mpmath.workdps(30):
        try:
            f = sp.lambdify(free, e, "mpmath")
        except (NameError, TypeError, SyntaxError):
            return False
        for _ in range(points):
            at = [mpmath.mpf(draw.randint(11, 97)) / draw.randint(7, 31) for _ in free]
            try:
                value = f(*at)
            except (ArithmeticError, NameError, TypeError, ValueError):
                continue
            if mpmath.isfinite(value) and abs(value) > NONZERO:
                return True
    return False


def trig_polynomial_zero(e) -> bool:
    """An exact, fast proof that ``e`` vanishes identically.

    Its sines and cosines are first written in those of a few basis angles t_j: every
    angle a_i of ``e`` is an integer combination a_i = sum_j n_ij t_j (``angle_lattice``),
    so sin a_i and cos a_i are polynomials in the s_j = sin t_j, c_j = cos t_j by the
    addition formulas sin(a +- b) = sin a cos b +- cos a sin b, cos(a +- b) = cos a cos b
    -+ sin a sin b (``sp.expand_trig``), identities for every value of the parameters.
    (A coordinate that was not an integer would leave a sine of a fraction of t_j, which
    the proof declines.) Related angles (the ball on the arc's phi, theta, phi - theta and
    phi again as phi (R + R_o)/(R_o (R/R_o + 1))) so share their variables rather than each
    have its own. ``e`` then vanishes identically if the numerator of its rewritten form
    lies in the ideal of the s_j^2 + c_j^2 - 1, which vanish at every value of the t_j
    (their leading terms being coprime, they are their own Groebner basis, so the
    remainder on division decides membership: Cox, Little & O'Shea, *Ideals, Varieties,
    and Algorithms*, section 2.6). True is a proof; False means only "not shown so" (other
    functions, roots of the trig variables, or angles whose relation is not one of integer
    multiples), where ``sp.simplify`` must decide."""
    e = sp.expand(sp.sympify(e))
    angles = sorted({f.args[0] for f in e.atoms(sp.sin, sp.cos)}, key=sp.default_sort_key)
    multiples, rank = angle_lattice(angles)
    t = [sp.Dummy(f"t{j}") for j in range(rank)]
    s, c = [sp.Dummy(f"s{j}") for j in range(rank)], [sp.Dummy(f"c{j}") for j in range(rank)]
    basis = {f(tj): v for tj, sj, cj in zip(t, s, c) for f, v in ((sp.sin, sj), (sp.cos, cj))}
    rewrite = {f(a): sp.expand_trig(f(sum(n * tj for n, tj in zip(row, t)))).xreplace(basis)
               for a, row in zip(angles, multiples) for f in (sp.sin, sp.cos)}
    e = sp.expand(sp.numer(sp.together(e.xreplace(rewrite))))
    if e == 0:
        return True
    trig = set(s + c)
    if not angles or e.atoms(sp.Function) or any(
            not p.exp.is_Integer for p in e.atoms(sp.Pow) if p.base.free_symbols & trig):
        return False
    gens = [*s, *c, *sorted(e.free_symbols - trig, key=str)]
    ideal = [si ** 2 + ci ** 2 - 1 for si, ci in zip(s, c)]
    return sp.reduced(e, ideal, *gens, order="lex")[1] == 0


def angle_lattice(angles) -> tuple[list[list], int]:
    """Integer coordinates of ``angles`` on a basis of the lattice they span: rows n_i
    with a_i = sum_j n_ij t_j for r linearly independent t_j, and r.

    Over a common denominator D the angles' numerators a_i D are rational combinations of
    their terms (products of symbols, a term with an irrational factor counted whole); the
    integer lattice those vectors span has a basis, the columns of its Hermite normal form
    (Cohen, *A Course in Computational Algebraic Number Theory*, algorithm 2.4.5), on which
    each a_i has integer coordinates: R phi/(R + R_o), R_o phi/(R + R_o) and phi are (1, 0),
    (0, 1) and (1, 1); phi and 2 phi are 1 and 2 on the basis phi."""
    if not angles:
        return [], 0
    parts = [sp.fraction(sp.together(a)) for a in angles]
    common = functools.reduce(sp.lcm, [d for _, d in parts])
    vectors = [_rational_terms(sp.expand(n * sp.cancel(common / d))) for n, d in parts]
    terms = sorted(set().union(*vectors), key=sp.default_sort_key)
    scale = functools.reduce(sp.ilcm, [x.q for v in vectors for x in v.values()], 1)
    A = sp.Matrix(len(terms), len(angles), lambda k, i: vectors[i].get(terms[k], 0) * scale)
    W = hermite_normal_form(A)
    coordinates = W.gauss_jordan_solve(A)[0]
    return [list(coordinates[:, i]) for i in range(len(angles))], W.cols


def _rational_terms(p) -> dict:
    """The sum ``p`` as {term: rational coefficient} (a term whose coefficient is not
    rational, a float's, counted whole with coefficient 1)."""
    out: dict = {}
    for term in sp.Add.make_args(p):
        coefficient, rest = term.as_coeff_Mul()
        if not coefficient.is_Rational:
            coefficient, rest = sp.S.One, term
        out[rest] = out.get(rest, 0) + coefficient
    return out


def damped_bias(d: Lagrangian):
    """C q' + G of ``d`` plus its dampers' D q' (the bias a System states: MuJoCo's bias
    less its passive force, ``system``'s C holding D)."""
    return d.bias if d.damping is None else d.bias + d.damping * sp.Matrix(d.qd)


def check_full(system: System) -> dict[str, bool]:
    """The code's full M, C q' + G (with D q' where the joints are damped), G and B
    against Lagrange's equation."""
    d = derive(system)
    e = system.equations("full", symbolic=True)
    return {"M": is_zero(e.mass_matrix(d.q) - d.mass_matrix),
            "Cqd+G": is_zero(e.bias(d.q, d.qd) - damped_bias(d)),
            "G": is_zero(e.gravity(d.q) - d.gravity),
            "B": is_zero(e.input_matrix() - d.B)}


def dimensionless_substitution(system: System):
    """(groups -> parameters, dimensionless state -> dimensional) for ``system``."""
    d = derive(system)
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
    """The code's dimensionless form is the derived full one rescaled (module docstring of
    base): each of ``dimensionless_differences`` vanishes."""
    return {n: is_zero(v) for n, v in dimensionless_differences(system).items()}


def dimensionless_differences(system: System) -> dict[str, sp.Matrix]:
    """The code's dimensionless M, C q', G and B less the derived full form rescaled:

    M_n = E M S^-1, C_n qn' qn' = gamma^2 E (C q' q'), G_n = gamma^2 E G,
    B_n s_u = gamma^2 E B: exact identities in the parameters, so each difference is 0.
    """
    d, k, to_params, qn, qnd, terms, gamma = dimensionless_substitution(system)
    p = system.Params.symbols()
    assumed = system.dimensionless_assumptions(p)  # e.g. the arms' point-mass second link
    M = d.mass_matrix
    if assumed:  # derived anew, M as the Hessian comes (the proofs need no simplify of it)
        d = Lagrangian(d.q, d.qd, d.T.subs(assumed), d.V.subs(assumed), d.B)
        M = d.unsimplified_mass_matrix
    e = system.equations("dimensionless", symbolic=True)
    E = sp.diag(*terms["E"])
    S_inv = sp.diag(*[1 / s for s in terms["S"]])
    Mn = e.mass_matrix(qn).subs(to_params)
    Gn = e.gravity(qn).subs(to_params)
    Cn = (e.bias(qn, qnd) - e.gravity(qn)).subs(to_params)
    Bn = e.input_matrix().subs(to_params)
    return {"M": Mn - E * M * S_inv,
            "Cqd": Cn - gamma ** 2 * E * (damped_bias(d) - d.gravity),
            "G": Gn - gamma ** 2 * E * d.gravity,
            "B": Bn * sp.diag(*terms["s_u"]) - gamma ** 2 * E * d.B}


# --------------------------------------------------------------------------
# The morph: the limit of the dimensionless form as the growth parameter grows
EPSILON = sp.Symbol("epsilon", positive=True)


def growth_substitution(system: System, family: str):
    """The groups in terms of epsilon ~ 1/P (P = R or L1) under ``family``
    (``GrowthFamily.substitution``)."""
    return system.growth_substitution(family, system.group_symbols("dimensionless"), EPSILON)


def _in_target_coordinates(system: System, family: str):
    """The original's dimensionless M, C q', G, B at the target's coordinates.

    q_original = D q_target with D = diag(target_signs); each row i is also
    multiplied by D_ii (the pendubot's "multiply the bottom row by -1").
    """
    e = system.equations("dimensionless", symbolic=True)
    target = system.target()
    q = [sp.Symbol(n, real=True) for n in target.dimensionless_coordinates]
    qd = [sp.Symbol(n + "_d", real=True) for n in target.dimensionless_coordinates]
    D = sp.diag(*system.target_signs)
    qo, qdo = list(D * sp.Matrix(q)), list(D * sp.Matrix(qd))
    sub = growth_substitution(system, family)
    parts = {"M": D * e.mass_matrix(qo) * D, "Cqd": D * (e.bias(qo, qdo) - e.gravity(qo)),
             "G": D * e.gravity(qo), "B": D * e.input_matrix()}
    return {n: v.subs(sub) for n, v in parts.items()}, q, qd


def first_order_parts(system: System, family: str) -> tuple[dict, list, list]:
    """The epsilon^0 and epsilon^1 coefficients of the original's dimensionless M, C q',
    G and B in the target's coordinates (``_in_target_coordinates``): {name: (limit,
    first-order part)}, with the target's coordinate and rate symbols. The groups are
    those of the growth family's ``substitution``; where a part has no O(epsilon) term
    (the rotary pendulum's, whose difference starts at epsilon^2) its first-order part is
    zero."""
    parts, q, qd = _in_target_coordinates(system, family)

    def coefficients(a):
        series = sp.series(a, EPSILON, 0, 2).removeO()
        return series.coeff(EPSILON, 0), series.coeff(EPSILON, 1)

    out = {}
    for name, matrix in parts.items():
        pairs = [coefficients(a) for a in matrix]
        shape = matrix.shape
        out[name] = (sp.Matrix(*shape, [p[0] for p in pairs]),
                     sp.Matrix(*shape, [p[1] for p in pairs]))
    return out, q, qd


def check_morph(system: System, family: str) -> dict[str, bool]:
    """lim (epsilon -> 0) of the dimensionless form equals the code's morphed form,
    and the morphed form equals the target's dimensionless form (with the
    target's groups the limits ``System.morphed_values`` gives, such as the arms'
    mass ratio k1 = lim k1 k9^2 + k8)."""
    parts, q, qd = _in_target_coordinates(system, family)
    k = system.group_symbols("dimensionless")
    sub = growth_substitution(system, family)
    mass_ratio = {s: limit(v.subs(sub)) for s, v in system.morphed_values(k, family).items()}
    m = system.equations("morphed", symbolic=True)
    morphed = {"M": m.mass_matrix(q), "Cqd": m.bias(q, qd) - m.gravity(q),
               "G": m.gravity(q), "B": m.input_matrix()}
    morphed = {n: v.subs(mass_ratio, simultaneous=True) for n, v in morphed.items()}
    t = system.target().equations("dimensionless", symbolic=True)
    target = {"M": t.mass_matrix(q), "Cqd": t.bias(q, qd) - t.gravity(q),
              "G": t.gravity(q), "B": t.input_matrix()}
    result = {}
    for n, v in parts.items():
        lim = v.applyfunc(limit)
        result[f"lim {n} = morphed"] = is_zero(lim - morphed[n])
        result[f"morphed {n} = target"] = is_zero(
            morphed[n] - target[n].subs(mass_ratio, simultaneous=True))
    return result


def laurent_coefficients(expr) -> dict | None:
    """{k: c_k} with ``expr`` = sum_k c_k epsilon^k where ``expr`` is a Laurent polynomial in
    epsilon (expanded, every term c epsilon^k with c free of epsilon and k an integer: the
    growth families' groups are such, a sine of an angle that grows is not); else None."""
    out: dict = {}
    for term in sp.Add.make_args(sp.expand(expr)):
        c, k = term.as_coeff_exponent(EPSILON)
        if c.has(EPSILON) or not k.is_Integer:
            return None
        out[int(k)] = out.get(int(k), 0) + c
    return out


def expansion(expr, order: int) -> dict | None:
    """{k: c_k} for k <= ``order`` with ``expr`` = sum_k c_k epsilon^k + O(epsilon^(order + 1)):
    ``laurent_coefficients`` of ``expr``, or of sympy's ``series`` of it where it is no
    Laurent polynomial (a sine of an angle that grows); None where neither has that form."""
    c = laurent_coefficients(expr)
    if c is None:
        c = laurent_coefficients(sp.series(expr, EPSILON, 0, order + 1).removeO())
    return None if c is None else {k: v for k, v in c.items() if k <= order}


def limit(expr):
    """lim (epsilon -> 0+) of ``expr``: the epsilon^0 coefficient of its ``expansion`` if
    the negative powers' vanish (sympy's ``limit`` took up to a second an entry), else
    sympy's ``limit``."""
    c = expansion(expr, 0)
    if c is None or not all(is_zero(v) for k, v in c.items() if k < 0):
        return sp.limit(expr, EPSILON, 0)
    return c.get(0, sp.S.Zero)


def leading_order(expr, max_order: int = 4):
    """The lowest power p of epsilon in ``expr`` (None where expr -> 0 identically): the
    first p at which lim expr / epsilon^p is not ``is_zero`` (nonzero at a point, mostly,
    rather than simplified), that is the lowest k <= p in expr's ``expansion`` to epsilon^p
    whose coefficient is not ``is_zero`` (p = 0 for a negative k: the limit is infinite);
    sympy's limits where expr has no such expansion."""
    if is_zero(expr):
        return None
    laurent = laurent_coefficients(expr)
    if laurent is not None:  # every power at once
        powers = [k for k, v in laurent.items() if k <= max_order and not is_zero(v)]
        if powers:
            return max(min(powers), 0)
    else:
        for p in range(0, max_order + 1):
            c = expansion(expr, p)
            if c is None:
                if not is_zero(sp.limit(expr / EPSILON ** p, EPSILON, 0)):
                    return p
            elif any(not is_zero(v) for v in c.values()):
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
            p = leading_order(a - limit(a))
            if p is not None:
                orders.append(p)
    return min(orders)
