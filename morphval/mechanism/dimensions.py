"""Dimensional analysis found rather than typed: Buckingham's pi theorem by pint and sympy.

The thesis renders each system dimensionless by hand: "identify the units and
common terms for each equation, then divide each equation by a judiciously-chosen
common term" (chapter 2), which gives the groups k1..k9 of Tables 3.1, 4.1, 5.1
and 6.1; section 7.2 asks for "a general process for rendering a system
dimensionless". This module is that process.

1. ``dimension_matrix``: the matrix D of the exponents of mass, length and time
   (rows) in each parameter's unit (columns), read by pint; radians are
   dimensionless.
2. ``pi_groups``: Buckingham's theorem. A monomial prod p_j^e_j is dimensionless
   exactly when D e = 0, so the groups are a basis of the nullspace of D, n - rank D
   of them. They are built the standard way, from repeating variables r (a length
   L_ref, a mass m_ref and the gravity g, by default): every other parameter p
   gives pi_p = p / prod r^x with D_r x = D_p. A group is named ``pi_<p>`` (the
   symbol the dimensionless equations are written in) and carries its readable
   ``ratio`` (``"m1/m2"``, ``"I1/(L2**2*m2)"``).
3. ``dimensionless``: the Lagrangian in the groups. With gamma = sqrt(L_ref/g)
   (``time_scale``) and E0 = m_ref g L_ref, a slide's coordinate is divided by L_ref
   and an angle kept, time is t/gamma, T and V are divided by E0, an input by its
   unit (a force by m_ref g, a torque by m_ref g L_ref). Lagrange's equation (2.2)
   in these variables is the dimensional one with each row divided by the unit of
   its generalized force (E0 over the coordinate's unit; V is taken from its value at
   q = 0, since a constant exerts no force and may carry numbers of any unit, such
   as the height of a file's base; a joint damping D becomes
   c_i c_j D_ij / (E0 gamma)), as the thesis divides
   "the first equation by m R_o^2 ..." and multiplies by gamma^2. Every parameter is
   replaced by (its group) x (its repeating monomial); that no repeating variable
   is left is the proof that the result is dimensionless. T_n and V_n are kept in
   ``trig_normal`` form (sin^2 + cos^2 folded), which keeps the morph's algebra small.

Nothing here knows a system: it takes a ``lagrange.Lagrangian`` (q, q', T, V, B in
parameter symbols) and a list of (parameter name, pint unit string), which both a
thesis ``System`` (``system_parameters``) and a described ``Mechanism`` give.
"""
from __future__ import annotations

import difflib
import functools
from dataclasses import dataclass
from typing import NamedTuple

from ..errors import InputError, choice
from ..systems.lagrange import Lagrangian, Polynomials, absolute_angles, coordinates, lowered
from . import units

#: the base dimensions of mechanics, the rows of the dimension matrix
BASE = ("[mass]", "[length]", "[time]")
#: the dimension vectors (mass, length, time) of the three repeating variables' roles
ROLES = {"length": (0, 1, 0), "mass": (1, 0, 0), "gravity": (0, 1, -2)}
#: the units a coordinate may have: an angle or a length
COORDINATE_UNITS = ("rad", "m")


class DimensionMatrix(NamedTuple):
    """D: one integer column of (mass, length, time) exponents per parameter."""

    matrix: object
    names: tuple


@dataclass(frozen=True)
class PiGroup:
    """A dimensionless group pi_p = p / (its repeating monomial).

    ``name`` is the symbol's name (``pi_<parameter>``), ``ratio`` the group as text,
    ``expression`` the group in the parameter symbols and ``exponents`` its
    exponent vector over all parameters (a nullspace vector of D).
    """

    name: str
    parameter: str
    ratio: str
    expression: object
    exponents: tuple
    symbol: object


# --------------------------------------------------------------------------
def _parameters(parameters) -> tuple:
    """``parameters`` checked: (name, unit) pairs with unique identifier names."""
    try:
        pairs = tuple((name, unit) for name, unit in parameters)
    except (TypeError, ValueError):
        raise InputError("parameters", f"must be (name, unit) pairs, got {parameters!r}") from None
    seen = set()
    for name, _ in pairs:
        if not isinstance(name, str) or not name.isidentifier():
            raise InputError("parameters", f"a name must be an identifier, got {name!r}")
        if name in seen:
            raise InputError("parameters", f"duplicate name {name!r}")
        seen.add(name)
    if not pairs:
        raise InputError("parameters", "need at least one parameter")
    return pairs


def _exponents(name: str, unit: str) -> tuple:
    """The (mass, length, time) exponents of ``unit`` by pint (an InputError otherwise)."""
    dims = dict(units.parse_unit(f"parameter {name}", unit).dimensionality)
    other = sorted(set(dims) - set(BASE))
    if other:
        raise InputError(f"parameter {name}", f"unit {unit!r} has dimension {other[0]}; only "
                         "mass, length and time enter a mechanism")
    out = []
    for d in BASE:
        e = dims.get(d, 0)
        if float(e) != int(e):
            raise InputError(f"parameter {name}", f"unit {unit!r} has a fractional power {e} of {d}")
        out.append(int(e))
    return tuple(out)


def dimension_matrix(parameters) -> DimensionMatrix:
    """The integer matrix of (mass, length, time) exponents (rows) of each parameter's
    pint unit (columns), and the parameter names."""
    import sympy as sp

    pairs = _parameters(parameters)
    columns = [_exponents(name, unit) for name, unit in pairs]
    return DimensionMatrix(sp.Matrix(3, len(pairs), lambda i, j: columns[j][i]),
                           tuple(n for n, _ in pairs))


def default_repeating(parameters) -> tuple:
    """(length, mass, gravity) for a bare parameter list: the last length parameter,
    the last mass parameter and the gravity (the parameter named ``g`` among those of
    dimension L T^-2, else the last of them). A thesis ``System`` names its own:
    ``system_repeating``."""
    D, names = dimension_matrix(parameters)
    found = {}
    for role, vector in ROLES.items():
        hits = [n for j, n in enumerate(names) if tuple(D[:, j]) == vector]
        if not hits:
            raise _missing(role, names)
        found[role] = "g" if role == "gravity" and "g" in hits else hits[-1]
    return found["length"], found["mass"], found["gravity"]


def _missing(role: str, names) -> InputError:
    """The error for a mechanism with no parameter of a repeating variable's ``role``
    (point masses on slides only have no length)."""
    unit = {"length": "m", "mass": "kg", "gravity": "m/s^2"}[role]
    return InputError("repeating", f"the mechanism has no {role} parameter ({unit}) among "
                      f"{', '.join(names)}: the dimensionless form is written in units of a "
                      "length, a mass and gravity (Buckingham's repeating variables): add a "
                      f"{role} Parameter to the description (point masses on slides have no "
                      "length of their own: a reference length such as the slides' travel)")


def _check_repeating(D, names, repeating) -> tuple:
    """The repeating variables: known names, dimensionally independent, spanning D."""
    if isinstance(repeating, str) or not hasattr(repeating, "__iter__"):
        raise InputError("repeating", f"must be a sequence of parameter names, got {repeating!r}")
    repeating = tuple(repeating)
    for role, r in zip(ROLES, repeating):  # (length, mass, gravity): an empty one is missing
        if not r:
            raise _missing(role, names)
    for r in repeating:
        choice("repeating variable", r, names)
    if len(set(repeating)) != len(repeating):
        raise InputError("repeating", f"names a parameter twice: {', '.join(repeating)}")
    Dr = D[:, [names.index(r) for r in repeating]]
    if Dr.rank() < len(repeating):
        raise InputError("repeating", f"{', '.join(repeating)} are not dimensionally independent "
                         f"(their dimension matrix has rank {Dr.rank()} < {len(repeating)})")
    if Dr.rank() < D.rank():
        raise InputError("repeating", f"{', '.join(repeating)} span {Dr.rank()} of the "
                         f"{D.rank()} independent dimensions; name {D.rank()} variables")
    return repeating


def _symbols(names, symbols) -> dict:
    """Name -> sympy symbol: those given, positive symbols for the rest."""
    import sympy as sp

    symbols = dict(symbols or {})
    return {n: symbols.get(n, sp.Symbol(n, positive=True)) for n in names}


def _group_symbol(parameter_symbol, name: str):
    import sympy as sp

    if parameter_symbol.is_positive:
        return sp.Symbol(name, positive=True)
    return sp.Symbol(name, real=True)


def _basis(parameters, repeating, symbols):
    """(groups, repeating names, D, names, symbols): the work of ``pi_groups``."""
    import sympy as sp

    pairs = _parameters(parameters)
    D, names = dimension_matrix(pairs)
    repeating = _check_repeating(D, names, default_repeating(pairs) if repeating is None
                                 else repeating)
    sym = _symbols(names, symbols)
    n, rank = len(names), D.rank()
    assert len(D.nullspace()) == n - rank  # rank-nullity: Buckingham's count
    idx = [names.index(r) for r in repeating]
    Dr = D[:, idx]
    groups = []
    for j, p in enumerate(names):
        if p in repeating:
            continue
        x, free = Dr.gauss_jordan_solve(D[:, j])
        assert not free.free_symbols  # independent repeating variables: x is unique
        e = [sp.Integer(0)] * n
        e[j] = sp.Integer(1)
        for i, xi in zip(idx, x):
            e[i] = -xi
        assert D * sp.Matrix(e) == sp.zeros(3, 1)
        expr = sym[p] * sp.Mul(*[sym[r] ** -xi for r, xi in zip(repeating, x)])
        groups.append(PiGroup(f"pi_{p}", p, sp.sstr(expr), expr, tuple(e),
                              _group_symbol(sym[p], f"pi_{p}")))
    assert len(groups) == n - rank
    return tuple(groups), repeating, D, names, sym


def pi_groups(parameters, repeating=None, *, symbols=None) -> tuple:
    """The n - rank D dimensionless groups of ``parameters`` ((name, unit) pairs).

    ``repeating`` names the repeating variables (dimensionally independent, as many as
    D's rank; default ``default_repeating``); every other parameter p gives the group
    pi_p = p / prod r^x (module docstring). ``symbols`` maps names to the sympy
    symbols to write the groups in (default: positive symbols).
    """
    return _basis(parameters, repeating, symbols)[0]


def _roles(D, names, repeating) -> dict:
    """Role (length, mass, gravity) -> repeating variable, by dimension."""
    out = {}
    for r in repeating:
        vector = tuple(D[:, names.index(r)])
        role = next((k for k, v in ROLES.items() if v == vector), None)
        if role is None or role in out:
            raise InputError("repeating", f"must be a length, a mass and an acceleration "
                             f"(L_ref, m_ref, g), got {', '.join(repeating)}")
        out[role] = r
    if len(out) != 3:
        raise InputError("repeating", f"must be a length, a mass and an acceleration, got "
                         f"{', '.join(repeating)}")
    return out


def time_scale(parameters, repeating=None, *, symbols=None):
    """gamma = sqrt(L_ref / g), the thesis's unit of time (Tables 3.1-6.1)."""
    import sympy as sp

    _, rep, D, names, sym = _basis(parameters, repeating, symbols)
    roles = _roles(D, names, rep)
    return sp.sqrt(sym[roles["length"]] / sym[roles["gravity"]])


def _powers(expr, where: str) -> tuple:
    """(coefficient, {symbol name: exponent}) of a monomial (else an InputError)."""
    import sympy as sp

    coeff, factors = sp.powsimp(sp.sympify(expr)).as_coeff_mul()
    powers = {}
    for f in factors:
        base, e = f.as_base_exp()
        if not (base.is_Symbol and e.is_Rational):
            raise InputError(where, f"{expr} is not a monomial in parameters ({f})")
        powers[base.name] = powers.get(base.name, 0) + e
    if coeff == 0:
        raise InputError(where, "0 is not a monomial")
    return coeff, powers


def monomial_exponents(expr, groups) -> tuple:
    """The rational exponents x with expr = c prod_k group_k^x_k (c a nonzero number).

    ``expr`` is a monomial in parameter symbols; ``groups`` are ``PiGroup``s or
    monomials in parameter symbols (for instance the repeating variables
    themselves). Raises InputError when expr is no such product or the groups are
    dependent.
    """
    import sympy as sp

    bases = [g.expression if isinstance(g, PiGroup) else g for g in groups]
    target = _powers(expr, "expr")[1]
    columns = [_powers(b, "groups")[1] for b in bases]
    names = sorted(set(target).union(*columns))
    A = sp.Matrix(len(names), len(bases), lambda i, k: columns[k].get(names[i], 0))
    e = sp.Matrix([target.get(n, 0) for n in names])
    if A.rank() < len(bases):
        raise InputError("groups", "are not independent monomials")
    try:
        x, _ = A.gauss_jordan_solve(e)
    except ValueError:
        raise InputError("expr", f"{expr} is not a monomial in "
                         f"{', '.join(sp.sstr(b) for b in bases)}") from None
    return tuple(x)


def system_parameters(system) -> list:
    """[(name, unit)] of a ``System`` (class or instance), from ``Params.describe``."""
    return [(name, info["unit"]) for name, info in system.Params.describe().items()]


def system_repeating(system) -> tuple:
    """(reference_length, reference_mass, g): the thesis's choice for a ``System``."""
    return system.reference_length, system.reference_mass, "g"


# --------------------------------------------------------------------------
@dataclass(frozen=True)
class Dimensionless:
    """A Lagrangian made dimensionless (module docstring).

    q = scale q_n for each coordinate (``coordinate_scales``: L_ref or 1), t = gamma
    t_n; ``row_units``: the unit each dimensional row is divided by (E0 over the
    coordinate's unit), ``input_units``: each input's (u = unit u_n);
    ``lagrangian``: q_n, q_n', T_n, V_n, B_n (and D_n where damped) in the groups'
    symbols only; ``substitution``: parameter symbol -> (its group) x (its repeating
    monomial). ``mass_matrix``, ``coriolis`` (C_n q_n', the bias minus gravity),
    ``gravity`` and ``input_matrix`` are its equations.
    """

    parameters: tuple
    repeating: tuple
    roles: dict
    groups: tuple
    gamma: object
    coordinates: tuple
    coordinate_units: tuple
    coordinate_scales: tuple
    row_units: tuple
    input_units: tuple
    lagrangian: Lagrangian
    symbols: dict
    substitution: dict

    @property
    def q(self):
        return self.lagrangian.q

    @property
    def qd(self):
        return self.lagrangian.qd

    @property
    def T(self):
        return self.lagrangian.T

    @property
    def V(self):
        return self.lagrangian.V

    @property
    def mass_matrix(self):
        return self.lagrangian.mass_matrix

    @property
    def coriolis(self):
        return self.lagrangian.bias - self.lagrangian.gravity

    @property
    def gravity(self):
        return self.lagrangian.gravity

    @property
    def input_matrix(self):
        return self.lagrangian.B

    @property
    def reference(self) -> dict:
        """Role (length, mass, gravity) -> its parameter symbol."""
        return {role: self.symbols[name] for role, name in self.roles.items()}

    @property
    def names(self) -> tuple:
        return tuple(n for n, _ in self.parameters)

    def to_groups(self, expr, where: str = "expression"):
        """A dimensionless expression in parameters written in the groups' symbols: an
        InputError if a repeating variable is left (``expr`` was not dimensionless)."""
        return in_groups(expr, self.substitution, [self.symbols[r] for r in self.repeating], where)

    def from_groups(self, expr):
        """An expression in the groups' symbols written in the parameters."""
        return expr.xreplace({g.symbol: g.expression for g in self.groups})


def substitution(groups, names, symbols) -> dict:
    """Parameter symbol -> (its group's symbol) x (its repeating monomial)."""
    import sympy as sp

    return {symbols[g.parameter]: g.symbol * sp.Mul(*[symbols[n] ** -e for n, e in
                                                      zip(names, g.exponents) if n != g.parameter])
            for g in groups}


def trig_normal(expr):
    """A canonical form of a polynomial in sines and cosines: sums of angles expanded where
    a term multiplies a function of a sum by one of another angle (``absolute_angles``: a
    system stated in absolute angles, cos(q1) cos(q1 + q2)), every sin^2 written
    1 - cos^2, expanded (so sin^2 + cos^2 - 1 is 0 syntactically). A description's
    energies, in relative angles without such products (``derive``), keep their sums:
    expanding cos(q2 + q3 + q4 + q5) into products of the four angles multiplied a chain's
    terms eightfold."""
    import sympy as sp

    expr = sp.expand(sp.sympify(expr))
    if absolute_angles(expr):
        expr = sp.expand(sp.expand_trig(expr))
    if not any(isinstance(a.base, sp.sin) and a.exp.is_Integer and a.exp >= 2
               for a in expr.atoms(sp.Pow)):
        return expr
    ring = Polynomials([expr])
    return ring.expr(_sines_lowered(ring, ring.element(expr)))


def trig_normal_element(ring: Polynomials, p):
    """``trig_normal`` of an element ``p`` of ``ring``, the sines lowered in the ring."""
    e = ring.expr(p)
    if absolute_angles(e):
        return trig_normal(e)
    return ring.expr(_sines_lowered(ring, p))


def _sines_lowered(ring: Polynomials, p):
    """``p`` with every sin(x)^n, n >= 2, written sin(x)^(n mod 2) (1 - cos(x)^2)^(n div 2)."""
    import sympy as sp

    high = {k for monom in p.monoms() for k, n in enumerate(monom) if n >= 2}
    for k in sorted(high):
        s = ring.gens[k]
        if isinstance(s, sp.sin):
            p = lowered(ring, p, s, sp.cos(s.args[0]))
    return p


def in_groups(expr, substitution: dict, repeating, where: str):
    """``expr`` with ``substitution`` (parameter -> group x repeating monomial) applied,
    checked free of the ``repeating`` symbols (else an InputError naming them)."""
    import sympy as sp

    out = sp.expand(sp.sympify(expr).xreplace(substitution))
    left = out.free_symbols & set(repeating)
    if left:
        out = sp.simplify(out)
        left = out.free_symbols & set(repeating)
    if left:
        raise InputError(where, "is not dimensionless in the units given: "
                         f"{', '.join(sorted(map(str, left)))} remain in {out}")
    return out


def _lagrangian_symbols(lag: Lagrangian, names) -> dict:
    """The parameter symbols ``lag`` is written in, by name; anything else is an error."""
    import sympy as sp

    state = set(lag.q) | set(lag.qd)
    found = {}
    parts = [lag.T, lag.V, sp.Matrix(lag.B)] + ([lag.damping] if lag.damping is not None else [])
    for part in parts:
        for s in sp.sympify(part).free_symbols - state:
            if s.name not in names:
                close = difflib.get_close_matches(s.name, names, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise InputError("lagrangian", f"symbol {s.name!r} is neither a parameter nor "
                                 f"a coordinate{hint}")
            found[s.name] = s
    return found


def _coordinate_units(lag: Lagrangian, coordinate_units) -> tuple:
    if isinstance(coordinate_units, str) or not hasattr(coordinate_units, "__iter__"):
        raise InputError("coordinate_units",
                         f"must be a sequence of 'rad'/'m', got {coordinate_units!r}")
    out = tuple(coordinate_units)
    if len(out) != len(lag.q):
        raise InputError("coordinate_units", f"needs one unit per coordinate "
                         f"({', '.join(map(str, lag.q))}), got {len(out)}")
    for u in out:
        choice("coordinate unit", u, COORDINATE_UNITS)
    return out


def dimensionless(lagrangian: Lagrangian, parameters, coordinate_units,
                  repeating=None) -> Dimensionless:
    """``lagrangian`` in the pi groups of ``parameters`` (module docstring, step 3).

    ``coordinate_units``: "rad" or "m" per coordinate; ``repeating``: (L_ref, m_ref,
    g) names in any order (default ``default_repeating``).
    """
    import sympy as sp

    pairs = _parameters(parameters)
    names = tuple(n for n, _ in pairs)
    cunits = _coordinate_units(lagrangian, coordinate_units)
    groups, rep, D, names, sym = _basis(pairs, repeating, _lagrangian_symbols(lagrangian, names))
    roles = _roles(D, names, rep)
    L, m, g = (sym[roles[k]] for k in ("length", "mass", "gravity"))
    gamma, E0 = sp.sqrt(L / g), m * g * L
    sub, reference = substitution(groups, names, sym), [L, m, g]
    to_groups = functools.partial(in_groups, substitution=sub, repeating=reference)
    c = tuple(L if u == "m" else sp.Integer(1) for u in cunits)
    qn, qnd = coordinates(*[f"{q}_n" for q in lagrangian.q])
    state = {**{q: ci * x for q, ci, x in zip(lagrangian.q, c, qn)},
             **{v: ci * x / gamma for v, ci, x in zip(lagrangian.qd, c, qnd)}}
    T = trig_normal(to_groups(lagrangian.T.xreplace(state) / E0, where="kinetic energy T"))
    V0 = lagrangian.V.xreplace({q: 0 for q in lagrangian.q})  # a constant: no force, any unit
    V = trig_normal(to_groups((lagrangian.V - V0).xreplace(state) / E0, where="potential energy V"))
    B = sp.Matrix(lagrangian.B)
    input_units = tuple(_input_unit(B[:, j], j, c, E0, sub, reference) for j in range(B.shape[1]))
    Bn = sp.Matrix(B.shape[0], B.shape[1], lambda i, j: to_groups(
        c[i] * B[i, j] * input_units[j] / E0, where=f"input map entry ({i + 1}, {j + 1})"))
    damping = None
    if lagrangian.damping is not None:
        Dm = sp.Matrix(lagrangian.damping)
        damping = sp.Matrix(Dm.shape[0], Dm.shape[1], lambda i, j: to_groups(
            c[i] * c[j] * Dm[i, j] / (E0 * gamma), where=f"damping entry ({i + 1}, {j + 1})"))
    return Dimensionless(pairs, rep, roles, groups, gamma, tuple(map(str, lagrangian.q)), cunits,
                         c, tuple(E0 / ci for ci in c), input_units,
                         Lagrangian(qn, qnd, T, V, Bn, damping), sym, sub)


def _input_unit(column, j: int, c, E0, sub, reference):
    """An input's unit: the generalized force's unit E0/c_i of the first row it acts on,
    over the unit of its entry there (a force on a slide m_ref g, a torque m_ref g L_ref)."""
    import sympy as sp

    rows = [i for i in range(len(column)) if column[i] != 0]
    if not rows:
        raise InputError("lagrangian", f"input {j + 1} acts on no coordinate")
    x = sp.sympify(column[rows[0]]).xreplace(sub)
    unit = sp.simplify(x / x.xreplace({r: 1 for r in reference}))
    if unit.free_symbols - set(reference):
        raise InputError("lagrangian", f"input map entry {column[rows[0]]} has no single unit")
    return E0 / c[rows[0]] / unit


__all__ = ["BASE", "COORDINATE_UNITS", "DimensionMatrix", "Dimensionless", "PiGroup",
           "default_repeating", "dimension_matrix", "dimensionless", "in_groups",
           "monomial_exponents", "pi_groups", "substitution", "system_parameters",
           "system_repeating", "time_scale", "trig_normal", "trig_normal_element"]
