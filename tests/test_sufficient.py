"""Section 7.2's sufficient conditions (C1: M_d positive definite, C2: V_d positive
definite near the equilibrium) along the growth of the two energy-based laws."""
import dataclasses
import json
import math

import numpy as np
import pytest
import sympy as sp

import controllers
from controllers import pendubot_ida_pbc as ida
from controllers.controlled_lagrangian import ROTARY_GAINS, cl_desired_mass, cl_desired_potential
from morphval.checks import morph
from morphval.errors import InputError
from morphval.studies import pair
from morphval.studies import sufficient as SU
from morphval.studies.controller_morphing import desired_mass_track
from morphval.systems import lookup

#: measured relative gaps of the numerical M_d and Hess V_d at L1 = 5000 m from their
#: symbolic limits: 9.1e-6 (tip), 8.0e-7 (uniform_rod) and 7.9e-3 (both); the bounds
#: leave a two-fold margin. The gaps fall as 1/L1 (fitted slopes within 0.01 of -1).
PENDUBOT_GAP = {"M_d": 2e-5, "V_d": 1.6e-2}

POINT_KEYS = {"value", "M_d", "M_d_eigenvalues", "M_d_pd", "M_d_pd_half_width", "M_d_limit_gap",
              "V_d_hessian", "V_d_hessian_eigenvalues", "V_d_pd", "V_d_limit_gap", "stabilized",
              "spectral_abscissa", "locally_stable"}


@pytest.fixture(scope="module")
def rotary():
    """Three values over the default three decades (each closed loop runs 300 t/gamma)."""
    return SU.conditions("rotary_pendulum",
                         values=morph.default_values(lookup("rotary_pendulum")(), points=3))


@pytest.fixture(scope="module", params=["tip", "uniform_rod"])
def pendubot(request):
    """Four values over the default three decades, 5 to 5000 m."""
    return SU.conditions("pendubot", family=request.param,
                         values=morph.default_values(lookup("pendubot")(), points=4))


def test_pendubot_md_limit_is_eq_5_3_2_indefinite_and_the_study_fails_at_large_L1(pendubot):
    base = lookup("pendubot")()
    k1 = base.cart_mass_ratio(pendubot["family"])
    gains = pair.held_laws(None, base, base, pendubot["family"])[0].gains
    lim = pendubot["limit"]["M_d"]
    assert np.allclose(lim["matrix"], ida.desired_mass_matrix_m(k1, gains), rtol=1e-12, atol=0)
    assert lim["determinant"] == pytest.approx(-gains.k ** 2 * (k1 + 1) ** 2, rel=1e-9)
    assert not lim["positive_definite"]
    assert not pendubot["limit"]["V_d_hessian"]["positive_definite"]  # k_pn [[4, 2], [2, 1]]
    last = pendubot["points"][-1]
    assert not (last["stabilized"] or last["locally_stable"] or last["M_d_pd"])
    assert last["V_d_pd"]  # C2 holds at every finite L1, also where the loop fails


def test_rotary_conditions_hold_in_the_limit_and_it_stabilizes_at_every_R(rotary):
    assert rotary["limit"]["M_d"]["positive_definite"]
    assert rotary["limit"]["V_d_hessian"]["positive_definite"]
    for p in rotary["points"]:
        assert p["M_d_pd"] and p["V_d_pd"] and p["stabilized"] and p["locally_stable"]
    assert rotary["pd_interval"]["ends"] == [["scan", "scan"]]
    lam, kappa = 1 + lookup("rotary_pendulum")().dimensionless_groups().k1, ROTARY_GAINS.kappa
    # M_d is PD exactly inside eq 4.1.14's singularity cos^2 = lambda/(kappa + 1)
    assert rotary["points"][0]["M_d_pd_half_width"] == pytest.approx(
        math.acos(math.sqrt(lam / (kappa + 1))), abs=1e-9)


def test_symbolic_limits_equal_the_numerical_values_at_large_P(rotary, pendubot):
    for p in rotary["points"]:  # the dimensionless M_d, V_d hold no R: exact at every R
        assert p["M_d_limit_gap"] < 1e-14 and p["V_d_limit_gap"] < 1e-14
    pts = pendubot["points"]
    assert pts[-1]["M_d_limit_gap"] < PENDUBOT_GAP["M_d"]
    assert pts[-1]["V_d_limit_gap"] < PENDUBOT_GAP["V_d"]
    values = [p["value"] for p in pts]
    for key in ("M_d_limit_gap", "V_d_limit_gap"):
        slope = np.polyfit(np.log(values), np.log([p[key] for p in pts]), 1)[0]
        assert slope == pytest.approx(-1.0, abs=0.02)


def test_c1_marks_the_pendubots_local_stability(pendubot):
    """M_d loses definiteness at the upright exactly where the linearized closed loop
    turns unstable (det M_d = 0 is also the law's singularity)."""
    assert pendubot["agreement"]["C1"]["agrees_with_local"] == len(pendubot["points"])
    base, family = lookup("pendubot")(), pendubot["family"]
    root = pendubot["pd_interval"]["intervals"][-1][1]
    assert pendubot["pd_interval"]["ends"][-1][1] == "root"
    assert root == pytest.approx({"tip": 8.8634, "uniform_rod": 22.002}[family], rel=1e-4)

    def abscissa(L1):
        original = base.grow(L1, family)
        return SU.spectral_abscissa(original, pair.held_laws(None, base, original, family)[0])
    assert abscissa(root * (1 - 1e-3)) < 0 < abscissa(root * (1 + 1e-3))


def test_pd_half_width_agrees_with_the_desired_mass_track(pendubot):
    track = desired_mass_track([p["value"] for p in pendubot["points"]], pendubot["family"])
    for p, r in zip(pendubot["points"], track["points"]):
        assert p["M_d_pd"] == r["positive_definite_upright"]
        if p["M_d_pd"]:  # the track's grid (2 pi/720) gives the first angle past the edge
            assert 0 <= r["pd_half_width"] - p["M_d_pd_half_width"] <= 2 * math.pi / 720


def _cl_energy_rate(system, law, form, rng, n=40):
    """Per random state: (dE_d/dt along the closed loop, -c lambda (s' + p cos theta')^2,
    the term the law omits), with E_d = 1/2 q'^T M_d q' + V_d (module docstring)."""
    s, th = sp.symbols("s theta", real=True)
    Md = sp.Matrix(cl_desired_mass(law.constants, law.gains, sp.cos(th)))
    Vd = cl_desired_potential(law.constants, law.gains, s, th)
    Md_f, dMd_f = sp.lambdify(th, Md), sp.lambdify(th, Md.diff(th))
    grad_f = sp.lambdify((s, th), [Vd.diff(s), Vd.diff(th)])
    alpha, beta, lam, D = law.constants
    g = law.gains
    p = beta / lam * (g.kappa + (g.xi - 1) / g.xi)
    eq = system.equations(form, family="fixed")
    out = []
    for _ in range(n):
        q, qd = rng.uniform(-0.8, 0.8, 2), rng.uniform(-1, 1, 2)
        qdd = eq.accelerations(q, qd, law(0.0, q, qd))
        rate = qd @ Md_f(q[1]) @ qdd + 0.5 * qd[1] * qd @ dMd_f(q[1]) @ qd + np.dot(grad_f(*q), qd)
        c2 = math.cos(q[1]) ** 2
        B = (alpha - beta ** 2 * c2 / lam) / g.xi
        omitted = -g.epsilon * D * lam ** 2 / beta ** 2 * B * p * math.sin(q[1]) / (
            alpha - beta ** 2 * (g.kappa + 1) * c2 / lam)
        M = np.array(eq.mass_matrix(q), float)
        out.append((rate, -law.c * lam * (qd[0] + p * math.cos(q[1]) * qd[1]) ** 2,
                    -qd @ Md_f(q[1]) @ np.linalg.solve(M, [omitted, 0.0])))
    return np.array(out)


def test_the_rotary_law_is_the_controlled_lagrangian_of_m_d_and_v_d(rng):
    """On the morphed rotary pendulum (k2 = 0) E_d's rate is -c lambda (s' + p cos
    theta')^2 exactly, up to the law's omitted p sin(theta) term when eps != 0."""
    base = lookup("rotary_pendulum")()
    for gains in (dataclasses.replace(ROTARY_GAINS, epsilon=0.0), ROTARY_GAINS):
        law = controllers.make(None, base, "morphed", gains)
        rate, dissipation, omitted = _cl_energy_rate(base, law, "morphed", rng).T
        assert np.all(dissipation <= 0)
        assert np.allclose(rate, dissipation + omitted, rtol=1e-9, atol=1e-14)


def test_at_finite_R_the_rotary_closed_loop_departs_from_it_as_k2_squared():
    base = lookup("rotary_pendulum")()
    gains = dataclasses.replace(ROTARY_GAINS, epsilon=0.0)
    residual = []
    for R in (20.0, 200.0):  # k2 = l/R = 1.1e-2, 1.1e-3
        system = base.grow(R, "fixed")
        law = controllers.make(None, system, "dimensionless", gains)
        rate, dissipation, _ = _cl_energy_rate(system, law, "dimensionless",
                                               np.random.default_rng(1)).T
        residual.append(np.max(np.abs(rate - dissipation)))
    assert residual[1] / residual[0] == pytest.approx(1e-2, rel=0.05)


def test_the_pendubot_potential_is_the_laws(rng):
    """Eq 5.2.3 as transcribed has the gradient the law uses (grad_Vd, eqs 5.2.5-5.2.6)."""
    base = lookup("pendubot")()
    law = pair.held_laws(None, base, base.grow(5.0, "tip"), "tip")[0]
    q1, q2 = sp.symbols("q1 q2", real=True)
    Vd = law.desired_potential((q1, q2))       # the law declares V_d (eq 5.2.3)
    grad = sp.lambdify((q1, q2), [Vd.diff(q1), Vd.diff(q2)])
    for q in rng.uniform(-3, 3, (10, 2)):
        expected = ida.grad_Vd(law.c, law.gains.k, law.gains.k_pn, law.gains.q_d1, *map(float, q))
        assert np.allclose(grad(*q), expected, rtol=1e-12, atol=1e-12)


def test_document_keys_json_and_table(rotary, pendubot):
    for doc in (rotary, pendubot):
        assert {"system", "law", "family", "parameter", "points", "limit", "pd_interval",
                "agreement", "verdict", "gains"} <= set(doc)
        assert all(set(p) == POINT_KEYS for p in doc["points"])
        for key in ("M_d", "V_d_hessian"):
            assert {"matrix", "symbolic", "eigenvalues", "determinant",
                    "positive_definite"} <= set(doc["limit"][key])
        json.dumps(doc, allow_nan=False)
        assert doc["verdict"] in SU.table(doc)


def test_plot(rotary, tmp_path):
    SU.plot(rotary, str(tmp_path / "sufficient.png"))
    assert (tmp_path / "sufficient.png").stat().st_size > 10_000


def test_bad_input_is_refused():
    with pytest.raises(InputError):
        SU.conditions("cart_pole")
    with pytest.raises(InputError):
        SU.conditions("pendubot", family="spiral")
    with pytest.raises(InputError):
        SU.conditions("pendubot", values=[5.0])
