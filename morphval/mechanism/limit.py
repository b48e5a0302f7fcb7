"""The morph found: the limit of a Lagrangian's dimensionless equations as a size P grows.

Chapters 3-6 of the thesis morph each system by hand: the ball and arc to the ball
and beam as R grows (section 3.3), the rotary pendulum (4.3), the pendubot (5.1.4)
and the two-link arm (6.4) to the cart-pole as R or L1 grows. Each time a hinge
whose lever grows is traded for an arc length (rho = (R + R_o) phi / R_o, phi R/l,
-dq1 L1/L2, dq1 L1/L2: Tables 3.1, 4.1, 5.1, 6.1) and the limit is read off the
dimensionless equations; section 7.1 states the sufficient conditions: (1) the
coordinates and velocities morph, (2) the mass matrix morphs, (3) the potential
energy morphs. ``morph`` does this for any Lagrangian:

1. Make it dimensionless (``dimensions.dimensionless``); epsilon = L_ref / P = 1/pi_P,
   and the ``Family`` writes every other group as a function of epsilon.
2. A hinge angle whose diagonal mass-matrix entry at q* grows like P^2 (its lever
   grows: a link of length P, a ball's angle on an arc of radius P, a rotary arm of
   length P) becomes rho = sign P (q - q*) / L_ref, that is q = q* + sign epsilon rho;
   the other coordinates are kept. q* is an equilibrium of the grown lever: a
   point where V's most divergent part is stationary. ``limits`` derives the
   limit at every one (the lever upright and hanging, and any other), the
   maximum first: the lever against gravity (q1* = pi for the pendubot, pi/2 for
   the two-link arm, phi* = 0 on the arc), which ``morph`` takes; where V does
   not depend on q (the rotary arm) every q* is equivalent and 0 is taken.
   ``verify`` tells which equilibrium a stated target is the limit at.
   The sign is +1 unless given: +X is not defined by T and V (a planar mechanism
   and its mirror image have the same Lagrangian), so ``morph_mechanism`` takes it
   from the geometry, rho increasing along +X at q*.
3. T and V in the new coordinates are expanded in epsilon (``laurent``) and
   Lagrange's equation (``lagrange.Lagrangian``) gives M, C q', G, B; a row of a
   morphed coordinate is the original row times sign epsilon (virtual work), and
   an input acting on morphed coordinates only, a torque tau on a lever of length P,
   is replaced by the force along rho, F = sign tau / P (F_n = sign epsilon u_n).
   The limit is the epsilon^0 coefficient; V's divergent part, where it does not
   depend on the coordinates, is a constant and dropped.
4. The convergence order p is the smallest power of epsilon in which M, C q', G or
   B (or the damping, where there is one) differs from its limit (cf.
   ``checks.derivation.convergence_order``).
5. The three sufficient conditions, each a ``Condition`` (holds, reason).
6. The target's masses: lim M_rho,rho is the mass moving with rho; less the masses
   of what rides on the cart (the terms sharing a symbol with the other rows of M),
   it is the mass the lever leaves behind as a cart (the pendubot's k1 for the
   ``tip`` family, k1/3 for ``uniform_rod``: section 5.1.4 and the README).

``target_mechanism`` then writes the limit as a described ``Mechanism``: the grown
hinge replaced by a slide carrying that cart.

Expansions: T and V are Laurent polynomials in epsilon but for the trigonometric
functions of q* + sign epsilon rho, which are replaced by Taylor polynomials of the
order that makes every coefficient up to epsilon^MAX_ORDER exact, so no call to
sympy's ``limit`` or ``series`` is needed (``series`` is the fallback for anything
else).
"""
from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

from ..errors import InputError, choice
from ..systems.lagrange import Lagrangian, Polynomials, _absolute, coordinates
from .dimensions import (Dimensionless, _sines_lowered, dimensionless, in_groups, pi_groups,
                         trig_normal, trig_normal_element)

#: the highest power of epsilon kept: orders are found up to it
MAX_ORDER = 4
#: random states and groups at which the limit's M is tested positive definite
PD_SAMPLES = 20


@functools.lru_cache(maxsize=1)
def epsilon():
    """epsilon = L_ref / P, the symbol every expansion is in."""
    import sympy as sp

    return sp.Symbol("epsilon", positive=True)


# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Family:
    """How the other parameters change as ``parameter`` P grows.

    ``rules``: parameter -> its new value, an expression (string) of P, the other
    parameters and the ``held`` quantities; ``held``: name -> (unit, definition),
    a quantity held fixed, defined from the original parameters (the pendubot's
    ``tip`` holds e1 = L1 - Lc1). Every parameter without a rule is held.
    """

    name: str
    parameter: str
    rules: dict = field(default_factory=dict)
    held: dict = field(default_factory=dict)
    doc: str = ""

    @classmethod
    def hold(cls, parameter: str, name: str = "fixed", doc: str = "") -> "Family":
        """P grows, everything else held."""
        return cls(name, parameter, doc=doc or f"{parameter} grows, every other parameter held")

    def grow(self, values: dict, P) -> dict:
        """The parameter values at P: held quantities from ``values``, P set, rules applied
        (a rule sees P's new value and the other parameters' current ones)."""
        import sympy as sp

        from .description import expression

        choice(f"family {self.name!r}: parameter", self.parameter, list(values))
        sym = {n: sp.Symbol(n, real=True) for n in [*values, *self.held]}
        now = {sym[n]: v for n, v in values.items()}
        held = {sym[h]: float(expression(d, sym, f"held {h}").xreplace(now))
                for h, (_, d) in self.held.items()}
        env = {**now, sym[self.parameter]: P, **held}
        out = {**values, self.parameter: float(P)}
        for p, rule in self.rules.items():
            out[p] = float(expression(rule, sym, f"rule {p}").xreplace(env))
        return out


def family_of(system, family: str | None = None) -> Family:
    """A System's growth family (``systems.base.GrowthFamily``: its ``rules`` and ``held``)
    as a ``Family`` of its growth parameter."""
    f = system.growth_family(family)
    return Family(f.name, system.growth_parameter, dict(f.rules), dict(f.held), f.doc)


@dataclass(frozen=True)
class Coordinate:
    """A coordinate of the limit: ``original`` - ``star`` = ``scale`` x ``name``.

    A morphed hinge: ``star`` its q*, ``scale`` = sign L_ref / P (rad per unit rho);
    a kept coordinate: ``star`` None, ``scale`` its dimensionless unit (L_ref or 1).
    """

    original: str
    name: str
    star: object
    sign: int
    scale: object

    @property
    def morphed(self) -> bool:
        return self.star is not None


@dataclass(frozen=True)
class Condition:
    """One of section 7.1's sufficient conditions: whether it holds, and why."""

    holds: bool
    reason: str


@dataclass(frozen=True)
class CartMass:
    """What a morphed hinge's lever leaves behind: ``mass`` = lim M_rho,rho m_ref less the
    ``carried`` masses (in the parameters), ``ratio`` = mass / m_ref (in the groups)."""

    coordinate: str
    mass: object
    ratio: object
    carried: object


@dataclass(frozen=True)
class Limit:
    """The morph of a Lagrangian under a family (module docstring).

    ``coordinates``: the limit's (``Coordinate``), with symbols ``q``, ``qd``;
    ``inputs``: F_n = factor x u_n per input; ``T``, ``V``: the limit's dimensionless
    Lagrangian; ``mass_matrix``, ``coriolis`` (C q'), ``gravity``, ``input_matrix``
    (and ``damping``): the limit equations, an infinite entry where one diverges;
    ``order``: p in error ~ P^-p (None: no difference up to epsilon^MAX_ORDER, or
    no limit); ``conditions``: ``coordinates``, ``mass_matrix``, ``potential``;
    ``growth``: the family in the groups (group symbol -> its value in epsilon).
    """

    family: Family
    parameter: str
    repeating: tuple
    groups: tuple
    held: tuple
    coordinates: tuple
    q: tuple
    qd: tuple
    inputs: tuple
    T: object
    V: object
    mass_matrix: object
    coriolis: object
    gravity: object
    input_matrix: object
    damping: object
    order: int | None
    conditions: dict
    cart_masses: tuple
    dimensionless: Dimensionless
    growth: dict = field(default_factory=dict)

    @property
    def morphs(self) -> bool:
        return all(c.holds for c in self.conditions.values())

    @property
    def star(self) -> dict:
        """The equilibrium: {original coordinate: q*} of the morphed hinges."""
        return {c.original: c.star for c in self.coordinates if c.morphed}

    def asdict(self) -> dict:
        """A JSON-able summary: expressions as strings."""
        s = as_text
        return {
            "family": {"name": self.family.name, "parameter": self.family.parameter,
                       "rules": dict(self.family.rules),
                       "held": {k: list(v) for k, v in self.family.held.items()},
                       "doc": self.family.doc},
            "parameter": self.parameter, "repeating": list(self.repeating),
            "groups": [{"name": g.name, "ratio": g.ratio, "parameter": g.parameter,
                        "exponents": [s(e) for e in g.exponents]} for g in self.groups + self.held],
            "coordinates": [{"original": c.original, "name": c.name,
                             "star": None if c.star is None else s(c.star), "sign": c.sign,
                             "scale": s(c.scale)} for c in self.coordinates],
            "inputs": [s(f) for f in self.inputs],
            "T": s(self.T), "V": s(self.V),
            "equations": {k: s(getattr(self, k)) for k in
                          ("mass_matrix", "coriolis", "gravity", "input_matrix", "damping")},
            "order": self.order,
            "conditions": {k: dataclasses.asdict(c) for k, c in self.conditions.items()},
            "cart_masses": [{"coordinate": c.coordinate, "mass": s(c.mass), "ratio": s(c.ratio),
                             "carried": s(c.carried)} for c in self.cart_masses]}

    def latex(self) -> str:
        """The limit equations M q'' + C q' + G = B u (LaTeX), in the limit's coordinates."""
        import sympy as sp

        q = sp.latex(sp.Matrix(self.q))
        return (rf"{sp.latex(self.mass_matrix)} \ddot{{q}} + {sp.latex(self.coriolis)} + "
                rf"{sp.latex(self.gravity)} = {sp.latex(self.input_matrix)} u, \quad q = {q}")


def as_text(x):
    import sympy as sp

    if x is None:
        return None
    if isinstance(x, sp.MatrixBase):
        return [[sp.sstr(v) for v in row] for row in x.tolist()]
    return sp.sstr(x)


# --------------------------------------------------------------------------
# Expansions in epsilon
def _is_zero(c) -> bool:
    """c == 0: its ``trig_normal`` form is 0, or it vanishes at a random point and simplifies
    to 0 (a canonical form is decisive for polynomials in sines and cosines). The form
    and the value at the point are computed in the ring of c's atoms
    (``lagrange.Polynomials``)."""
    import numpy as np
    import sympy as sp

    c = sp.sympify(c)
    ring = Polynomials([c])
    p = ring.element(c)
    if _absolute(ring, p):
        normal = trig_normal(ring.expr(p))
        ring = Polynomials([normal])
        p = ring.element(normal)
    else:
        p = _sines_lowered(ring, p)
    if not p:
        return True
    used = {k for monom in p.monoms() for k, n in enumerate(monom) if n}
    free = set().union(*(ring.expanded[k].free_symbols for k in used))
    rng = np.random.default_rng(0)
    point = {s: sp.Float(rng.uniform(0.5, 2.0)) for s in sorted(free, key=str)}
    if abs(ring.value(p, point)) > 1e-9:
        return False
    return sp.simplify(ring.expr(p)) == 0


def _powers(ring: Polynomials, p, free=()):
    """{k: c_k} of an element ``p`` of ``ring`` that is a Laurent polynomial in epsilon
    (epsilon and its inverse atoms of ``ring``), the c_k elements; None if epsilon is in
    another atom ``p`` has (besides those of ``free``, left as they are)."""
    eps = epsilon()
    used = {k for monom in p.monoms() for k, e in enumerate(monom) if e}
    i, j = ring.index.get(eps), ring.index.get(1 / eps)
    if any(eps in ring.gens[k].free_symbols for k in used - {i, j}
           if ring.gens[k] not in free):
        return None
    out = {}
    for monom, coeff in p.items():
        k = (monom[i] if i is not None else 0) - (monom[j] if j is not None else 0)
        rest = tuple(0 if m in (i, j) else e for m, e in enumerate(monom))
        terms = out.setdefault(k, {})
        terms[rest] = terms.get(rest, 0) + coeff
    return {k: ring.ring(terms) for k, terms in out.items()}


def _taylor(f, n: int):
    """sin or cos of a + b epsilon with sin(b eps), cos(b eps) as Taylor polynomials to eps^n."""
    import sympy as sp

    eps = epsilon()
    arg = f.args[0]
    a, x = arg.subs(eps, 0), sp.diff(arg, eps) * eps
    S = sum((-1) ** (k // 2) * x ** k / sp.factorial(k) for k in range(1, n + 1, 2))
    C = sum((-1) ** (k // 2) * x ** k / sp.factorial(k) for k in range(0, n + 1, 2))
    if isinstance(f, sp.sin):
        return sp.sin(a) * C + sp.cos(a) * S
    return sp.cos(a) * C - sp.sin(a) * S


def laurent(expr, upto: int = MAX_ORDER) -> dict:
    """{k: c_k} with expr = sum_k c_k epsilon^k + O(epsilon^(upto + 1)), every c_k exact
    (in ``trig_normal`` form).

    sin and cos of an argument linear in epsilon become Taylor polynomials deep
    enough for the most negative power outside them (module docstring); anything
    else falls back to sympy's ``series``. The expansion and the collection by powers
    of epsilon are the arithmetic of the ring of the atoms (``lagrange.Polynomials``).
    """
    import sympy as sp

    eps = epsilon()
    expr = sp.sympify(expr)
    trig = [f for f in expr.atoms(sp.sin, sp.cos) if eps in f.free_symbols]
    ring = Polynomials([expr])
    plain = _powers(ring, ring.element(expr), trig)
    if plain is None or any(sp.diff(f.args[0], eps, 2) != 0 for f in trig):
        expr = sp.series(expr, eps, 0, upto + 1).removeO()
        ring = Polynomials([expr])
        out = _powers(ring, ring.element(expr))
    else:
        n = max(upto - min(plain, default=0), 0)
        taylor = {f: _taylor(f, n) for f in trig}
        ring = Polynomials([expr, *taylor.values()])
        images = {f: ring.element(x) for f, x in taylor.items()}
        out = _powers(ring, ring.element(expr, images))
    if out is None:
        raise InputError("family", f"the equations are no Laurent series in epsilon: {expr}")
    out = {k: trig_normal_element(ring, c) for k, c in out.items() if k <= upto}
    return {k: c for k, c in out.items() if c != 0}


def _lead(expr):
    """The lowest power of epsilon with a nonzero coefficient (None: expr is 0 to MAX_ORDER)."""
    return min((k for k, c in laurent(expr).items() if not _is_zero(c)), default=None)


def _truncate(expr):
    """expr to O(epsilon^MAX_ORDER), as a Laurent polynomial."""
    eps = epsilon()
    return sum((c * eps ** k for k, c in laurent(expr).items()), 0)


# --------------------------------------------------------------------------
# Step 1: the family in the groups
def _held(dim: Dimensionless, family: Family):
    """The held quantities' groups pi_h = h / (its repeating monomial), the substitution
    h -> pi_h x monomial, and the held symbols."""
    import sympy as sp

    for h in family.held:
        if h in dim.names:
            raise InputError(f"family {family.name!r}: held {h!r}", "clashes with a parameter")
    sym = {h: sp.Symbol(h, real=True) for h in family.held}
    pairs = list(dim.parameters) + [(h, unit) for h, (unit, _) in family.held.items()]
    groups = tuple(g for g in pi_groups(pairs, dim.repeating, symbols={**dim.symbols, **sym})
                   if g.parameter in sym)
    return groups, {sym[g.parameter]: g.symbol * sym[g.parameter] / g.expression for g in groups}, sym


def _growth(dim: Dimensionless, family: Family):
    """The family in the groups (module docstring, step 1): (group symbol -> its value in
    epsilon, the held groups, held group symbol -> its definition in the groups)."""
    from . import units
    from .description import expression

    if not isinstance(family, Family):
        raise InputError("family", f"must be a Family, got {family!r}")
    w = f"family {family.name!r}"
    P = choice(f"{w}: parameter", family.parameter, dim.names)
    if P in dim.repeating:
        raise InputError(f"{w}: parameter", f"{P} is a repeating variable; it cannot grow")
    if units.parse_unit(P, dict(dim.parameters)[P]).dimensionality != units.kind_dimension("length"):
        raise InputError(f"{w}: parameter", f"{P} must be a length (epsilon = L_ref/{P})")
    group = {g.parameter: g for g in dim.groups}
    held, held_sub, held_sym = _held(dim, family)
    sub = {**dim.substitution, **held_sub}
    reference = [dim.symbols[r] for r in dim.repeating]
    definitions = {}
    for g in held:
        h = g.parameter
        value = expression(family.held[h][1], dim.symbols, f"{w}: held {h}")
        definitions[g.symbol] = in_groups(value * g.expression / held_sym[h], sub, reference,
                                          f"{w}: held {h} (unit {family.held[h][0]})")
    growth = {group[P].symbol: 1 / epsilon()}
    for p, rule in family.rules.items():
        choice(f"{w}: rule", p, [n for n in dim.names if n != P and n not in dim.repeating])
        value = expression(rule, {**dim.symbols, **held_sym}, f"{w}: rule {p}")
        pi_p = in_groups(value * group[p].expression / dim.symbols[p], sub, reference,
                         f"{w}: rule {p}")
        growth[group[p].symbol] = pi_p.xreplace({group[P].symbol: 1 / epsilon()})
    return growth, held, definitions


# --------------------------------------------------------------------------
# Step 2: which coordinates morph, about which q*
def _stationary(V, q, i: int) -> tuple:
    """Every q_i* in (-pi, pi] where V's most divergent q_i-dependent part is stationary,
    the others at 0: the largest value of that part (the lever against gravity) first,
    then by angle; (0,) if no divergent part depends on q_i."""
    import sympy as sp

    qi = q[i]
    v = laurent(V.xreplace({qj: 0 for j, qj in enumerate(q) if j != i}))
    divergent = [k for k, c in sorted(v.items()) if k < 0 and not _is_zero(sp.diff(c, qi))]
    if not divergent:
        return (sp.Integer(0),)
    lead = v[divergent[0]]
    slope = sp.diff(lead, qi)
    found = sp.solveset(slope, qi, sp.Interval.Lopen(-sp.pi, sp.pi))
    if not isinstance(found, sp.FiniteSet):
        try:
            found = sp.solve(slope, qi)
        except NotImplementedError:
            raise InputError("star", f"cannot find where the lever of {qi} is at rest; "
                                     "give star") from None
    candidates = list(dict.fromkeys(_wrap(c) for c in found if c.is_real is not False))
    if not candidates:
        raise InputError("star", f"the lever of {qi} is nowhere at rest ({sp.sstr(slope)} "
                                 "has no real root); give star")
    unit = {s: 1 for s in lead.free_symbols - {qi}}
    value = {c: float(lead.subs(qi, c).xreplace(unit)) for c in candidates}
    order = {c: float(c.xreplace(unit)) for c in candidates}
    return tuple(sorted(candidates, key=lambda c: (-value[c], order[c])))


def _wrap(angle):
    """A numeric angle in (-pi, pi]."""
    import sympy as sp

    return angle - 2 * sp.pi * sp.ceiling((angle - sp.pi) / (2 * sp.pi)) if angle.is_number else angle


def _sign(sign, name: str, star) -> int:
    if sign is None:
        return 1
    s = sign(name, star) if callable(sign) else sign.get(name, 1)
    if s not in (1, -1):
        raise InputError(f"sign of {name}", f"must be +1 or -1, got {s!r}")
    return int(s)


def _equilibria(dim: Dimensionless, M, V, star):
    """([{index: q*} of the hinges that morph, one per equilibrium], the lengths whose M
    entry grows like P^2), M and V the grown dimensionless ones. An equilibrium is a
    choice of q* per growing hinge among its ``_stationary`` ones (``star`` fixes those it
    names); a hinge morphs there if its M entry still grows like P^2 at q*."""
    import itertools

    import sympy as sp

    q, names = dim.q, dim.coordinates
    star = dict(star or {})
    for n in star:
        choice("star", n, names)
    growing = [i for i in range(len(q)) if (_lead(M[i, i]) or 0) <= -2]
    lengths = [i for i in growing if dim.coordinate_units[i] == "m"]
    hinges = [i for i in growing if i not in lengths]
    for n in star:
        if names.index(n) not in hinges:
            levers = ", ".join(names[i] for i in hinges) or "none"
            raise InputError("star", f"{n} has no growing lever; only {levers} do")
    choices = [(sp.sympify(star[names[i]]),) if names[i] in star else _stationary(V, q, i)
               for i in hinges]
    out = []
    for stars in itertools.product(*choices):
        at = dict(zip((q[i] for i in hinges), stars))
        out.append({i: s for i, s in zip(hinges, stars)
                    if (_lead(M[i, i].xreplace(at)) or 0) <= -2})
    return out, lengths


# --------------------------------------------------------------------------
# Step 3: the equations in the new coordinates, expanded
def _coordinates(dim: Dimensionless, stars: dict, sign, parameter: str):
    """The limit's ``Coordinate``s and symbols, and the substitution into the old ones."""
    eps = epsilon()
    if isinstance(sign, dict):
        for n in sign:
            choice("sign", n, dim.coordinates)
    L, P = dim.reference["length"], dim.symbols[parameter]
    new = {i: ("rho" if len(stars) == 1 else f"rho_{dim.coordinates[i]}") for i in stars}
    rho, rho_d = coordinates(*new.values())
    out, q, qd, sub = [], [], [], {}
    for i, (name, qi, vi) in enumerate(zip(dim.coordinates, dim.q, dim.qd)):
        if i in stars:
            k = list(new).index(i)
            s = _sign(sign, name, stars[i])
            out.append(Coordinate(name, new[i], stars[i], s, s * L / P))
            q.append(rho[k])
            qd.append(rho_d[k])
            sub.update({qi: stars[i] + s * eps * rho[k], vi: s * eps * rho_d[k]})
        else:
            out.append(Coordinate(name, str(qi), None, 1, dim.coordinate_scales[i]))
            q.append(qi)
            qd.append(vi)
    return tuple(out), q, qd, sub


def _inputs(B, coords):
    """B with the morphed rows times sign epsilon and each input acting on morphed rows
    only made the force along rho (F_n = sign epsilon u_n); and those factors."""
    import sympy as sp

    eps = epsilon()
    J = sp.diag(*[c.sign * eps if c.morphed else 1 for c in coords])
    B = J * B
    factors = []
    for j in range(B.shape[1]):
        rows = [i for i in range(B.shape[0]) if B[i, j] != 0]
        morphed = rows and all(coords[i].morphed for i in rows)
        factors.append(coords[rows[0]].sign * eps if morphed else sp.Integer(1))
    return B * sp.diag(*[1 / f for f in factors]), J, tuple(factors)


def _expanded(dim: Dimensionless, growth: dict, coords, q, qd, sub):
    """(the Lagrangian in the new coordinates, T and V to O(epsilon^MAX_ORDER), V's
    dropped divergent constant, the input factors)."""
    eps = epsilon()
    B, J, factors = _inputs(dim.input_matrix.xreplace(growth), coords)
    damping = dim.lagrangian.damping
    if damping is not None:  # -D q' in the new rates, rows as B's
        damping = (J * damping.xreplace(growth).xreplace(sub) * J).applyfunc(_truncate)
    V = laurent(dim.V.xreplace(growth).xreplace(sub))
    state = set(q) | set(qd)
    constant = sum((c * eps ** k for k, c in V.items() if k < 0 and not c.free_symbols & state), 0)
    V = sum((c * eps ** k for k, c in V.items()), 0) - constant
    T = _truncate(dim.T.xreplace(growth).xreplace(sub))
    return Lagrangian(q, qd, T, V, B, damping, tidy=False), constant, factors


def _split(matrix):
    """(limit, {entry: divergent lead power}, lowest positive power of a nonzero difference)."""
    import sympy as sp

    limit, divergent, orders = sp.zeros(*matrix.shape), {}, []
    for idx in range(len(matrix)):
        powers = {k: c for k, c in laurent(matrix[idx]).items() if not _is_zero(c)}
        negative = [k for k in powers if k < 0]
        if negative:
            divergent[divmod(idx, matrix.shape[1])] = min(negative)
            limit[idx] = sp.oo
            continue
        limit[idx] = powers.get(0, sp.Integer(0))
        orders += [k for k in powers if k > 0]
    return limit, divergent, min(orders, default=None)


# --------------------------------------------------------------------------
# Step 5: the sufficient conditions
def _positive_definite(M, state, seed: int = 0) -> bool:
    """M positive definite at PD_SAMPLES random states (in [-3, 3]) and positive group
    values (log-uniform in [1/2, 2])."""
    import numpy as np
    import sympy as sp

    symbols = sorted(M.free_symbols, key=str)
    f = sp.lambdify(symbols, M, "numpy")
    rng = np.random.default_rng(seed)
    for _ in range(PD_SAMPLES):
        values = [rng.uniform(-3, 3) if s in state else math.exp(rng.uniform(-0.7, 0.7))
                  for s in symbols]
        if np.linalg.eigvalsh(np.asarray(f(*values), dtype=float)).min() <= 0:
            return False
    return True


def _conditions(coords, lengths, dim, M0, M_div, G_div, V_divergent, state) -> dict:
    """Section 7.1's three conditions, each with its reason (module docstring, step 5)."""
    import sympy as sp

    morphed = [c for c in coords if c.morphed]
    if lengths:
        names = ", ".join(dim.coordinates[i] for i in lengths)
        coordinates_ = Condition(False, f"{names}: a length whose mass-matrix entry grows like "
                                        "P^2 or faster; no rescaled angle keeps it finite")
    elif morphed:
        maps = "; ".join(f"{c.original} = {sp.sstr(c.star + c.sign * epsilon() * sp.Symbol(c.name))}"
                         f" -> {sp.sstr(c.star)}" for c in morphed)
        coordinates_ = Condition(True, f"{maps}, its rate -> 0, at finite "
                                       f"{', '.join(c.name for c in morphed)} and rates")
    else:
        coordinates_ = Condition(True, "no coordinate grows: all kept")
    names = [c.name for c in coords]
    if M_div:
        (i, j), k = min(M_div.items(), key=lambda kv: kv[1])
        mass = Condition(False, f"M[{names[i]}, {names[j]}] grows like epsilon^{k}")
    elif not _positive_definite(M0, state):
        mass = Condition(False, f"lim M is not positive definite at {PD_SAMPLES} random states")
    else:
        mass = Condition(True, f"lim M is finite and positive definite at {PD_SAMPLES} random states")
    if G_div:
        (i, _), k = min(G_div.items(), key=lambda kv: kv[1])
        potential = Condition(False, f"dV/d{names[i]} grows like epsilon^{k}")
    else:
        dropped = f"; the divergent constant {sp.sstr(V_divergent)} is dropped" \
            if V_divergent != 0 else ""
        potential = Condition(True, f"grad V has a finite limit{dropped}")
    return {"coordinates": coordinates_, "mass_matrix": mass, "potential": potential}


# --------------------------------------------------------------------------
# Step 6: the cart a lever leaves behind
def _cart_masses(dim, coords, M0, held_definitions) -> tuple:
    """For each morphed hinge: lim M_rho,rho in kg less the terms sharing a symbol with the
    other rows of M (the masses riding on the cart)."""
    import sympy as sp

    L, m = dim.reference["length"], dim.reference["mass"]
    unit = [L if c.morphed or dim.coordinate_units[dim.coordinates.index(c.original)] == "m"
            else sp.Integer(1) for c in coords]

    def kg(i, j):  # M in the dimensional coordinates (L rho for rho): m L^2 M_ij / (l_i l_j)
        return sp.expand(dim.from_groups(M0[i, j].xreplace(held_definitions))
                         * m * L ** 2 / (unit[i] * unit[j]))

    out = []
    for i, c in enumerate(coords):
        if not c.morphed:
            continue
        others = set().union(*[kg(a, b).free_symbols for a in range(len(coords)) if a != i
                               for b in range(len(coords))])
        terms = sp.Add.make_args(kg(i, i))
        cart = sp.Add(*[t for t in terms if not t.free_symbols & others])
        carried = sp.Add(*[t for t in terms if t.free_symbols & others])
        out.append(CartMass(c.original, cart, dim.to_groups(cart / m, "cart mass"), carried))
    return tuple(out)


# --------------------------------------------------------------------------
def morph(lagrangian: Lagrangian, parameters, coordinate_units, family: Family, repeating=None,
          star=None, sign=None) -> Limit:
    """The limit of ``lagrangian``'s dimensionless equations as ``family.parameter`` grows,
    at the first of its equilibria (``limits``: the lever against gravity).

    ``parameters``: (name, unit) pairs; ``coordinate_units``: "rad" or "m" per
    coordinate; ``repeating``: (L_ref, m_ref, g) names (default
    ``dimensions.default_repeating``); ``star``: {coordinate: q*} fixing the
    equilibrium; ``sign``: {coordinate: +1 or -1}, or a function
    (coordinate, q*) -> +1 or -1, the sense of rho (default +1). Module docstring.
    """
    return next(limits(lagrangian, parameters, coordinate_units, family, repeating, star, sign))


def limits(lagrangian: Lagrangian, parameters, coordinate_units, family: Family, repeating=None,
           star=None, sign=None):
    """The limit (``morph``) at every equilibrium of the grown levers, one at a time (each
    is derived when asked for): each q* where V's most divergent part is stationary
    (module docstring, step 2), the lever against gravity first; ``star`` fixes the q*
    of the hinges it names."""
    for at in limits_at(lagrangian, parameters, coordinate_units, family, repeating, star, sign):
        yield at()


def limits_at(lagrangian: Lagrangian, parameters, coordinate_units, family: Family,
              repeating=None, star=None, sign=None) -> list:
    """One function per equilibrium, in ``limits``' order, that derives the limit there:
    the equilibria are found, the limits not yet derived, and each can be derived (and
    stored, ``mechanism.system``) without the others."""
    dim = dimensionless(lagrangian, parameters, coordinate_units, repeating)
    growth, held, held_definitions = _growth(dim, family)
    # only the leading powers of epsilon of M's entries are read (``_is_zero`` decides them
    # exactly): M as it comes, not the printed M's simplify (40% of a described limit)
    M = dim.lagrangian.unsimplified_mass_matrix.xreplace(growth)
    equilibria, lengths = _equilibria(dim, M, dim.V.xreplace(growth), star)
    return [functools.partial(_limit_at, dim, family, growth, held, held_definitions, stars,
                              lengths, sign) for stars in equilibria]


def _limit_at(dim, family, growth, held, held_definitions, stars, lengths, sign) -> Limit:
    """The ``Limit`` with the hinges ``stars`` ({index: q*}) morphed (steps 3-6)."""
    import sympy as sp

    coords, q, qd, sub = _coordinates(dim, stars, sign, family.parameter)
    lag, constant, factors = _expanded(dim, growth, coords, q, qd, sub)
    parts = {"M": lag.mass_matrix, "Cqd": lag.bias - lag.gravity, "G": lag.gravity, "B": lag.B}
    if lag.damping is not None:
        parts["D"] = lag.damping
    split = {k: _split(v) for k, v in parts.items()}
    (M0, M_div, _), G_div = split["M"], split["G"][1]
    conditions = _conditions(coords, lengths, dim, M0, M_div, G_div, constant, set(q) | set(qd))
    morphs = all(c.holds for c in conditions.values())
    orders = [s[2] for s in split.values() if s[2] is not None]
    T0, V0 = (laurent(x).get(0, sp.Integer(0)) for x in (lag.T, lag.V))
    return Limit(
        family=family, parameter=family.parameter, repeating=dim.repeating, groups=dim.groups,
        held=held, coordinates=coords, q=tuple(q), qd=tuple(qd), inputs=factors,
        T=T0 if morphs else None, V=V0 if morphs else None,
        mass_matrix=M0, coriolis=split["Cqd"][0], gravity=split["G"][0],
        input_matrix=split["B"][0], damping=split["D"][0] if "D" in split else None,
        order=min(orders, default=None) if morphs else None, conditions=conditions,
        cart_masses=() if M_div else _cart_masses(dim, coords, M0, held_definitions),
        dimensionless=dim, growth=growth)


# --------------------------------------------------------------------------
# Described mechanisms
def joint_units(mech) -> tuple:
    """"m" for a slide (or a straight rolling track), "rad" for every other joint."""
    from .description import Slide

    return tuple("m" if isinstance(j, Slide) or getattr(j, "straight", False) else "rad"
                 for j in mech.joints)


def lever_point(mech, joint, parameter: str):
    """The point (along, across) of ``joint``'s child frame whose distance from the joint
    grows with ``parameter`` P: the child link's tip where its length uses P, else the
    attachment ``at`` of the first joint on the child that uses P (a body offset: a
    trolley R out along a jib); None where neither does (the joint is no lever of P)."""
    from .description import Link, Slide

    child = mech.body(joint.child)
    if isinstance(joint, Slide) or not isinstance(child, Link):
        return None
    if parameter in _names(mech, child.length):
        return (mech.expression(child.length), 0)
    for j in mech.joints:
        if j.parent == child.name and j.at is not None and parameter in _names(mech, j.at):
            return tuple(mech.expression(v) for v in mech.attach(j))
    return None


def _names(mech, value) -> set:
    """The parameter names a value (or an (along, across) pair) uses."""
    values = value if isinstance(value, (tuple, list)) else (value,)
    return {s.name for v in values for s in mech.expression(v).free_symbols}


def _rightward(mech, parameter: str, coordinate: str, star) -> int:
    """+1 if the lever point (``lever_point``) of ``coordinate``'s link moves toward +X as
    it grows at q* (others at 0), -1 toward -X; +1 where the motion is vertical or the
    joint not a hinge (a turntable's arm: rho along the tip's travel as its angle grows)."""
    import sympy as sp

    from .description import Hinge

    joint = mech.joint(coordinate)
    point = lever_point(mech, joint, parameter) if type(joint) is Hinge else None
    if point is None:
        return 1
    q, _ = coordinates(*mech.coordinates)
    tip_x = _world_point(mech, joint.child, point, q)[0]
    i = mech.coordinates.index(coordinate)
    at = {qj: (star if j == i else 0) for j, qj in enumerate(q)}
    v = sp.sympify(sp.diff(tip_x, q[i]).xreplace(at).xreplace(
        {p.symbol(): p.default for p in mech.parameters}))
    if not v.is_number:
        raise InputError("star", f"{coordinate}* = {sp.sstr(star)} depends on the parameters; "
                                 "give star (and sign) for this lever")
    return -1 if float(v) < 0 else 1


def morph_mechanism(mech, family: Family, repeating=None, star=None, sign=None) -> Limit:
    """``morph`` of a described ``Mechanism`` (``derive.derive``), rho increasing along +X at
    q* unless ``sign`` says otherwise."""
    return next(mechanism_limits(mech, family, repeating, star, sign))


def mechanism_limits(mech, family: Family, repeating=None, star=None, sign=None):
    """``limits`` of a described ``Mechanism``: the limit at every equilibrium in turn, rho
    along +X at each q* unless ``sign`` says otherwise."""
    from .derive import derive

    return limits(derive(mech), *_mechanism_arguments(mech, family, repeating, star, sign))


def mechanism_limits_at(mech, family: Family, repeating=None, star=None, sign=None) -> list:
    """``limits_at`` of a described ``Mechanism`` (``mechanism_limits``' limits, one
    function each)."""
    from .derive import derive

    return limits_at(derive(mech), *_mechanism_arguments(mech, family, repeating, star, sign))


def _mechanism_arguments(mech, family: Family, repeating, star, sign) -> tuple:
    """``limits``' arguments after the Lagrangian for a described ``Mechanism``."""
    if sign is None:
        sign = functools.partial(_rightward, mech, family.parameter)
    return [(p.name, p.unit) for p in mech.parameters], joint_units(mech), family, repeating, \
        star, sign


#: the fields of a description's parts that hold values (expressions of parameters)
_VALUE_FIELDS = ("length", "mass", "com", "inertia", "zero", "at", "direction", "damping",
                 "armature", "gear")


def _used(mech, parts, gravity) -> set:
    """The names of the parameters the values of ``parts`` (and ``gravity``) use."""
    from .description import expression

    symbols = mech.symbols()
    names = set()
    for part in parts:
        for f in _VALUE_FIELDS:
            value = getattr(part, f, None)
            for v in (value if isinstance(value, (tuple, list)) else (value,)):
                if v is not None:
                    names |= {s.name for s in expression(v, symbols, f).free_symbols}
    return names | {s.name for s in expression(gravity, symbols, "gravity").free_symbols}


def _free(name: str, taken) -> str:
    return name if name not in taken and f"{name}_d" not in taken else f"{name}_target"


def target_mechanism(mech, limit: Limit):
    """The limit as a described ``Mechanism`` ``<name>_target``: the grown hinge or turntable
    (a child of the world) replaced by a ``Slide`` along its tip's tangent, in rho's sense,
    carrying a ``PointMass`` cart of the limit's cart mass; the grown link's children,
    which must hang at its lever point (``lever_point``: its tip, or the body offset P
    out), re-attached to the cart with their ``zero`` (a slide's ``direction``) turned by the
    link's axis angle at q* (under a turntable, unturned: their plane's X is already the
    tip's travel); the grown hinge's actuators moved to the slide (the
    force along rho, ``morph``'s step 3). The hinge's own damping and armature enter
    rho's row divided by P^2 and vanish. Only hinges and slides are handled; any other
    joint where it matters is an InputError."""
    import sympy as sp

    from .derive import frames
    from .description import WORLD, Hinge, Mechanism, PointMass, Slide, Turntable

    if tuple(c.original for c in limit.coordinates) != mech.coordinates:
        raise InputError("limit", f"is not a limit of {mech.name!r} (its coordinates are "
                         f"{', '.join(c.original for c in limit.coordinates)})")
    if not limit.morphs:
        bad = next(k for k, c in limit.conditions.items() if not c.holds)
        raise InputError("limit", f"does not morph ({bad}: {limit.conditions[bad].reason})")
    grown = [c for c in limit.coordinates if c.morphed]
    if len(grown) != 1:
        raise InputError("limit", f"must morph exactly one hinge, got {len(grown)}")
    c = grown[0]
    joint, cart = mech.joint(c.original), limit.cart_masses[0]
    link = mech.body(joint.child)
    w = f"mechanism {mech.name!r}: joint {joint.coordinate!r}"
    turntable = type(joint) is Turntable
    if type(joint) is not Hinge and not turntable or joint.parent != WORLD:
        raise InputError(w, "the grown joint must be a Hinge or a Turntable on the world")
    point = lever_point(mech, joint, limit.parameter)
    if point is None:
        raise InputError(w, f"must carry a Link whose length or a joint on it at a distance "
                            f"{limit.parameter} out")
    q, _ = coordinates(*mech.coordinates)
    i = mech.coordinates.index(c.original)
    at_star = {qj: (c.star if j == i else 0) for j, qj in enumerate(q)}
    if mech.spatial:  # the slide along the lever point's travel, the children unturned
        axis, slide = None, dict(axis=_tangent(mech, joint, point, q, at_star, c.sign))
    elif turntable:  # the arm's children swing in the plane whose X is the tip's travel
        axis, slide = sp.Integer(0), dict(direction="0" if c.sign > 0 else "pi")
    else:
        axis = frames(mech, q)[link.name][1].xreplace(at_star)
        sense = 1 if joint.sense == "ccw" else -1
        slide = dict(direction=sp.sstr(_wrap(axis + sense * sp.pi / 2
                                             + (sp.pi if c.sign < 0 else 0))))
    taken = set(mech.symbols()) | set(mech.coordinates) | {b.name for b in mech.bodies}
    x, cart_name = _free("x", taken), _free("cart", taken)
    joints = []
    for j in mech.joints:
        if j is joint:
            joints.append(Slide(x, WORLD, cart_name, at=getattr(joint, "at", None), **slide))
        elif j.parent == link.name:
            joints.append(_reattach(mech, j, (0, 0) if turntable else point, cart_name, axis))
        else:
            joints.append(j)
    bodies = tuple(PointMass(cart_name, sp.sstr(cart.mass)) if b is link else b for b in mech.bodies)
    actuators = tuple(dataclasses.replace(a, joint=x) if a.joint == joint.coordinate else a
                      for a in mech.actuators)
    used = _used(mech, bodies + tuple(joints) + actuators, mech.gravity)
    return Mechanism(f"{mech.name}_target", tuple(p for p in mech.parameters if p.name in used),
                     bodies, tuple(joints), actuators, mech.gravity,
                     title=f"{mech.title or mech.name}: limit as {limit.parameter} grows "
                           f"({limit.family.name})")


def _tangent(mech, joint, point, q, at_star, sign) -> tuple:
    """The unit direction (in the world) in which the lever ``point`` of the spatial hinge
    ``joint`` travels as its angle grows at q*, times ``sign``; an InputError where it
    depends on the parameters or the lever's frame at q* is not the world's (its
    children would need their axes turned)."""
    import sympy as sp

    from .description import WORLD
    from .spatial import frames

    i = mech.coordinates.index(joint.coordinate)
    w = f"mechanism {mech.name!r}: joint {joint.coordinate!r}"
    placed = frames(mech, q)
    world = placed[WORLD][0]
    turned = placed[joint.child][0].dcm(world).xreplace(at_star).applyfunc(sp.simplify)
    if turned != sp.eye(3):
        raise InputError(w, f"the lever's frame at q* = {sp.sstr(at_star[q[i]])} must be the "
                            "world's for its children to ride on the cart unturned")
    r = _world_point(mech, joint.child, point, q)
    v = sp.Matrix([sp.diff(x, q[i]) for x in r]).xreplace(at_star)
    unit = (sign * v / sp.sqrt(v.dot(v))).applyfunc(sp.simplify)
    if unit.free_symbols:
        raise InputError(w, f"the lever's travel {sp.sstr(list(unit))} depends on the parameters")
    return tuple(int(x) if x.is_Integer else float(x) for x in unit)


def _world_point(mech, body: str, point, q) -> list:
    """[x, y, z] in the world of the point (along, across) of ``body``'s frame."""
    if not mech.spatial:
        from .derive import frames

        return frames(mech, q)[body].point(*point).cartesian()
    from .description import WORLD
    from .spatial import frames

    placed = frames(mech, q)
    world, origin = placed[WORLD]
    frame, at = placed[body]
    r = at.locatenew("lever", point[0] * frame.x + point[1] * frame.z).pos_from(origin)
    return list(r.to_matrix(world))


def _reattach(mech, j, point, cart: str, axis):
    """Joint ``j`` (at the lever ``point``: ``lever_point``, under a turntable the origin of
    the plane its arm offers) moved onto the cart, its angle turned by the planar ``axis``
    (None: a spatial lever, whose frame at q* is the world's, turns nothing)."""
    import sympy as sp

    from .description import Hinge, Slide

    w = f"mechanism {mech.name!r}: joint {j.coordinate!r}"
    if type(j) not in (Hinge, Slide):
        raise InputError(w, f"a {type(j).__name__} on the grown link is not handled")
    along, across = (mech.expression(v) for v in mech.attach(j))
    if sp.simplify(along - point[0]) != 0 or sp.simplify(across - point[1]) != 0:
        raise InputError(w, f"must hang at the lever's end ({sp.sstr(point[0])}, "
                            f"{sp.sstr(point[1])}) of {j.parent!r} to ride on the cart")
    if axis is None:
        return dataclasses.replace(j, parent=cart, at=None)
    if type(j) is Hinge:
        return dataclasses.replace(j, parent=cart, at=None,
                                   zero=sp.sstr(axis + mech.expression(j.zero)))
    return dataclasses.replace(j, parent=cart, at=None,
                               direction=sp.sstr(axis + mech.expression(j.direction)))


__all__ = ["MAX_ORDER", "family_of", "CartMass", "Condition", "Coordinate",
           "Family", "Limit", "epsilon", "joint_units", "laurent", "limits", "limits_at",
           "mechanism_limits", "mechanism_limits_at", "lever_point", "morph", "morph_mechanism",
           "target_mechanism"]
