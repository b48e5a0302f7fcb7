"""Automatic dimensional analysis (``morphval.mechanism.dimensions``) against the thesis.

For each of the seven thesis systems: Buckingham's count n - rank, the thesis's groups
k1..k9 (Tables 3.1, 4.1, 5.1, 6.1) against the automatic ones (each a monomial in the
other; the parameters the thesis fixes by assumption are the only ones left over),
gamma, and the printed dimensionless equations against the automatic ones after the
change of coordinates q_n = S (q - q0), up to a constant factor per row. Then bad
input, a property test on random unit matrices, and damping.
"""
import functools

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from morphval import systems as S
from morphval.checks.derivation import is_zero
from morphval.errors import InputError
from morphval.mechanism import dimensions as dm
from morphval.mechanism.system import DescribedSystem
from morphval.mechanism.description import Hinge, Link, Mechanism, Parameter
from morphval.systems.base import sympy_backend
from morphval.systems.lagrange import Lagrangian

#: each system's coordinate units: angles, and the slides r (ball on the beam) and x (cart)
UNITS = {"ball_beam": ("rad", "m"), "ball_arc": ("rad", "rad"), "cart_pole": ("m", "rad"),
         "cart_pole_fa": ("m", "rad"), "rotary_pendulum": ("rad", "rad"),
         "pendubot": ("rad", "rad"), "two_link": ("rad", "rad")}
#: the parameters the thesis sets by assumption instead of grouping them: the point-mass
#: second link Lc2 = L2, I2 = 0 of the dimensionless arms (sections 5.1.2 and 6.3)
ASSUMED = {"pendubot": {"Lc2", "I2"}, "two_link": {"Lc2", "I2"}}


def test_units_table_covers_the_thesis_systems():
    assert set(UNITS) == {n for n, c in S.SYSTEMS.items() if not issubclass(c, DescribedSystem)}


@functools.lru_cache(maxsize=None)
def setup(name):
    """(class, parameter symbols, Lagrangian, automatic dimensionless form, thesis groups)."""
    cls = S.lookup(name)
    p = cls.Params.symbols()
    lag = cls.lagrangian(p)
    if name in ASSUMED:  # the dimensionless arms: a point-mass second link
        point = {p.Lc2: p.L2, p.I2: 0}
        lag = Lagrangian(lag.q, lag.qd, lag.T.subs(point), lag.V.subs(point), lag.B)
    d = dm.dimensionless(lag, dm.system_parameters(cls), UNITS[name], dm.system_repeating(cls))
    thesis = {k: v for k, v in cls.groups(p, sympy_backend()).items() if k != "gamma"}
    return cls, p, lag, d, thesis


def product(groups, exponents):
    return sp.Mul(*[g.expression ** x for g, x in zip(groups, exponents)])


# ---- the groups -------------------------------------------------------------
@pytest.mark.parametrize("name", list(UNITS))
def test_group_count_is_n_minus_rank(name):
    cls, p, *_ = setup(name)
    params = dm.system_parameters(cls)
    D, names = dm.dimension_matrix(params)
    assert names == cls.Params.names()
    rank = np.linalg.matrix_rank(np.array(D.tolist(), dtype=float))
    groups = dm.pi_groups(params, dm.system_repeating(cls), symbols=vars(p))
    assert len(groups) == len(params) - rank and rank == 3
    for g in groups:  # each exponent vector is in D's nullspace: dimensionless
        assert D * sp.Matrix(g.exponents) == sp.zeros(3, 1)
        plain = g.expression.subs({s: sp.Symbol(s.name) for s in g.expression.free_symbols})
        assert g.symbol.name == g.name == f"pi_{g.parameter}" and sp.sympify(g.ratio) == plain


@pytest.mark.parametrize("name", list(UNITS))
def test_thesis_groups_are_monomials_in_the_automatic_ones(name):
    *_, d, thesis = setup(name)
    for k, expr in thesis.items():
        x = dm.monomial_exponents(expr, d.groups)
        assert sp.simplify(expr / product(d.groups, x)) == 1, k


@pytest.mark.parametrize("name", list(UNITS))
def test_automatic_groups_are_monomials_in_the_thesis_ones_but_the_assumed(name):
    """Every automatic group is a monomial in the thesis's groups, except exactly those of
    the parameters no thesis group contains, which are the ones fixed by assumption;
    with those groups added, every automatic group is."""
    cls, p, _, d, thesis = setup(name)
    in_thesis = set().union(*[{s.name for s in e.free_symbols} for e in thesis.values()])
    left_over = set(cls.Params.names()) - in_thesis - set(d.repeating)
    assert left_over == ASSUMED.get(name, set())
    bases = list(thesis.values())
    outside = set()
    for g in d.groups:
        try:
            x = dm.monomial_exponents(g.expression, bases)
        except InputError:
            outside.add(g.parameter)
            continue
        assert sp.simplify(g.expression / sp.Mul(*[b ** e for b, e in zip(bases, x)])) == 1
    assert outside == left_over
    extra = [g.expression for g in d.groups if g.parameter in outside]
    for g in d.groups:
        dm.monomial_exponents(g.expression, bases + extra)


@pytest.mark.parametrize("name", list(UNITS))
def test_gamma_is_sqrt_of_reference_length_over_g(name):
    cls, p, _, d, _ = setup(name)
    gamma = cls.groups(p, sympy_backend())["gamma"]
    assert sp.simplify(d.gamma - gamma) == 0
    assert sp.simplify(dm.time_scale(dm.system_parameters(cls), dm.system_repeating(cls),
                                     symbols=vars(p)) - gamma) == 0
    L, m, g = (getattr(p, n) for n in dm.system_repeating(cls))
    assert dm.monomial_exponents(gamma, [L, m, g]) == (sp.Rational(1, 2), 0, sp.Rational(-1, 2))


# ---- the equations ----------------------------------------------------------
@pytest.mark.parametrize("name", list(UNITS))
def test_dimensionless_equations_are_in_the_groups_only(name):
    """No parameter is left, repeating or not: the proof the equations are dimensionless."""
    *_, d, _ = setup(name)
    allowed = {g.symbol for g in d.groups} | set(d.q) | set(d.qd)
    for part in (d.T, d.V, d.mass_matrix, d.coriolis, d.gravity, d.input_matrix):
        assert sp.sympify(part).free_symbols <= allowed


@functools.lru_cache(maxsize=None)
def both_forms(name):
    """The printed dimensionless equations and the automatic ones in the thesis's
    coordinates q_t = S (q - q0) and inputs u_N = s_u u, both in the automatic groups."""
    cls, p, _, d, thesis = setup(name)
    xp = sympy_backend()
    k = cls().group_symbols("dimensionless")
    k_to_pi = {getattr(k, n): sp.Mul(*[g.symbol ** x for g, x in
                                       zip(d.groups, dm.monomial_exponents(e, d.groups))])
               for n, e in thesis.items()}
    terms = cls.scaling_terms(p, xp)
    qt = [sp.Symbol(n, real=True) for n in cls.dimensionless_coordinates]
    qtd = [sp.Symbol(f"{n}_d", real=True) for n in cls.dimensionless_coordinates]
    # q_n = q / scale and q = q0 + q_t / S: dq_n/dq_t = 1 / (S scale), dimensionless
    A = [d.to_groups(1 / (s * c)) for s, c in zip(terms["S"], d.coordinate_scales)]
    state = {**{qn: d.to_groups(q0 / c) + a * x for qn, q0, c, a, x in
                zip(d.q, terms["q0"], d.coordinate_scales, A, qt)},
             **{v: a * x for v, a, x in zip(d.qd, A, qtd)}}
    # u = input_unit u_n = u_N / s_u, so u_n = u_N / (s_u input_unit)
    columns = sp.diag(*[1 / d.to_groups(s * unit) for s, unit in zip(terms["s_u"], d.input_units)])
    mine = {"M": d.mass_matrix.xreplace(state) * sp.diag(*A),
            "Cqd": d.coriolis.xreplace(state), "G": d.gravity.xreplace(state),
            "B": d.input_matrix * columns}
    e = cls().equations("dimensionless", symbolic=True)
    theirs = {"M": e.mass_matrix(qt), "Cqd": e.bias(qt, qtd) - e.gravity(qt),
              "G": e.gravity(qt), "B": e.input_matrix()}
    theirs = {n: sp.Matrix(v).xreplace(k_to_pi) for n, v in theirs.items()}
    return mine, theirs, qt + qtd, d


@pytest.mark.parametrize("name", list(UNITS))
def test_printed_dimensionless_form_is_the_automatic_one_up_to_row_factors(name):
    mine, theirs, state, _ = both_forms(name)
    for i in range(len(mine["M"].tolist())):
        factor = sp.simplify(theirs["M"][i, i] / mine["M"][i, i])
        assert not factor.free_symbols & set(state), (i, factor)  # a constant factor
        for part in mine:
            assert is_zero(theirs[part][i, :] - factor * mine[part][i, :]), (name, part, i)


@pytest.mark.parametrize("name", list(UNITS))
def test_printed_dimensionless_form_numerically(name, rng):
    """At random groups and states each row of the printed equations is one number times
    the automatic row (the same number at every state)."""
    mine, theirs, state, d = both_forms(name)
    groups = sorted(set().union(*[m.free_symbols for m in mine.values()]) - set(state), key=str)
    args = groups + state
    f = {n: sp.lambdify(args, sp.Matrix.hstack(*[m[n] for m in (mine, theirs)]), "numpy") for n in mine}
    for _ in range(3):
        values = list(rng.uniform(0.5, 2.0, len(groups)))
        ratios = []
        for _ in range(10):
            x = values + list(rng.uniform(-np.pi, np.pi, len(state)))
            rows = []
            for n in mine:
                both = np.asarray(f[n](*x), dtype=float)
                half = both.shape[1] // 2
                rows.append((both[:, :half], both[:, half:]))
            ours = np.hstack([a for a, _ in rows])
            printed = np.hstack([b for _, b in rows])
            big = np.abs(ours) > 1e-9
            ratio = np.divide(printed, ours, out=np.zeros_like(ours), where=big)
            for i in range(ours.shape[0]):
                r = ratio[i][big[i]]
                assert np.allclose(r, r[0], rtol=1e-10), (name, i)
                assert np.allclose(printed[i][~big[i]], 0, atol=1e-9)
                ratios.append((i, r[0]))
        for i in {i for i, _ in ratios}:
            row = [r for j, r in ratios if j == i]
            assert np.allclose(row, row[0], rtol=1e-10)  # the same factor at every state


# ---- bad input ------------------------------------------------------------
PENDULUM = [("m", "kg"), ("l", "m"), ("g", "m/s^2")]
BAD = [
    (lambda: dm.dimension_matrix([("m", "kilogramz")]), r"parameter m: unknown unit 'kilogramz'"),
    (lambda: dm.dimension_matrix([("i", "A")]), r"parameter i: unit 'A' has dimension \[current\]"),
    (lambda: dm.pi_groups(PENDULUM + [("L", "m")], repeating=("l", "L", "g")),
     r"repeating: l, L, g are not dimensionally independent"),
    (lambda: dm.pi_groups(PENDULUM, repeating=("m", "ll", "g")),
     r"repeating variable: must be one of m, l, g, got 'll'; did you mean 'l'\?"),
    (lambda: dm.pi_groups(PENDULUM, repeating=("m", "l")), r"repeating: m, l span 2 of the 3"),
    (lambda: dm.pi_groups([("m", "kg"), ("l", "m")]), r"repeating: the mechanism has no gravity parameter"),
    (lambda: dm.pi_groups([("m", "kg"), ("m", "m")]), r"parameters: duplicate name 'm'"),
    (lambda: dm.monomial_exponents(sp.Symbol("a") + 1, []), r"expr: a \+ 1 is not a monomial"),
]


@pytest.mark.parametrize("call,message", BAD)
def test_bad_input_is_a_one_line_input_error(call, message):
    with pytest.raises(InputError, match=message) as info:
        call()
    assert "\n" not in str(info.value)


def _pendulum(T_extra=0):
    m, l, g = sp.symbols("m l g", positive=True)
    q, v = sp.symbols("theta theta_d", real=True)
    T = m * l ** 2 * v ** 2 / 2 + T_extra
    return Lagrangian([q], [v], T, m * g * l * sp.cos(q), sp.Matrix([[1]]))


def test_pendulum_and_its_bad_lagrangians():
    d = dm.dimensionless(_pendulum(), PENDULUM, ("rad",), ("l", "m", "g"))
    assert d.groups == () and d.mass_matrix == sp.Matrix([[1]]) and d.input_units[0] == sp.Symbol(
        "g", positive=True) * sp.Symbol("l", positive=True) * sp.Symbol("m", positive=True)
    with pytest.raises(InputError, match=r"kinetic energy T: is not dimensionless .* remain"):
        dm.dimensionless(_pendulum(sp.Symbol("m", positive=True)), PENDULUM, ("rad",))
    with pytest.raises(InputError, match=r"coordinate unit: must be one of rad, m, got 'deg'"):
        dm.dimensionless(_pendulum(), PENDULUM, ("deg",))
    with pytest.raises(InputError, match=r"coordinate_units: needs one unit per coordinate"):
        dm.dimensionless(_pendulum(), PENDULUM, ("rad", "m"))
    with pytest.raises(InputError, match=r"symbol 'll' is neither a parameter .*did you mean 'l'"):
        dm.dimensionless(_pendulum(sp.Symbol("ll")), PENDULUM, ("rad",))


# ---- any units: a property --------------------------------------------------
@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(*[st.integers(-2, 2)] * 3), min_size=1, max_size=6), st.data())
def test_random_dimension_matrices(columns, data):
    """Random (mass, length, time) exponents: n - rank groups, each dimensionless by pint."""
    units = [" ".join(f"{b}^{e}" for b, e in zip(("kg", "m", "s"), c) if e) or "rad" for c in columns]
    params = [(f"p{j}", u) for j, u in enumerate(units)]
    D = np.array(columns, dtype=float).T
    rank = np.linalg.matrix_rank(D)
    repeating = []
    for j in range(len(columns)):  # a greedy independent set, then a permutation of it
        if np.linalg.matrix_rank(D[:, repeating + [j]]) > len(repeating):
            repeating.append(j)
    repeating = data.draw(st.permutations([f"p{j}" for j in repeating]))
    groups = dm.pi_groups(params, repeating)
    assert len(groups) == len(columns) - rank
    from morphval.mechanism.units import registry

    ureg = registry()
    values = {n: ureg.Quantity(1.0 + j, u) for j, (n, u) in enumerate(params)}
    for g in groups:
        quantity = sp.lambdify([sp.Symbol(n, positive=True) for n, _ in params], g.expression)(
            *values.values())
        residue = dict(ureg.Quantity(quantity).dimensionality)  # float powers: round-off
        assert all(abs(e) < 1e-9 for e in residue.values()), (g.ratio, residue)
    if rank < len(columns):  # one more variable than the rank: dependent, refused
        dependent = repeating + [next(n for n, _ in params if n not in repeating)]
        with pytest.raises(InputError, match="not dimensionally independent"):
            dm.pi_groups(params, dependent)


# ---- damping ------------------------------------------------------------------
def test_damping_becomes_its_own_group():
    """A damped pendulum: D_n = D gamma / (m_ref g L_ref) (row and rate scaled), pi_c."""
    from morphval.mechanism.derive import derive

    mech = Mechanism("damped", parameters=(Parameter("m", "kg", 1.0), Parameter("l", "m", 0.5),
                                           Parameter("c", "N m s", 0.1), Parameter("g", "m/s^2", 9.81)),
                     bodies=(Link("rod", length="l", mass="m", com="l"),),
                     joints=(Hinge("theta", "world", "rod", zero="down", damping="c"),))
    lag = derive(mech)
    d = dm.dimensionless(lag, [(p.name, p.unit) for p in mech.parameters], ("rad",), ("l", "m", "g"))
    (pi_c,) = d.groups
    m, l, c, g = (p.symbol() for p in mech.parameters)
    assert d.lagrangian.damping == sp.Matrix([[pi_c.symbol]])
    assert sp.simplify(pi_c.expression - c / (m * l * sp.sqrt(g * l))) == 0
