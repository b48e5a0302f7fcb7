"""Shared helpers of the equation ledger (sympy)."""
import random

import sympy as sp
from sympy import sin, cos, pi, Rational, Matrix, symbols, simplify

from morphval.systems.lagrange import Lagrangian

#: the numeric screen's random points (its own generator: importing this module seeds nothing)
DRAW = random.Random(0)

RESULTS = []


def ddt(expr, qs, qds, qdds):
    """Total time derivative of expr(q, qd) (expr may not depend on qdd)."""
    expr = sp.sympify(expr)
    out = 0
    for q, qd, qdd in zip(qs, qds, qdds):
        out += sp.diff(expr, q) * qd + sp.diff(expr, qd) * qdd
    return out


def lagrange(T, V, qs, qds, qdds, tidy=None):
    """The list of d/dt dL/dqd - dL/dq (generalized forces on the right): M qdd + C qd + G,
    Lagrange's equation as the package forms it (morphval.systems.lagrange.Lagrangian:
    M read off T, C q' by the Christoffel symbols of M, G = dV/dq), expanded.

    M is the Hessian of T as it comes (every relation is proved exactly, whatever its form;
    sympy's simplify of it, the package's ``mass_matrix``, took most of a script's time), each
    entry rewritten exactly by ``tidy`` where given (for a script that prints residuals of
    relations on M)."""
    lag = Lagrangian(list(qs), list(qds), T, V, None)
    M = lag.unsimplified_mass_matrix
    if tidy is not None:
        M = M.applyfunc(tidy)
    return list((M * Matrix(qdds) + lag.bias).applyfunc(sp.expand))


def split_MCG(E, qds, qdds):
    """Split EOM list E (without tau) into M, C*qd, G."""
    E = Matrix(E)
    M = E.jacobian(Matrix(qdds))
    zero = {v: 0 for v in list(qds) + list(qdds)}
    G = E.subs(zero)
    Cq = E - M * Matrix(qdds) - G
    return M.applyfunc(sp.expand), Cq.applyfunc(sp.expand), G.applyfunc(sp.expand)


def is_zero(e):
    """Whether e vanishes identically: proved by ``circle_zero``, else not nonzero at four
    random rational points (to 30 digits) and simplified to zero."""
    e = sp.sympify(e)
    if e == 0 or circle_zero(e):
        return True
    free = sorted(e.free_symbols, key=str)
    for _ in range(4):
        vals = {s: sp.Rational(DRAW.randint(11, 97), DRAW.randint(7, 31)) for s in free}
        try:
            v = complex(e.subs(vals).evalf(30))
        except Exception:
            v = None
        if v is not None and abs(v) > 1e-18:
            return False
    z = sp.simplify(sp.expand(sp.expand_trig(e)))
    if z == 0:
        return True
    z = sp.trigsimp(z)
    return z == 0 or sp.simplify(z) == 0


def circle_zero(e):
    """An exact proof that e vanishes identically (True), or "not shown" (False).

    Each angle that is the sum, difference or integer multiple of others (checked by
    ``sp.cancel``) is written by the addition formulas in terms of them; the sine and cosine
    of each remaining angle become variables s, c on the unit circle, and every c**k is
    replaced by c**(k % 2) * (1 - s**2)**(k // 2), an identity on the circle. What is left is
    the unique normal form modulo the s**2 + c**2 - 1: e vanishes identically if it is 0."""
    e = sp.expand(e)
    angles = sorted({f.args[0] for f in e.atoms(sp.sin, sp.cos)},
                    key=lambda x: (sp.count_ops(x), sp.default_sort_key(x)))
    basis, parts = [], {}
    for x in angles:  # simplest first, so that a compound angle finds its parts
        parts[x] = _parts(x, basis)
        if parts[x] is None:
            basis.append(x)
    s = {x: sp.Dummy('s', real=True) for x in basis}
    c = {x: sp.Dummy('c', real=True) for x in basis}

    def sine_cosine(x):
        if x in s:
            return s[x], c[x]
        how, a, b = parts[x]
        sa, ca = sine_cosine(a)
        if how == 'times':  # sin(n a), cos(n a) from (cos a + i sin a)**n (de Moivre)
            z = sp.expand((ca + sp.I * sa) ** abs(b))
            sn, cn = sp.im(z), sp.re(z)
            return (sn if b > 0 else -sn), cn
        sb, cb = sine_cosine(b)
        sign = 1 if how == 'plus' else -1
        return sa * cb + sign * ca * sb, ca * cb - sign * sa * sb

    rewrite = {}
    for x in angles:
        sx, cx = sine_cosine(x)
        rewrite[sin(x)], rewrite[cos(x)] = sx, cx
    p = sp.expand(sp.numer(sp.together(e.xreplace(rewrite))))
    circle = set(s.values()) | set(c.values())
    if p == 0:
        return True
    if not basis or p.atoms(sp.Function) or any(
            not q.exp.is_Integer for q in p.atoms(sp.Pow) if q.base.free_symbols & circle):
        return False
    cs = list(c.values())
    sine_of = {c[x]: s[x] for x in basis}
    normal = 0
    for powers, coefficient in sp.Poly(p, *cs).as_dict().items():
        term = coefficient
        for cx, k in zip(cs, powers):
            term *= cx ** (k % 2) * (1 - sine_of[cx] ** 2) ** (k // 2)
        normal += term
    return sp.expand(normal) == 0


def _parts(x, basis):
    """('plus' | 'minus', a, b) with x = a + b or a - b, or ('times', a, n) with x = n a, for
    a, b among ``basis``; None if x is none of these."""
    for i, a in enumerate(basis):
        n = sp.cancel(x / a)
        if n.is_Integer:
            return 'times', a, int(n)
        for b in basis[i + 1:]:
            for how, sign in (('plus', 1), ('minus', -1)):
                if sp.cancel(x - a - sign * b) == 0:
                    return how, a, b
            if sp.cancel(x - b + a) == 0:
                return 'minus', b, a
    return None


def limit(e, point):
    """The limit of e as the symbols of ``point`` (symbol -> number) go, one after the other, to
    their values (sympy's limits nested in that order): their values where e is continuous
    there (``_continuous``: the limits are then the value whatever the order), else sympy's."""
    e = sp.sympify(e)
    if _continuous(e, tuple(point)):
        return e.subs(point)
    for x, value in point.items():
        e = sp.limit(e, x, value)
    return e


def _continuous(e, xs):
    """Whether e is made of the symbols xs by sums, products, powers of natural exponents,
    sines and cosines, with what is free of xs (so continuous in xs wherever that is defined)."""
    if not e.has(*xs) or e in xs:
        return True
    if e.is_Add or e.is_Mul:
        return all(_continuous(a, xs) for a in e.args)
    if e.is_Pow:
        return e.exp.is_Integer and e.exp > 0 and _continuous(e.base, xs)
    return isinstance(e, (sp.sin, sp.cos)) and _continuous(e.args[0], xs)


def chk(name, expr, note="", erratum=None):
    """Record whether expr (printed - derived) vanishes.

    ``erratum`` names the erratum (morphval.errata) this printed relation
    inherits: it must fail, and is reported as ERRATUM instead of FAIL.
    """
    if isinstance(expr, sp.MatrixBase):
        ok = all(is_zero(x) for x in expr)
    else:
        ok = is_zero(expr)
    if erratum:
        tag = f"ERRATUM-HOLDS {erratum}" if ok else f"ERRATUM {erratum}"
    else:
        tag = "PASS" if ok else "FAIL"
    line = f"{tag}  {name}" + (f"   [{note}]" if note else "")
    if not ok:  # the residual only where it is shown (simplify is most of a script's time)
        resid = ([sp.simplify(sp.expand_trig(x)) for x in expr] if isinstance(expr, sp.MatrixBase)
                 else sp.simplify(sp.expand_trig(expr)))
        line += f"\n        residual (printed - derived) = {resid}"
    print(line, flush=True)
    RESULTS.append((name, ok, note))
    return ok


def summary(title):
    print("\n==== %s: %d checks, %d FAIL ====" % (title, len(RESULTS), sum(1 for r in RESULTS if not r[1])))
    for n, ok, note in RESULTS:
        if not ok:
            print("   FAIL", n, note)
