"""The morph found (``morphval.mechanism.limit``) against the thesis's morphed forms.

For the four morphing systems and every growth family, from nothing but each system's
stated Lagrangian: the coordinate that morphs and its q*, the limit against the
printed morphed form (``System.equations("morphed")``, with the target's mass ratio
as ``checks.derivation.check_morph`` takes it) in the target's coordinates up to a
constant factor per row, symbolically and at random states; the order against the
family's ``expected_order`` and ``checks.derivation.convergence_order``; the cart the
lever leaves behind; section 7.1's three conditions. Then families under which the
morph fails, the families' numeric growth, the expansions, and the described arms'
limits written as mechanisms (``target_mechanism``): their own equations are the
limit, and they are the thesis's cart-poles.
"""
import dataclasses
import functools
import json

import numpy as np
import pytest
import sympy as sp

from morphval import systems as S
from morphval.checks import derivation
from morphval.errors import InputError
from morphval.mechanism import dimensions as dm
from morphval.mechanism import limit
from morphval.mechanism.system import DescribedSystem
from morphval.mechanism.derive import derive
from morphval.mechanism.examples import CART_POLE, PENDUBOT, TWO_LINK
from morphval.systems.base import sympy_backend
from morphval.systems.lagrange import Lagrangian

from conftest import MORPH_CASES

UNITS = {"ball_arc": ("rad", "rad"), "rotary_pendulum": ("rad", "rad"),
         "pendubot": ("rad", "rad"), "two_link": ("rad", "rad")}
CASES = [(name, f) for name in UNITS for f in S.lookup(name).family_names()]
ARMS = ("pendubot", "two_link")


def test_cases_are_the_thesis_morphs():
    thesis = [(n, f) for n, f in MORPH_CASES if not issubclass(S.lookup(n), DescribedSystem)]
    assert sorted(CASES) == sorted(thesis)


def family(name, family_name):
    return limit.family_of(S.get(name), family_name)


@functools.lru_cache(maxsize=None)
def thesis_limit(name, family_name):
    """(system, parameter symbols, scaling terms, thesis signs, Limit) from the stated
    Lagrangian; the arms' second link a point mass, as their dimensionless forms have it.
    The sign of rho is the thesis's (that of S in Tables 3.1-6.1): a Lagrangian has no +X."""
    cls = S.lookup(name)
    p = cls.Params.symbols()
    lag = cls.lagrangian(p)
    if name in ARMS:
        point = {p.Lc2: p.L2, p.I2: 0}
        lag = Lagrangian(lag.q, lag.qd, lag.T.subs(point), lag.V.subs(point), lag.B)
    terms = cls.scaling_terms(p, sympy_backend())
    P = getattr(p, cls.growth_parameter)
    signs = {c: int(sp.sign(s)) for c, s in zip(cls.coordinates, terms["S"])
             if P in sp.sympify(s).free_symbols}
    L = limit.morph(lag, dm.system_parameters(cls), UNITS[name], family(name, family_name),
                    dm.system_repeating(cls), sign=signs)
    return cls(), p, terms, signs, L


def in_pi(L, expr):
    """A monomial in the parameters as a product of the limit's groups."""
    x = dm.monomial_exponents(expr, L.groups)
    return sp.Mul(*[g.symbol ** e for g, e in zip(L.groups, x)])


@functools.lru_cache(maxsize=None)
def both_limits(name, family_name):
    """The limit and the printed morphed form, both in the target's coordinates
    (q_original = D q_target, rows times D) and in the automatic groups."""
    system, p, terms, _, L = thesis_limit(name, family_name)
    k = system.group_symbols("dimensionless")
    to_pi = {getattr(k, n): in_pi(L, v) for n, v in system.groups(p, sympy_backend()).items()
             if n != "gamma"}
    ratio = {}
    if name in ARMS:  # the target's mass ratio, lim (k1 k9^2 + k8), as check_morph has it
        sub = derivation.growth_substitution(system, family_name)
        ratio = {k.k1: sp.limit((k.k1 * k.k9 ** 2 + k.k8).subs(sub), derivation.EPSILON, 0)}
    qt = [sp.Symbol(n, real=True) for n in system.target.dimensionless_coordinates]
    qtd = [sp.Symbol(f"{n}_d", real=True) for n in system.target.dimensionless_coordinates]
    m = system.equations("morphed", symbolic=True)
    theirs = {"M": m.mass_matrix(qt), "Cqd": m.bias(qt, qtd) - m.gravity(qt),
              "G": m.gravity(qt), "B": m.input_matrix()}
    theirs = {n: sp.Matrix(v).subs(ratio, simultaneous=True).xreplace(to_pi) for n, v in theirs.items()}
    D = sp.diag(*system.target_signs)
    state = {**dict(zip(L.q, D * sp.Matrix(qt))), **dict(zip(L.qd, D * sp.Matrix(qtd)))}
    # u_N = s_u u (the thesis's input) and F_n = factor u / unit (the limit's)
    eps = limit.epsilon()
    grow = {g.symbol: 1 / eps for g in L.groups if g.parameter == L.parameter}
    columns = [sp.expand(f / L.dimensionless.to_groups(s * u).xreplace(grow))
               for f, s, u in zip(L.inputs, terms["s_u"], L.dimensionless.input_units)]
    assert all(eps not in c.free_symbols for c in columns)
    mine = {"M": D * L.mass_matrix.xreplace(state) * D, "Cqd": D * L.coriolis.xreplace(state),
            "G": D * L.gravity.xreplace(state), "B": D * L.input_matrix * sp.diag(*columns)}
    return mine, theirs, qt + qtd


# ---- the thesis's four morphs -------------------------------------------------
@pytest.mark.parametrize("name,family_name", CASES)
def test_the_thesis_coordinate_morphs_about_the_thesis_star(name, family_name):
    system, p, terms, signs, L = thesis_limit(name, family_name)
    morphed = [c for c in L.coordinates if c.morphed]
    assert [c.original for c in morphed] == list(signs)
    for c in morphed:  # q = q* + sign (L_ref / P) rho: rho = S (q - q0) in the limit
        i = system.coordinates.index(c.original)
        assert c.star == terms["q0"][i] and c.sign == signs[c.original]
        lever = getattr(p, system.reference_length) / getattr(p, L.parameter)
        assert c.scale == c.sign * lever
        assert sp.limit(terms["S"][i] * c.scale, getattr(p, L.parameter), sp.oo) == 1


@pytest.mark.parametrize("name,family_name", CASES)
def test_limit_is_the_printed_morphed_form_up_to_row_factors(name, family_name):
    mine, theirs, state = both_limits(name, family_name)
    for i in range(mine["M"].shape[0]):
        factor = sp.simplify(theirs["M"][i, i] / mine["M"][i, i])
        assert not factor.free_symbols & set(state), (i, factor)
        for part in mine:
            assert derivation.is_zero(theirs[part][i, :] - factor * mine[part][i, :]), (part, i)


@pytest.mark.parametrize("name,family_name", CASES)
def test_limit_is_the_printed_morphed_form_numerically(name, family_name, rng):
    mine, theirs, state = both_limits(name, family_name)
    groups = sorted(set().union(*[v.free_symbols for v in (*mine.values(), *theirs.values())])
                    - set(state), key=str)
    f = [sp.lambdify(groups + state, sp.Matrix.hstack(*[d[n] for n in mine]), "numpy")
         for d in (mine, theirs)]
    for _ in range(3):
        values = list(rng.uniform(0.5, 2.0, len(groups)))
        factors = None
        for _ in range(10):
            x = values + list(rng.uniform(-np.pi, np.pi, len(state)))
            ours, printed = (np.asarray(g(*x), dtype=float) for g in f)
            big = np.abs(ours) > 1e-9
            ratio = np.where(big, printed / np.where(big, ours, 1), np.nan)
            rows = np.array([np.nanmean(r) for r in ratio])
            assert np.allclose(printed, rows[:, None] * ours, atol=1e-9, rtol=1e-10)
            factors = rows if factors is None else factors
            assert np.allclose(rows, factors, rtol=1e-10)  # the same factor at every state


@pytest.mark.parametrize("name,family_name", CASES)
def test_order_is_the_expected_and_the_derived_one(name, family_name):
    system, *_, L = thesis_limit(name, family_name)
    expected = system.growth_family(family_name).expected_order
    assert L.order == expected == derivation.convergence_order(system, family_name)


@pytest.mark.parametrize("name,family_name", CASES)
def test_the_three_sufficient_conditions_hold(name, family_name):
    L = thesis_limit(name, family_name)[-1]
    assert L.morphs and set(L.conditions) == {"coordinates", "mass_matrix", "potential"}
    assert all(c.holds and c.reason for c in L.conditions.values())


@pytest.mark.parametrize("name,family_name", [c for c in CASES if c[0] != "ball_arc"])
def test_cart_mass_is_the_targets(name, family_name):
    """The cart-pole targets: the cart mass is ``target_params``' m_c at the defaults, and
    its ratio the morphed form's k1 (for the arms lim k1 k9^2 + k8: k1/3 for the rod)."""
    system, p, *_, L = thesis_limit(name, family_name)
    (cart,) = L.cart_masses
    values = {getattr(p, n): v for n, v in system.params.asdict().items()}
    assert float(cart.mass.xreplace(values)) == pytest.approx(system.target_params(family_name).m_c)
    k = system.group_symbols("dimensionless")
    if name in ARMS:
        sub = derivation.growth_substitution(system, family_name)
        ratio = sp.limit((k.k1 * k.k9 ** 2 + k.k8).subs(sub), derivation.EPSILON, 0)
        assert ratio == (k.k1 / 3 if family_name == "uniform_rod" else k.k1)
    else:
        ratio = k.k1
    k1 = in_pi(L, system.groups(p, sympy_backend())["k1"])
    assert sp.simplify(cart.ratio - ratio.xreplace({k.k1: k1})) == 0
    assert cart.carried == (p.m_p if name == "rotary_pendulum" else p.m2)  # the pendulum


def test_the_arc_leaves_no_cart_behind():
    """The ball on the arc: all of lim M_rho,rho (m + J_B/R_o^2, the rolling ball) is the
    ball's, which also moves with theta: no mass is left on the grown lever."""
    _, p, *_, L = thesis_limit("ball_arc", "fixed")
    (cart,) = L.cart_masses
    assert cart.mass == 0 and sp.simplify(cart.carried - (p.m + p.J_B / p.R_o ** 2)) == 0


def test_asdict_is_json_and_latex_has_the_equation():
    L = thesis_limit("pendubot", "uniform_rod")[-1]
    d = json.loads(json.dumps(L.asdict()))
    assert d["order"] == 1 and d["coordinates"][0]["star"] == "pi"
    assert d["cart_masses"][0]["ratio"] == "pi_m1/3"
    assert all(c["holds"] for c in d["conditions"].values())
    assert r"\ddot{q}" in L.latex() and r"\rho" in L.latex()


def test_the_equilibria_are_found_without_the_printed_mass_matrix(monkeypatch):
    """Which hinges grow like P^2, and where, is read off the leading powers of the raw
    Hessian of T: the printed (``simplify``d) dimensionless M is never formed on the way to
    a limit (it was 40% of a described system's limit), and the limit is the same."""
    expected = limit.morph_mechanism(PENDUBOT, limit.Family.hold("L1"), ("L2", "m2", "g"))

    def printed(self):
        raise AssertionError("the printed M was formed")
    monkeypatch.setattr(dm.Dimensionless, "mass_matrix", property(printed))
    L = limit.morph_mechanism(PENDUBOT, limit.Family.hold("L1"), ("L2", "m2", "g"))
    assert L.star == expected.star and L.order == expected.order == 1
    for f in ("mass_matrix", "coriolis", "gravity", "input_matrix"):
        assert getattr(L, f) == getattr(expected, f)


# ---- when the morph fails ----------------------------------------------------
#: link 1 of fixed density: m1 ~ L1^3, so M_rho,rho ~ L1^3 and V ~ L1^4
DENSE = limit.Family("dense", "L1", rules={"m1": "d1*L1**3", "Lc1": "L1/2", "I1": "d1*L1**5/12"},
                     held={"d1": ("kg/m^3", "m1/L1**3")})


def test_a_link_of_fixed_density_does_not_morph():
    L = limit.morph_mechanism(PENDUBOT, DENSE, ("L2", "m2", "g"))
    assert L.conditions["coordinates"].holds
    assert not L.conditions["mass_matrix"].holds and "rho, rho] grows like epsilon^-3" in \
        L.conditions["mass_matrix"].reason
    assert not L.conditions["potential"].holds and not L.morphs and L.order is None
    with pytest.raises(InputError, match=r"limit: does not morph \(mass_matrix"):
        limit.target_mechanism(PENDUBOT, L)


def test_a_growing_mass_on_a_slide_has_no_finite_coordinate():
    """A cart whose mass grows like P^2: no rescaled angle can keep its coordinate finite."""
    m, d, P, l, g = sp.symbols("m d P l g", positive=True)
    x, v = sp.symbols("x x_d", real=True)
    lag = Lagrangian([x], [v], (m + d * P ** 2) * v ** 2 / 2, sp.Integer(0), sp.Matrix([[1]]))
    params = [("m", "kg"), ("d", "kg/m^2"), ("P", "m"), ("l", "m"), ("g", "m/s^2")]
    L = limit.morph(lag, params, ("m",), limit.Family.hold("P"), ("l", "m", "g"))
    assert not L.conditions["coordinates"].holds and "x: a length" in L.conditions["coordinates"].reason
    assert not L.conditions["mass_matrix"].holds


# ---- families ------------------------------------------------------------------
@pytest.mark.parametrize("name,family_name", CASES)
def test_family_grows_as_the_system_does(name, family_name):
    system = S.get(name)
    P = 7.5 * system.reference()
    ours = family(name, family_name).grow(system.params.asdict(), P)
    theirs = system.grow(P, family_name).params.asdict()
    assert ours.keys() == theirs.keys()
    assert all(ours[n] == pytest.approx(theirs[n], rel=1e-13) for n in ours)


PARAMS = [(p.name, p.unit) for p in PENDUBOT.parameters]
BAD_FAMILIES = [
    (limit.Family.hold("L11"), r"family 'fixed': parameter: must be one of .*did you mean 'L1'"),
    (limit.Family.hold("L2"), r"L2 is a repeating variable; it cannot grow"),
    (limit.Family.hold("m1"), r"m1 must be a length"),
    (limit.Family("f", "L1", rules={"m2": "m2*2"}), r"family 'f': rule: must be one of"),
    (limit.Family("f", "L1", rules={"Lc1": "L1 - e"}, held={"e": ("kg", "L1 - Lc1")}),
     r"held e \(unit kg\): is not dimensionless"),
    (limit.Family("f", "L1", rules={"Lc1": "m1"}), r"rule Lc1: is not dimensionless"),
    (limit.Family("f", "L1", rules={"Lc1": "L1 - e9"}), r"unknown parameter 'e9'"),
]


@pytest.mark.parametrize("bad,message", BAD_FAMILIES)
def test_bad_family_is_an_input_error(bad, message):
    with pytest.raises(InputError, match=message) as info:
        limit.morph(derive(PENDUBOT), PARAMS, ("rad", "rad"), bad, ("L2", "m2", "g"))
    assert "\n" not in str(info.value)


def test_star_and_sign_are_checked():
    lag = derive(PENDUBOT)
    with pytest.raises(InputError, match=r"star: q2 has no growing lever; only q1 do"):
        limit.morph(lag, PARAMS, ("rad", "rad"), family("pendubot", "tip"), ("L2", "m2", "g"), star={"q2": 0})
    with pytest.raises(InputError, match=r"sign of q1: must be \+1 or -1, got 2"):
        limit.morph(lag, PARAMS, ("rad", "rad"), family("pendubot", "tip"), ("L2", "m2", "g"), sign={"q1": 2})
    hanging = limit.morph(lag, PARAMS, ("rad", "rad"), family("pendubot", "tip"), ("L2", "m2", "g"), star={"q1": 0})
    assert hanging.coordinates[0].star == 0 and hanging.morphs  # the hanging arm morphs too


# ---- the expansions --------------------------------------------------------------
def test_laurent_coefficients_are_sympys_series():
    eps = limit.epsilon()
    a, r, q = sp.symbols("a rho q", real=True)
    for expr in [(a / eps ** 2 + 1 / eps) * sp.cos(sp.pi - eps * r + q),
                 sp.sin(eps * r) ** 2 / eps ** 3 + a * sp.cos(q + 2 * eps * r) / eps,
                 (1 + a * eps) ** 2 * sp.sin(sp.pi / 2 + eps * r) / eps]:
        series = sp.expand(sp.series(expr, eps, 0, limit.MAX_ORDER + 1).removeO())
        ours = sum(c * eps ** k for k, c in limit.laurent(expr).items())
        assert sp.simplify(sp.expand(ours) - series) == 0


# ---- described arms: the limit as a mechanism -------------------------------------
#: described arm -> its thesis system and the cart-pole it morphs to
DESCRIBED = {"pendubot_described": (PENDUBOT, "pendubot", "cart_pole"),
             "two_link_described": (TWO_LINK, "two_link", "cart_pole_fa")}
TARGET_CASES = [(m, f, s) for m in DESCRIBED for f in ("tip", "uniform_rod") for s in ("X", "thesis")]


@functools.lru_cache(maxsize=None)
def described_limit(mech_name, family_name, signs):
    """The described arm's Limit and target; ``signs`` "X" (rho along +X, from the
    geometry) or "thesis" (the sign of the thesis's S)."""
    mech, thesis, _ = DESCRIBED[mech_name]
    sign = None
    if signs == "thesis":
        cls = S.lookup(thesis)
        terms = cls.scaling_terms(cls.Params.symbols(), sympy_backend())
        sign = {"q1": int(sp.sign(terms["S"][0]))}
    L = limit.morph_mechanism(mech, family(thesis, family_name), ("L2", "m2", "g"), sign=sign)
    return L, limit.target_mechanism(mech, L)


@pytest.mark.parametrize("mech_name,family_name,signs", TARGET_CASES)
def test_target_mechanism_equations_are_the_limit(mech_name, family_name, signs):
    L, target = described_limit(mech_name, family_name, signs)
    assert target.name == f"{mech_name}_target" and L.order == 1 and L.morphs
    d = dm.dimensionless(derive(target), [(p.name, p.unit) for p in target.parameters],
                         limit.joint_units(target), ("L2", "m2", "g"))
    state = {**dict(zip(d.q, L.q)), **dict(zip(d.qd, L.qd))}
    for ours, theirs in ((d.mass_matrix, L.mass_matrix), (d.coriolis, L.coriolis),
                         (d.gravity, L.gravity), (d.input_matrix, L.input_matrix)):
        assert derivation.is_zero(ours.xreplace(state) - theirs)


@pytest.mark.parametrize("mech_name,family_name,signs", TARGET_CASES)
def test_target_mechanism_is_the_thesis_cart_pole(mech_name, family_name, signs):
    """With the thesis's sign of rho the target is its cart-pole up to ``target_signs``; with
    rho along +X it is the cart-pole with theta = -q2 (the pole's angle counterclockwise):
    the thesis's two-link rho increases toward -X, its target the cart-pole's mirror image.
    Each input changes sign with the coordinate it drives (the two-link's u2 = -tau_theta
    in the mirror)."""
    L, target = described_limit(mech_name, family_name, signs)
    _, thesis, cart_pole = DESCRIBED[mech_name]
    system = S.lookup(thesis)
    assert L.coordinates[0].sign == (-1 if signs == "X" else int(
        sp.sign(system.scaling_terms(system.Params.symbols(), sympy_backend())["S"][0])))
    D = sp.diag(*(system.target_signs if signs == "thesis" else (1, -1)))
    lag = derive(target)
    s = {p.name: p.symbol() for p in target.parameters}
    point = {s[n]: v for n, v in (("Lc2", s["L2"]), ("I2", 0)) if n in s}
    cp = S.lookup(cart_pole).Params.symbols()
    cart = sp.sympify(target.body("cart").mass, locals=s)
    to_target = {cp.m_c: cart, cp.m_p: s["m2"], cp.l: s["L2"], cp.g: s["g"]}
    e = S.lookup(cart_pole)().equations("full", symbolic=True)
    qt, qtd = lag.q, lag.qd  # the cart-pole's (x, theta) = D (x, q2)
    q, qd = list(D * sp.Matrix(qt)), list(D * sp.Matrix(qtd))
    Bcp = sp.Matrix(e.input_matrix())  # an input flips with the coordinate it drives
    driven = [next(i for i in range(Bcp.rows) if Bcp[i, j] != 0) for j in range(Bcp.cols)]
    Du = sp.diag(*[D[i, i] for i in driven])
    theirs = {"M": D * e.mass_matrix(q) * D, "bias": D * e.bias(q, qd), "B": D * Bcp * Du}
    ours = {"M": lag.mass_matrix, "bias": lag.bias, "B": lag.B}
    for n in ours:
        assert derivation.is_zero(ours[n].xreplace(point) - theirs[n].xreplace(to_target)), n


def test_target_mechanism_refuses_what_it_cannot_write():
    L, _ = described_limit("pendubot_described", "tip", "X")
    with pytest.raises(InputError, match=r"limit: is not a limit of 'cart_pole_described'"):
        limit.target_mechanism(CART_POLE, L)
    mid = dataclasses.replace(PENDUBOT.joints[1], at="L1/2")
    mech = dataclasses.replace(PENDUBOT, name="pendubot_mid", joints=(PENDUBOT.joints[0], mid))
    with pytest.raises(InputError, match=r"joint 'q2': must hang at the lever's end \(L1, 0\) of 'link1'"):
        limit.target_mechanism(mech, limit.morph_mechanism(mech, family("pendubot", "tip"), ("L2", "m2", "g")))
