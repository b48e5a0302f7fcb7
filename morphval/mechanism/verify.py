"""A stated target held to the morph's limits: at which equilibrium, if any, it is the limit.

A system that morphs states its target (``System.target``). ``limit.limits`` derives
the limit of its dimensionless equations at every equilibrium of the grown lever
(upright, hanging, any other); ``verify`` says at which one the stated target is
that limit, symbolically:

1. The target's equations in the original's groups. A thesis system's target is its
   printed morphed form (``System.equations("morphed")``, in the original's groups,
   with the target's groups the limits ``System.morphed_values`` gives, such as the
   arms' k1 = lim k1 k9^2 + k8; ``checks.derivation.check_morph`` holds it to the
   target system). A described system's target is another described system: its
   dimensionless form (``system.analysis``) with its parameters the original's of the
   same name and its cart mass ``m_c`` the limit's (``limit.CartMass``). Either way
   the family's growth is applied and epsilon -> 0 (the target is a limit: what
   vanishes with epsilon is dropped, what diverges stays and differs).
2. The limit in the target's coordinates: q_limit = D q_target with D =
   diag(target_signs), each row times D_ii (virtual work); a thesis system's inputs
   in its own scaling u_N = s_u u (the limit's are F_n = factor u / unit), a described
   system's are the limit's by construction; the dimensionless form's assumptions
   (``System.dimensionless_assumptions``: the thesis arms' point-mass second link).
3. Row by row up to a constant factor (a row of M q'' + C q' + G = B u times a nonzero
   constant is the same equation: the thesis divides its rows by other masses than
   m_ref L_ref^2), the factor the ratio of the rows' M diagonals: M, C q', G, B and the
   damping D (C q' and D q' split as the part of C q' linear in q'), entry by entry in
   that order. The first entry whose difference does not vanish (``limit._is_zero``)
   is the ``Difference``.
"""
from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError
from . import limit as lim_mod

#: the terms compared, in order (``Difference.term``)
TERMS = ("M", "Cqd", "G", "B", "damping")


@dataclass(frozen=True)
class Difference:
    """The first entry at which the limit at ``star`` is not the stated target: ``term``
    (one of TERMS, or ``conditions`` where that limit does not morph, ``coordinates``
    where it has another number of them), ``entry`` (e.g. ``G[q2]``), the two
    expressions (the limit's row scaled by the rows' factor; a reason for
    ``conditions``)."""

    star: dict
    term: str
    entry: str
    limit: object
    target: object

    def asdict(self) -> dict:
        return {"star": star_text(self.star), "term": self.term, "entry": self.entry,
                "limit": lim_mod.as_text(self.limit), "target": lim_mod.as_text(self.target)}

    def __str__(self) -> str:
        return (f"at {star_words(self.star)}: {self.entry} is {lim_mod.as_text(self.limit)} in "
                f"the limit, {lim_mod.as_text(self.target)} in the target")


@dataclass(frozen=True)
class Verdict:
    """``target`` against each of ``limits``: ``differences[i]`` is None where it is
    ``limits[i]``; ``limit`` the first it is (None: none)."""

    target: str
    limits: tuple
    differences: tuple

    @property
    def limit(self):
        return next((L for L, d in zip(self.limits, self.differences) if d is None), None)

    @property
    def verified(self) -> bool:
        return self.limit is not None

    @property
    def star(self) -> dict | None:
        return None if self.limit is None else self.limit.star

    @property
    def difference(self) -> Difference | None:
        """None if verified, else the nearest miss: the difference that comes latest
        (by term, then entry) over the equilibria, the first of them on a tie."""
        if self.verified:
            return None
        return max(self.differences, key=_rank)


def _rank(d: Difference) -> int:
    return TERMS.index(d.term) + 1 if d.term in TERMS else 0


def star_text(star: dict | None):
    import sympy as sp

    return None if star is None else {q: sp.sstr(s) for q, s in star.items()}


def star_words(star: dict | None) -> str:
    """``q1* = pi, q3* = 0`` (``no morphed hinge`` for {})."""
    if not star:
        return "no morphed hinge"
    return ", ".join(f"{q}* = {s}" for q, s in star_text(star).items())


def verify(system, family: str, limits) -> Verdict:
    """``system``'s stated target against the limits ``limits`` under its family ``family``
    (module docstring)."""
    return Verdict(system.target.name, tuple(limits),
                   tuple(difference(system, family, L) for L in limits))


def difference(system, family: str, L) -> Difference | None:
    """None where ``system``'s stated target is the limit ``L``, else the first entry at
    which it is not (module docstring)."""
    if not L.morphs:
        bad = next(k for k, c in L.conditions.items() if not c.holds)
        return Difference(L.star, "conditions", bad, L.conditions[bad].reason, None)
    theirs, qt, qtd = _stated(system, family, L)
    if len(qt) != len(L.q):
        return Difference(L.star, "coordinates", "", tuple(L.q), tuple(qt))
    mine = _limit_in(system, L, qt, qtd)
    return _first_difference(L.star, mine, theirs, qt, qtd, system.target.inputs)


# ---- 1. the stated target ----------------------------------------------------
def _stated(system, family: str, L):
    """The target's M, C q', G, B, damping in its dimensionless coordinates (and their
    symbols) and in ``L``'s groups, in the limit of ``family``."""
    import sympy as sp

    from ..systems.lagrange import coordinates
    from .system import DescribedSystem

    qt, qtd = coordinates(*system.target.dimensionless_coordinates)
    if isinstance(system, DescribedSystem):
        forms, to_groups = _described_target(system, L, qtd)
    else:
        forms, to_groups = _printed_target(system, family, L, qt, qtd)
    forms = {n: sp.Matrix(v).xreplace(to_groups).xreplace(L.growth).applyfunc(_at_limit)
             for n, v in forms.items()}
    Cqd = forms.pop("Cqd").applyfunc(sp.expand)
    damping = Cqd.jacobian(qtd).xreplace(dict.fromkeys(qtd, 0))
    return {"M": forms["M"], "Cqd": (Cqd - damping * sp.Matrix(qtd)).applyfunc(sp.expand),
            "G": forms["G"], "B": forms["B"], "damping": damping}, qt, qtd


def _described_target(system, L, qtd):
    """A described target's dimensionless form, and its groups -> ``L``'s: each group's
    expression in the target's parameters, those the original's of the same name and
    the cart mass the limit's."""
    import sympy as sp

    from .system import CART_MASS, analysis

    target = system.target
    a = analysis(target)
    dim = L.dimensionless
    params = {}
    for name, symbol in target.mechanism.symbols().items():
        if name in dim.symbols:
            params[symbol] = dim.symbols[name]
        elif name == CART_MASS and L.cart_masses:
            params[symbol] = L.cart_masses[0].mass
        else:
            raise InputError(f"target {target.name!r}: parameter {name!r}",
                             f"is neither a parameter of {system.name!r} nor the cart mass "
                             f"{CART_MASS!r} the limit leaves")
    to_groups = {g.symbol: dim.to_groups(g.expression.xreplace(params), f"group {g.name}")
                 for g in a.groups}
    return {"M": a.M, "Cqd": a.C * sp.Matrix(qtd), "G": a.G, "B": a.B}, to_groups


def _printed_target(system, family: str, L, qt, qtd):
    """A thesis system's printed morphed form, and its groups -> ``L``'s (through the
    original's groups and ``morphed_values``)."""
    from ..systems.base import sympy_backend

    m = system.equations("morphed", symbolic=True)
    k = system.group_symbols("dimensionless")
    values = system.groups(system.Params.symbols(), sympy_backend())
    in_params = {getattr(k, n): v for n, v in values.items() if n != "gamma"}
    stated = {str(s): v for s, v in system.morphed_values(k, family).items()}
    to_groups = {}
    for s in vars(system.group_symbols("morphed")).values():
        value = stated.get(s.name, getattr(k, s.name, s))
        to_groups[s] = L.dimensionless.to_groups(value.xreplace(in_params), f"group {s.name}")
    return {"M": m.mass_matrix(qt), "Cqd": m.bias(qt, qtd) - m.gravity(qt),
            "G": m.gravity(qt), "B": m.input_matrix()}, to_groups


def _at_limit(x):
    """``x`` as epsilon -> 0: its powers of epsilon above 0 dropped (a divergent part kept)."""
    eps = lim_mod.epsilon()
    if eps not in x.free_symbols:
        return x
    return sum((c * eps ** p for p, c in lim_mod.laurent(x).items() if p <= 0), 0)


# ---- 2. the limit in the target's coordinates -------------------------------------
def _limit_in(system, L, qt, qtd) -> dict:
    """``L``'s M, C q', G, B, damping in the target's coordinates, rows times D, the
    inputs in the system's scaling, under the dimensionless form's assumptions."""
    import sympy as sp

    D = sp.diag(*(system.target_signs or (1,) * len(qt)))
    state = {**dict(zip(L.q, D * sp.Matrix(qt))), **dict(zip(L.qd, D * sp.Matrix(qtd)))}
    n = len(qt)
    damping = L.damping if L.damping is not None else sp.zeros(n, n)
    out = {"M": D * L.mass_matrix.xreplace(state) * D, "Cqd": D * L.coriolis.xreplace(state),
           "G": D * L.gravity.xreplace(state),
           "B": D * L.input_matrix * sp.diag(*_input_columns(system, L)),
           "damping": D * damping.xreplace(state) * D}
    assumed = _assumed(system, L)
    return {k: v.xreplace(assumed).applyfunc(sp.expand) for k, v in out.items()}


def _input_columns(system, L) -> list:
    """Per input, the limit's F_n over the system's u_N = s_u u: 1 for a described system
    (its s_u is the limit's factor over the unit), else factor / (s_u unit) in the limit."""
    import sympy as sp

    from ..systems.base import sympy_backend
    from .system import DescribedSystem

    if isinstance(system, DescribedSystem):
        return [sp.Integer(1)] * len(L.inputs)
    s_u = system.scaling_terms(system.Params.symbols(), sympy_backend())["s_u"]
    dim = L.dimensionless
    return [_at_limit(sp.expand((f / dim.to_groups(s * u, "input scale")).xreplace(L.growth)))
            for f, s, u in zip(L.inputs, s_u, dim.input_units)]


def _assumed(system, L) -> dict:
    """The groups the dimensionless form's assumptions fix (pi_Lc2 = 1, pi_I2 = 0 for the
    thesis arms' point-mass link), as group symbol -> value."""
    assumed = system.dimensionless_assumptions(system.Params.symbols())
    if not assumed:
        return {}
    import sympy as sp

    dim = L.dimensionless
    swap = {}
    for s, v in assumed.items():
        v = sp.sympify(v)
        swap[dim.symbols[str(s)]] = v.xreplace({x: dim.symbols[str(x)] for x in v.free_symbols})
    return {g.symbol: dim.to_groups(g.expression.xreplace(swap), f"group {g.name}")
            for g in dim.groups if g.expression.free_symbols & set(swap)}


# ---- 3. the comparison ------------------------------------------------------------
def _first_difference(star, mine: dict, theirs: dict, qt, qtd, inputs) -> Difference | None:
    """The first entry (TERMS order, row-major) where ``theirs`` differs from ``mine``
    with each row scaled by the ratio of the rows' M diagonals."""
    import sympy as sp

    state = set(qt) | set(qtd)
    names = [str(q) for q in qt]
    factors = []
    for i, name in enumerate(names):
        f = sp.cancel(sp.trigsimp(theirs["M"][i, i] / mine["M"][i, i]))
        if f == 0 or f.free_symbols & state:
            return Difference(star, "M", f"M[{name}, {name}]", mine["M"][i, i], theirs["M"][i, i])
        factors.append(f)
    for term in TERMS:
        a, b = mine[term], theirs[term]
        for i in range(a.rows):
            for j in range(a.cols):
                scaled = sp.expand(factors[i] * a[i, j])
                if not lim_mod._is_zero(b[i, j] - scaled):
                    return Difference(star, term, _entry(term, names, inputs, i, j, a.cols),
                                      sp.trigsimp(scaled), sp.trigsimp(b[i, j]))
    return None


def _entry(term: str, names, inputs, i: int, j: int, cols: int) -> str:
    if term == "B":
        return f"B[{names[i]}, {inputs[j]}]"
    if cols == 1 and term in ("Cqd", "G"):
        return f"{term}[{names[i]}]"
    return f"{term}[{names[i]}, {names[j]}]"


__all__ = ["Difference", "TERMS", "Verdict", "difference", "star_text", "star_words", "verify"]
