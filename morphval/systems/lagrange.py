"""Lagrange's equation (thesis eq 2.2) from stated kinematics and energies, in sympy.

A system's ``lagrangian(p)`` states its kinetic energy T, potential V and
input map B in plain symbols q, q' (a described mechanism's ``derive`` states
them from its description); from these alone ``Lagrangian`` forms

    d/dt (dL/dq') - dL/dq = Q,   L = T - V,

as M q'' + h = Q. This is the package's one statement of Lagrange's equation:
the systems' derivation check (``checks.derivation``), the described mechanisms
(``mechanism.derive``), their dimensionless forms and morph limits
(``mechanism.dimensions``, ``mechanism.limit``) and the equation ledger
(``tests/ledger``) all form their equations here. Nothing here sees a system's
hand-written M, C, G: this is the independent derivation that
``checks.derivation`` holds them against.

The kinetic energy of a scleronomic system is a quadratic form in the rates,
T = q'^T M(q) q' / 2, and Lagrange's equation is (Spong, Hutchinson & Vidyasagar,
*Robot Modeling and Control*, eqs 7.47-7.51)

    M q'' + C(q, q') q' + G(q) = Q,   G = dV/dq,   M = d^2 T / dq' dq',
    C_ij = sum_k (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) q'_k / 2

(the Christoffel symbols of the first kind of M), C q' + G = (d/dq dT/dq') q' - dT/dq
+ dV/dq. It is the very equation ``sympy.physics.mechanics.LagrangesMethod`` forms from
L (tests/test_lagrange.py holds the two equal for every thesis system and a cart with
two links), which took 32 s on a cart with five links. A small T (``SIMPLIFY_OPS``) has
M by sympy's ``simplify`` of its Hessian and C q' + G by the sum, the expressions the
thesis's numbers were always computed from; a large one has M read off the quadratic
form term by term (``quadratic_form``), simplified exactly and cheaply by ``tidy`` where
the structure is known (polynomials in the parameters, the rates and the sines and
cosines of the coordinates; ``simplify`` took minutes on a cart with five links), and
C q' by the Christoffel symbols of M (``velocity_terms``), never differentiating T. The
large path's algebra is done in the polynomial ring of the expressions' atoms
(``Polynomials``: sympy's sparse ``PolyRing``, where expanding and differentiating are
operations on dictionaries of exponents), whose expressions are sympy's ``expand``'s to
the last node, and ``tidy``'s ``factor_terms`` is computed on the exponents
(``_factor_terms``, sympy's very expression): a cart with five links is derived, made
dimensionless and printed in 1.5 s where it took 3 s, its morph limit in 6 s where it
took 13 s (one process, the machine as loaded); ``mechanism.limit``'s Laurent expansions
in epsilon use the same ring.
Only sympy is needed, imported by the functions that need it, so that finding the
systems stays light.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

from .. import cache
from ..errors import InputError


class Polynomials:
    """Expressions as polynomials over the rationals in their atoms, with d/dq.

    An atom is what an expanded product is made of: a symbol, sin(u) or cos(u), any
    other function, a number that is not rational, the inverse b^-1 of a base that
    appears with a negative power, a power with a fractional exponent. The atoms of
    ``exprs`` and of their derivatives by ``q`` (closed under d/dq: sin(u) brings
    cos(u)) are the generators of sympy's sparse ``PolyRing``, in which expanding,
    collecting terms and differentiating (the chain rule, d a/d q of each atom
    precomputed) are operations on dictionaries of exponents rather than rewritings of
    expression trees. ``expr`` of an element is the expanded expression sympy's
    ``expand`` gives (both are sympy's canonical Add of Muls of the atoms' powers; where
    a sum is inverted, ``expand`` writes the denominators as the product came, and the
    two are equal, not always identical).
    """

    #: rounds of the closure under d/dq; an atom whose derivatives keep bringing new
    #: atoms (sqrt(q), q^(-1/2), ...) is no polynomial structure
    CLOSURE = 4

    def __init__(self, exprs, q=()):
        import sympy as sp
        from sympy.polys.rings import PolyRing

        found = {}
        for e in exprs:
            _atoms(sp.sympify(e), found)
        partial, todo = {}, list(found)
        for _ in range(self.CLOSURE):
            new = {}
            for a in todo:
                for x in q:
                    if a != x and a.has(x):
                        partial[a, x] = d = sp.diff(a, x)
                        _atoms(d, new)
            todo = [a for a in new if a not in found]
            found.update(dict.fromkeys(todo))
            if not todo:
                break
        else:
            raise InputError("expression", f"its atoms {', '.join(map(str, todo))} have "
                             "no polynomial structure under d/dq")
        self.gens = tuple(sorted(found, key=sp.default_sort_key))
        self.ring = PolyRing(self.gens, sp.QQ)
        self.index = {g: i for i, g in enumerate(self.gens)}
        self.partials = {x: [(self.generator(a), self.element(partial[a, x]) if a != x else 1)
                             for a in self.gens if a == x or (a, x) in partial] for x in q}

    def generator(self, atom):
        return self.ring.gens[self.index[atom]]

    def element(self, expr, images=None):
        """``expr`` in the ring (expanded by the ring's arithmetic), each atom in
        ``images`` (atom -> element) replaced by its image."""
        if expr.is_Add:
            return sum((self.element(a, images) for a in expr.args), self.ring.zero)
        if expr.is_Mul:
            out = self.ring.one
            for a in expr.args:
                out *= self.element(a, images)
            return out
        if expr.is_Pow and expr.exp.is_Integer:
            if expr.exp > 0:
                return self.element(expr.base, images) ** int(expr.exp)
            atom, n = _inverse(expr)
            return self.generator(atom) ** n
        if expr.is_Rational:
            return self.ring(self.ring.domain.from_sympy(expr))
        if images and expr in images:
            return images[expr]
        return self.generator(expr)

    def expr(self, p):
        """The expanded expression of the element ``p``: sympy's ``expand`` of it (the
        atoms are written expanded too, as ``expand`` writes a function's arguments;
        where that is not the product of the atoms, ``_compound``, the whole is
        expanded by sympy)."""
        import sympy as sp

        e = p.as_expr(*self.expanded)
        return sp.expand(e) if self._compound else e

    @functools.cached_property
    def expanded(self) -> tuple:
        import sympy as sp

        return tuple(sp.expand(g) for g in self.gens)

    @functools.cached_property
    def _compound(self) -> bool:
        """Whether ``expand`` writes a product of the atoms otherwise than as their
        product: an atom it makes a sum or product, or the inverse of a sum (it multiplies
        out a term's denominators into one)."""
        return any(g.is_Add or g.is_Mul or g.is_Pow and g.exp.is_negative and g.base.is_Add
                   for g in self.expanded)

    def value(self, p, point: dict) -> complex:
        """``p`` at ``point`` (symbol -> number), each atom evaluated by sympy once and
        the polynomial in floating point."""
        used = {k for monom in p.monoms() for k, n in enumerate(monom) if n}
        atoms = {k: complex(self.expanded[k].xreplace(point).evalf()) for k in used}
        total = 0j
        for monom, coeff in p.items():
            term = complex(float(coeff))
            for k, n in enumerate(monom):
                if n:
                    term *= atoms[k] ** n
            total += term
        return total

    def diff(self, p, x):
        """d p / d x by the chain rule over the atoms."""
        out = self.ring.zero
        for g, dg in self.partials[x]:
            out += p.diff(g) * dg
        return out


def _atoms(expr, found: dict) -> None:
    """Add the atoms (``Polynomials``) of ``expr`` to ``found``, in the order met (with
    cos(u) for sin(u) and sin(u) for cos(u))."""
    import sympy as sp

    if expr.is_Add or expr.is_Mul:
        for a in expr.args:
            _atoms(a, found)
    elif expr.is_Pow and expr.exp.is_Integer:
        if expr.exp > 0:
            _atoms(expr.base, found)
        else:
            found.setdefault(_inverse(expr)[0])
    elif not expr.is_Rational:
        found.setdefault(expr)
        if isinstance(expr, (sp.sin, sp.cos)):  # both, for sin^2 + cos^2 = 1
            found.setdefault(sp.cos(expr.args[0]) if isinstance(expr, sp.sin)
                             else sp.sin(expr.args[0]))


def _inverse(power) -> tuple:
    """(atom, n) with b^-k = atom^n as ``expand`` writes it: (b^-1, k) for a base b that is
    no sum, (1/expand(b^k), 1) for a sum."""
    import sympy as sp

    b, k = power.base, int(-power.exp)
    return (1 / sp.expand(b ** k), 1) if b.is_Add else (b ** -1, k)


def quadratic_form(T, qd, ring: Polynomials | None = None) -> list:
    """M with T = q'^T M q' / 2 as rows of elements of ``ring`` (default: T's atoms), read
    off T's terms; a term not of second degree in the rates ``qd`` is an InputError (T
    is not a quadratic form)."""
    import sympy as sp

    ring = Polynomials([T, *qd]) if ring is None else ring
    n = len(qd)
    M = [[ring.ring.zero for _ in range(n)] for _ in range(n)]
    rates = {ring.index[v]: i for i, v in enumerate(qd)}
    hidden = [k for k, g in enumerate(ring.gens) if k not in rates and g.has(*qd)]
    for monom, coeff in ring.element(sp.sympify(T)).items():
        found = [i for k, i in rates.items() for _ in range(monom[k])]
        if len(found) != 2 or any(monom[k] for k in hidden):
            term = ring.expr(ring.ring({monom: coeff}))
            raise InputError("kinetic energy T", f"must be a quadratic form in the rates "
                             f"{', '.join(map(str, qd))}; it has the term {term}")
        i, j = sorted(found)
        rest = tuple(0 if k in rates else e for k, e in enumerate(monom))
        M[i][j] += ring.ring({rest: coeff * (2 if i == j else 1)})
        M[j][i] = M[i][j]
    return M


def derivatives(M, q, diff) -> list:
    """[dM/dq_k for each k] of M (rows of lists), entry by entry by ``diff(entry, q_k)``
    (M's symmetry used)."""
    n = len(M)
    out = []
    for x in q:
        d = [[None] * n for _ in range(n)]
        for i in range(n):
            for j in range(i, n):
                d[i][j] = d[j][i] = diff(M[i][j], x)
        out.append(d)
    return out


def christoffel(dM, qd, finish):
    """C(q, q') by the Christoffel symbols of the first kind (module docstring) of the
    ``derivatives`` dM of M, each entry sum_k (...) q'_k / 2 passed through ``finish``
    (expanded and its common factors taken out)."""
    import sympy as sp

    n = len(qd)
    return sp.Matrix(n, n, lambda i, j: finish(sum(
        (dM[k][i][j] + dM[j][i][k] - dM[i][j][k]) * qd[k] for k in range(n)) / 2))


def velocity_terms(dM, qd, ring: Polynomials) -> list:
    """C q' of the ring ``derivatives`` dM of M without forming C: row i is
    sum_(j <= k) c_ijk q'_j q'_k with c_ijk = dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i (halved
    where j = k), the Christoffel sum with its symmetric pairs merged; ring elements."""
    n = len(qd)
    v = [ring.element(x) for x in qd]
    half = ring.ring.domain(1, 2)
    rows = []
    for i in range(n):
        row = ring.ring.zero
        for j in range(n):
            for k in range(j, n):
                c = dM[k][i][j] + dM[j][i][k] - dM[i][j][k]
                if c:
                    row += c * v[j] * v[k] * (half if j == k else 1)
        rows.append(row)
    return rows


#: a kinetic energy of at most this many operations (sympy's ``count_ops``: every thesis
#: system's, literature model's and shipped description's, 18-176) has M by sympy's
#: ``simplify`` of its Hessian and C q' + G by the textbook sum, the expressions these
#: numbers were always computed from (to the last bit); a larger one (a cart with three
#: links: 312, five: 1772) has the structural path: M read off the quadratic form and
#: ``tidy``, C q' by the Christoffel symbols. The same equation either way
#: (tests/test_lagrange.py holds both to LagrangesMethod).
SIMPLIFY_OPS = 200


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
    #: whether the structural path's M is ``tidy`` (printed) or left expanded (for a
    #: morph limit that expands it in epsilon anyway)
    tidy: bool = True

    @functools.cached_property
    def small(self) -> bool:
        """Whether T has at most ``SIMPLIFY_OPS`` operations."""
        import sympy as sp

        return sp.count_ops(self.T) <= SIMPLIFY_OPS

    @functools.cached_property
    def ring(self) -> Polynomials:
        """T, V and the rates as polynomials in their atoms (the structural path)."""
        return Polynomials([self.T, self.V, *self.qd], self.q)

    @functools.cached_property
    def _quadratic(self) -> list:
        """M's entries as elements of ``ring`` (rows of lists)."""
        return quadratic_form(self.T, self.qd, self.ring)

    @functools.cached_property
    def mass_matrix(self):
        """M = d^2 T / dq' dq': ``simplify`` of the Hessian for a small T, else read off
        the quadratic form, each entry ``tidy`` (expanded unless ``tidy``)."""
        import sympy as sp

        if self.small:
            return sp.sympify(sp.hessian(self.T, self.qd)).applyfunc(simplified)
        n, M, done = len(self.q), self._quadratic, {}
        for i in range(n):
            for j in range(i, n):
                done[i, j] = (tidy_element(self.ring, M[i][j]) if self.tidy
                              else self.ring.expr(M[i][j]))
        return sp.Matrix(n, n, lambda i, j: done[min(i, j), max(i, j)])

    @functools.cached_property
    def unsimplified_mass_matrix(self):
        """M for its values, not its print: the Hessian of a small T as it comes, else the
        quadratic form's entries expanded (``mass_matrix`` without its ``simplify`` or
        ``tidy``)."""
        import sympy as sp

        if self.small:
            return sp.hessian(self.T, self.qd)
        n, M = len(self.q), self._quadratic
        return sp.Matrix(n, n, lambda i, j: self.ring.expr(M[i][j]))

    @functools.cached_property
    def gravity(self):
        """G = dV/dq (in ``ring`` on the structural path)."""
        import sympy as sp

        if self.small:
            return sp.Matrix([sp.diff(self.V, qi) for qi in self.q])
        return sp.Matrix([self.ring.expr(p) for p in self._gravity])

    @functools.cached_property
    def _gravity(self) -> list:
        V = self.ring.element(self.V)
        return [self.ring.diff(V, x) for x in self.q]

    @functools.cached_property
    def _derivatives(self):
        """[dM/dq_k]: sympy's of M for a small T, the ring's of its elements else."""
        if self.small:
            M = self.mass_matrix.tolist()
            return derivatives(M, self.q, lambda e, x: e.diff(x))
        return derivatives(self._quadratic, self.q, self.ring.diff)

    @functools.cached_property
    def coriolis_matrix(self):
        """C(q, q'), the Christoffel symbols of M (``christoffel``): C q' = bias - G."""
        import sympy as sp

        if self.small:
            return christoffel(self._derivatives, self.qd,
                               lambda e: sp.factor_terms(sp.expand(e)))
        return christoffel(self._derivatives, [self.ring.element(v) for v in self.qd],
                           lambda p: sp.factor_terms(self.ring.expr(p)))

    @functools.cached_property
    def bias(self):
        """C(q, q') q' + G(q) = (d/dq dT/dq') q' - dT/dq + dV/dq: that sum for a small T,
        else ``velocity_terms`` + G in the ring."""
        import sympy as sp

        if not self.small:
            rows = velocity_terms(self._derivatives, self.qd, self.ring)
            return sp.Matrix([self.ring.expr(r + g) for r, g in zip(rows, self._gravity)])
        dT = [sp.diff(self.T, v) for v in self.qd]
        return sp.Matrix([sum(sp.diff(dT[i], qj) * vj for qj, vj in zip(self.q, self.qd))
                          - sp.diff(self.T, self.q[i]) + sp.diff(self.V, self.q[i])
                          for i in range(len(self.q))])


@functools.lru_cache(maxsize=None)
def simplified(entry):
    """sympy's ``simplify`` of one entry of a small T's Hessian, derived once for every
    process (``morphval.cache``; and once in this one): the same entry comes back from
    every Lagrangian of the same T (a system's check, its document, its dimensionless
    form, a test's own), each seconds of ``simplify``. ``sp.simplify`` of the matrix is
    this of each entry of its ``sympify`` (an immutable matrix: ``Matrix._eval_simplify``),
    and an equal entry is the same expression (sympy's ``==`` is structural: 1.0 is not 1)."""
    import sympy as sp

    return cache.stored("lagrange.simplified", entry, lambda: sp.simplify(entry))


# --------------------------------------------------------------------------
# Exact simplification where the structure is known
def lowered(ring: Polynomials, p, f, g):
    """``p`` with every power f^n, n >= 2, of the generator f written f^(n mod 2)
    (1 - g^2)^(n div 2): sin^2 = 1 - cos^2 (f = sin(x), g = cos(x)) or the reverse."""
    R = ring.ring
    k, pythagoras = ring.index[f], R.one - ring.generator(g) ** 2
    out = R.zero
    for monom, coeff in p.items():
        n = monom[k]
        if n < 2:
            out += R({monom: coeff})
        else:
            out += R({monom[:k] + (n % 2,) + monom[k + 1:]: coeff}) * pythagoras ** (n // 2)
    return out


def _squared(ring: Polynomials, p) -> list:
    """The angles x of which ``p`` has a power >= 2 of sin(x) or cos(x) (where
    sin^2 + cos^2 = 1 can shorten it), in sympy's order."""
    import sympy as sp

    high = {k for monom in p.monoms() for k, n in enumerate(monom) if n >= 2}
    return sorted({ring.gens[k].args[0] for k in high
                   if isinstance(ring.gens[k], (sp.sin, sp.cos))}, key=sp.default_sort_key)


def _shortest(ring: Polynomials, p):
    """For each angle x in turn, the shortest (sympy's ``count_ops`` of its expression)
    of ``p`` and its rewritings by sin(x)^2 = 1 - cos(x)^2 and by cos(x)^2 = 1 - sin(x)^2
    (``lowered``; only angles ``_squared`` can shorten)."""
    import sympy as sp

    for x in _squared(ring, p):
        s, c = sp.sin(x), sp.cos(x)
        p = min([p, lowered(ring, p, s, c), lowered(ring, p, c, s)],
                key=lambda e: sp.count_ops(ring.expr(e)))
    return p


def _absolute(ring: Polynomials, p) -> bool:
    """``absolute_angles`` of the element ``p``."""
    import sympy as sp

    angle = {k: g.args[0] for k, g in enumerate(ring.expanded) if isinstance(g, (sp.sin, sp.cos))}
    for monom in p.monoms():
        angles = {angle[k] for k, n in enumerate(monom) if n and k in angle}
        if len(angles) > 1 and any(a.is_Add for a in angles):
            return True
    return False


def _plain(ring: Polynomials, p) -> bool:
    """Whether every atom ``p`` has is a symbol or a function that sympy's ``factor_terms``
    leaves as it is (so that ``_factor_terms`` is its exact counterpart)."""
    import sympy as sp

    used = {k for monom in p.monoms() for k, n in enumerate(monom) if n}
    return all(g.is_Symbol or (g.is_Function and sp.factor_terms(g) == g)
               for g in (ring.expanded[k] for k in used))


def _factor_terms(ring: Polynomials, p):
    """sympy's ``factor_terms`` of ``ring.expr(p)`` (radical=False, clear=False,
    fraction=True, sign=True) computed on p's coefficients and exponents: the rational
    content (``Add.as_content_primitive``), a common sign, then the greatest common
    monomial and its rational content (``gcd_terms``), each taken out as sympy's own
    ``_keep_coeff`` writes it; the very expression, without rewriting each of the
    terms as sympy's does. An element of one term or with other atoms (``_plain``)
    goes to sympy."""
    from functools import reduce
    from math import gcd, lcm

    import sympy as sp
    from sympy.core.mul import _keep_coeff

    if len(p) < 2 or not _plain(ring, p):
        return sp.factor_terms(ring.expr(p))
    R, Q = ring.ring, ring.ring.domain

    def content(x):
        cs = x.coeffs()
        return (reduce(gcd, (int(c.numerator) for c in cs), 0),
                reduce(lcm, (int(c.denominator) for c in cs), 1))

    n, d = content(p)
    con, prim = sp.Integer(1), p
    if (n, d) != (1, 1):
        con, prim = sp.Rational(n, d), p * Q(d, n)
        if d != 1 and any(int((c / n).denominator) == 1 for c in p.coeffs()):
            con, prim = sp.Integer(n), p * Q(1, n)
    if all(c < 0 for c in prim.coeffs()):
        con, prim = -con, -prim
    n, d = content(prim)
    monos = prim.monoms()
    low = tuple(min(m[k] for m in monos) for k in range(R.ngens))
    quotient = R({tuple(e - m for e, m in zip(monom, low)): c * Q(d, n)
                  for monom, c in prim.items()})
    coeff, numer = sp.Rational(n, d), quotient
    if d != 1 and any(int((c / d).denominator) == 1 for c in quotient.coeffs()):
        coeff, numer = sp.Integer(n), quotient * Q(1, d)
    factors = sp.Mul(*[g ** e for g, e in zip(ring.expanded, low) if e])
    inner = _keep_coeff(coeff, factors * ring.expr(numer), clear=False)
    return _keep_coeff(con, inner, clear=False, sign=True)


def absolute_angles(expr) -> bool:
    """Whether a term of the expanded ``expr`` multiplies sines or cosines of two angles
    one of which is a sum (cos(q1) cos(q1 + q2): a system stated in absolute angles)."""
    import sympy as sp

    for term in sp.Add.make_args(expr):
        angles = {f.args[0] for f in sp.Mul.make_args(term) for f in [f.as_base_exp()[0]]
                  if isinstance(f, (sp.sin, sp.cos))}
        if len(angles) > 1 and any(a.is_Add for a in angles):
            return True
    return False


def tidy(expr):
    """An exact simplification of a polynomial in parameters, rates and the sines and
    cosines of angles (an entry of M): expanded, sin^2 + cos^2 = 1 used where it shortens
    (``_shortest``), also after the angle-sum formulas where a term multiplies functions
    of a sum and another angle (cos(q1) cos(q1 + q2) + sin(q1) sin(q1 + q2) = cos(q2), of
    a system stated in absolute angles), and common factors taken out
    (``factor_terms``): a few expansions where ``simplify`` searches, and none where
    the expression is already in relative angles without squares. The algebra is the
    ring's of the expression's atoms (``Polynomials``, ``tidy_element``)."""
    import sympy as sp

    e = sp.expand(expr)
    ring = Polynomials([e])
    return tidy_element(ring, ring.element(e))


def tidy_element(ring: Polynomials, p):
    """``tidy`` of an element ``p`` of ``ring``."""
    import sympy as sp

    candidates = [(ring, _shortest(ring, p))]
    if _absolute(ring, p):
        summed = sp.expand(sp.expand_trig(ring.expr(p)))
        other = Polynomials([summed])
        candidates.append((other, _shortest(other, other.element(summed))))
        candidates = [min(candidates, key=lambda c: sp.count_ops(c[0].expr(c[1])))]
    return _factor_terms(*candidates[0])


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
