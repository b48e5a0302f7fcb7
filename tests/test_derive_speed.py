"""The fast symbolic path (``lagrange.Polynomials``: expansions, derivatives, the Laurent
expansion in epsilon and ``factor_terms`` done on exponent dictionaries) gives sympy's
very expressions, and the morph of a cart with five links is the cart with four links
its lever leaves behind (``morphval bench``'s ``derive.5`` times it)."""
import random

import sympy as sp

from morphval.mechanism import dimensions, limit
from morphval.mechanism.derive import derive
from morphval.mechanism.description import Actuator, Hinge, Link, Mechanism, PointMass, Slide
from morphval.mechanism.examples import cart_chain
from morphval.systems import lagrange
from morphval.systems.lagrange import Lagrangian, Polynomials

x, y, z, q, r = sp.symbols("x y z q r", real=True)
ATOMS = [x, y, 1 / z, sp.sin(q), sp.cos(q), sp.cos(q + r), sp.sin(2 * q + r), 1 / (y + z)]


def polynomials(count: int, seed: int = 0):
    """Random sums of products of ``ATOMS``' powers with rational coefficients, some left
    unexpanded (a power of a sum)."""
    rng = random.Random(seed)
    for _ in range(count):
        e = 0
        for _ in range(rng.randint(2, 6)):
            c = sp.Rational(rng.choice([-6, -3, -2, -1, 1, 2, 3, 4, 9]), rng.choice([1, 2, 3, 4, 8]))
            e += c * sp.Mul(*[rng.choice(ATOMS) ** rng.randint(0, 2) for _ in range(3)])
        yield e * (x + sp.cos(q)) ** rng.randint(0, 2)


def _value(e, seed: int):
    """``e`` at a random point (rationals in [1/2, 2], 30 digits)."""
    rng = random.Random(seed)
    point = {s: sp.Rational(rng.randint(16, 64), 32) for s in sorted(e.free_symbols, key=str)}
    return complex(sp.N(e.xreplace(point), 30))


def test_the_ring_expands_and_differentiates_as_sympy():
    """An element's expression is sympy's ``expand`` of the expression to the last node
    (srepr; equal where a sum is inverted, whose expanded form sympy writes as the
    product came), and d/dq in the ring (the chain rule over the atoms) is sympy's
    derivative (at random points, to 1e-20: an identity to rounding, a wrong term by
    order one)."""
    identical = 0
    for k, e in enumerate(polynomials(40)):
        ring = Polynomials([e], [q, x])
        p = ring.element(e)
        if any(a.exp < 0 and a.base.is_Add for a in e.atoms(sp.Pow)):
            assert abs(_value(ring.expr(p) - e, k)) < 1e-20
        else:
            assert sp.srepr(ring.expr(p)) == sp.srepr(sp.expand(e))
            identical += 1
        for v in (q, x):
            assert abs(_value(ring.expr(ring.diff(p, v)) - sp.diff(e, v), k)) < 1e-20
    assert identical > 12
    assert abs(_value(ring.expr(ring.diff(p, q)) - sp.diff(e, x), 0)) > 1e-3  # it can fail


def test_factor_terms_is_sympys_own():
    """``_factor_terms`` (content, sign and common monomial from the exponents) writes the
    very expression sympy's ``factor_terms`` writes, on random polynomials and on every
    entry of a cart with three links' M and C q'."""
    lag = derive(cart_chain(3))
    ring = Polynomials([lag.T, *lag.qd], lag.q)
    M = lagrange.quadratic_form(lag.T, lag.qd, ring)
    rows = lagrange.velocity_terms(lagrange.derivatives(M, lag.q, ring.diff), lag.qd, ring)
    entries = [ring.expr(p) for p in rows] + [ring.expr(p) for row in M for p in row]
    plain = [e for e in polynomials(300, seed=1) if not e.has(z)]  # no inverse atoms
    for e in entries + plain:
        e = sp.expand(e)
        ring = Polynomials([e])
        assert sp.srepr(lagrange._factor_terms(ring, ring.element(e))) == \
            sp.srepr(sp.factor_terms(e)), e


def test_laurent_expansion_is_the_series():
    """The Laurent coefficients in epsilon (Taylor polynomials substituted and collected
    in the ring) are sympy's ``series``' (an independent expansion)."""
    eps = limit.epsilon()
    a, b = sp.symbols("a b", positive=True)
    expr = (a / eps ** 2 * sp.cos(sp.pi / 3 + eps * q) + b * sp.sin(q + eps * r) / eps
            + (a + eps * b) ** 3 * sp.cos(r) ** 2)
    mine = limit.laurent(expr)
    series = sp.expand(sp.series(expr, eps, 0, limit.MAX_ORDER + 1).removeO())
    assert sp.expand(sum(c * eps ** k for k, c in mine.items()) - series) == 0
    assert min(mine) == -2 and max(mine) <= limit.MAX_ORDER


def _four_links_on_a_carriage() -> Mechanism:
    """The expected target: the cart m_c on x, a carriage on it sliding rho along +X (the
    grown lever's tip), links 2..5 on the carriage as in ``cart_chain``; the carriage
    carries link 1's mass m1 (its kinetic energy corrected below: link 1's centre moves
    with x + rho/2, not with the carriage)."""
    chain = cart_chain(5)
    params = tuple(p for p in chain.parameters if p.name not in ("L1", "I1"))
    bodies = [PointMass("cart", "m_c"), PointMass("carriage", "m1")]
    joints = [Slide("x", "world", "cart"), Slide("rho", "cart", "carriage")]
    parent = "carriage"
    for i in range(2, 6):
        bodies.append(Link(f"link{i}", length=f"L{i}", mass=f"m{i}", com=f"L{i}/2",
                           inertia=f"I{i}"))
        joints.append(Hinge(f"q{i}", parent, f"link{i}", zero="up" if i == 2 else 0.0))
        parent = f"link{i}"
    return Mechanism("four_links", parameters=params, bodies=tuple(bodies), joints=tuple(joints),
                     actuators=(Actuator("F", joint="x"),))


def test_a_cart_with_five_links_morphs_into_four_links_on_a_carriage():
    """As L1 grows (everything else held) the upright link 1 becomes the slide rho of its
    tip; the limit's M, C q', G and B (expanded in epsilon) are those of the target
    derived directly by Lagrange: the cart, a carriage at x + rho carrying links 2..5,
    and link 1's mass m1 moving with its centre x + rho/2 (its inertia I1 and its weight,
    a constant, drop out). About 10 s on two loaded cores (40 s before the ring)."""
    chain = cart_chain(5)
    lim = limit.morph_mechanism(chain, limit.Family.hold("L1"))
    assert lim.morphs and lim.star == {"q1": 0}
    assert [c.name for c in lim.coordinates] == ["x_n", "rho", "q2_n", "q3_n", "q4_n", "q5_n"]
    target = _four_links_on_a_carriage()
    lag = derive(target)
    x_d, rho_d = lag.qd[:2]
    m1 = target.symbols()["m1"]
    T = lag.T + m1 / 2 * ((x_d + rho_d / 2) ** 2 - (x_d + rho_d) ** 2)
    expected = dimensions.dimensionless(
        Lagrangian(lag.q, lag.qd, sp.expand(T), lag.V, lag.B),
        [(p.name, p.unit) for p in target.parameters], limit.joint_units(target),
        lim.repeating)
    rename = {**dict(zip(expected.q, lim.q)), **dict(zip(expected.qd, lim.qd))}
    mine = {"M": lim.mass_matrix, "Cqd": lim.coriolis, "G": lim.gravity, "B": lim.input_matrix}
    theirs = {"M": expected.mass_matrix, "Cqd": expected.coriolis, "G": expected.gravity,
              "B": expected.input_matrix}
    for key in mine:
        diff = (mine[key] - theirs[key].xreplace(rename)).applyfunc(dimensions.trig_normal)
        assert diff == sp.zeros(*diff.shape), key
    wrong = theirs["M"].xreplace(rename) + sp.diag(0, 1, 0, 0, 0, 0) / 100
    assert (mine["M"] - wrong).applyfunc(dimensions.trig_normal) != sp.zeros(6, 6)
