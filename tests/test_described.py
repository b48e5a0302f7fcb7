"""The systems beyond the thesis (section 7.2), their limits found rather than typed, and
``morphval derive`` / ``crosscheck --mjcf`` on files nobody here wrote.

The conftest-driven tests already hold the new systems to everything a thesis
system is held to (full and dimensionless forms against the derivation, the
morph's limit and order, MuJoCo, studies); here: what the limit is physically
(the cart masses), that the target each module states is the one the morph
proposes, that the morph check can fail, and the command line.
"""
import json
import os
import pickle

import numpy as np
import pytest
import sympy as sp

from morphval import systems as S
from morphval.checks import derivation as dv
from morphval.cli import main
from morphval.errors import InputError
from morphval.mechanism import limit
from morphval.mechanism.derive import derive
from morphval.mechanism.system import CART_MASS, _limit

NEW = ("acrobot", "three_link", "rotary_double_pendulum")
CASES = [(n, f) for n in NEW for f in S.lookup(n).family_names()]
#: the cart a lever leaves, by hand: lim (I1 + m1 Lc1^2) / L1^2 is m1 with the tip held
#: (Lc1 = L1 - e1, I1 fixed), m1/3 for a uniform rod (Lc1 = L1/2, I1 = m1 L1^2/12); the
#: rotary arm's tip mass m_a rides along the tangent whole
CART = {"tip": "m1", "uniform_rod": "m1/3", "fixed": "m_a"}
SUITE = os.path.join(os.path.dirname(__import__("dm_control.suite").suite.__file__))


@pytest.mark.parametrize("name,family", CASES)
def test_limit_morphs_with_the_stated_order_and_cart(name, family):
    cls = S.lookup(name)
    lim = _limit(cls, family)
    assert lim.morphs, lim.conditions
    assert lim.order == cls().growth_family(family).expected_order
    assert [sp.sstr(c.mass) for c in lim.cart_masses] == [CART[family]]


@pytest.mark.parametrize("name,family", CASES)
def test_generated_target_is_the_stated_target(name, family):
    """``limit.target_mechanism`` (a slide along the tip's tangent carrying the cart, the
    lever's children re-hung on it) derives the same M, C q' + G and B as the target the
    module states, with its cart mass m_c the limit's."""
    cls = S.lookup(name)
    generated = derive(limit.target_mechanism(cls.mechanism, _limit(cls, family)))
    stated = derive(cls.target.mechanism)
    symbols = {str(s): s for s in generated.T.free_symbols | generated.V.free_symbols}
    mass = sp.sympify(CART[family], locals=symbols)
    swap = {s: symbols.get(str(s), s) for s in stated.T.free_symbols | stated.V.free_symbols}
    swap.update(dict(zip(stated.q, generated.q)) | dict(zip(stated.qd, generated.qd)))
    swap[next(s for s in swap if str(s) == CART_MASS)] = mass
    for part in ("mass_matrix", "bias", "B"):
        assert dv.is_zero(getattr(stated, part).xreplace(swap) - getattr(generated, part)), part


def test_acrobot_elbow_torque_never_reaches_the_cart_row():
    """q2 is relative, so the elbow torque's virtual work is u dq2: B_n = [0, 1]^T at every
    L1, not only in the limit (the rail, in the limit, takes the reaction)."""
    acrobot = S.get("acrobot")
    assert acrobot.equations("dimensionless", symbolic=True).input_matrix() == sp.Matrix([[0], [1]])
    assert acrobot.grow(1e3).equations("dimensionless").input_matrix().tolist() == [[0.0], [1.0]]


def test_three_link_target_is_the_cart_double_pole(rng):
    """Two statements of one system: the three-link arm's limit (q counterclockwise) is the
    double inverted pendulum on a cart (theta clockwise, theta_i = -q_(i+1))."""
    target, double = S.get("three_link_target"), S.lookup("cart_double_pole")
    p = target.params
    other = double(double.Params(m_c=p.m_c, m1=p.m2, l1=p.L2, m2=p.m3, l2=p.L3, g=p.g))
    D = np.diag([1.0, -1.0, -1.0])
    for _ in range(20):
        q, qd = target.random_state(rng)
        u = rng.uniform(-1, 1, 1)
        mine = target.equations().accelerations(q, qd, u)
        theirs = other.equations().accelerations(D @ q, D @ qd, u)
        assert np.allclose(D @ theirs, mine, rtol=1e-12, atol=1e-12)


def test_morph_check_can_fail():
    """With a wrong sign (theta = -q2 against a target hinged counterclockwise) the limit is
    not the target at any equilibrium: the symbolic check refuses it, naming the first
    differing term at the nearest miss (the hanging arm's, where only gravity's sign
    differs)."""
    cls = S.lookup("acrobot")
    wrong = type("AcrobotFlipped", (cls,), {"target_signs": (1, -1)})()
    with pytest.raises(InputError, match=r"target 'acrobot_target': is not the limit at any "
                                         r"equilibrium under 'tip' \(at q1\* = 0: G\[q2\]"):
        dv.check_morph(wrong, "tip")


@pytest.mark.parametrize("name", NEW)
def test_described_systems_pickle_for_worker_processes(name):
    system = S.get(name).grow(42.0)
    back = pickle.loads(pickle.dumps(system))
    assert type(back) is type(system) and back.params == system.params


# ---- the command line -------------------------------------------------------
def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_derive_json_keys_on_a_thesis_system(capsys):
    code, out, _ = run(capsys, "derive", "pendubot", "--family", "uniform_rod", "--json")
    assert code == 0
    doc = json.loads(out)
    for key in ("system", "parameters", "pi_groups", "coordinates", "order", "target",
                "sufficient_conditions"):
        assert key in doc
    assert doc["system"] == "pendubot" and doc["order"] == 1
    assert doc["target"] == {"name": "cart_pole", "stated": True, "verified": True,
                             "star": {"q1": "pi"}, "difference": None}
    assert len(doc["pi_groups"]) == len(doc["parameters"]) - 3  # n - rank, rank 3
    assert [c["ratio"] for c in doc["cart_masses"]] == ["pi_m1/3"]


def test_derive_an_existing_mjcf_and_grow_its_upper_arm(capsys):
    """dm_control's acrobot with a long upper arm: its mass centre held near the shoulder,
    the arm leaves no cart (mass 0), so the limit is a massless cart carrying the lower
    arm, driven by the elbow motor through gear 2 and damped at the elbow."""
    code, out, _ = run(capsys, "derive", "--mjcf", os.path.join(SUITE, "acrobot.xml"),
                       "--grow", "L_upper_arm", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["order"] == 1 and doc["morphs"]
    assert [c["mass"] for c in doc["cart_masses"]] == ["0"]
    assert doc["target"]["stated"] is False
    assert doc["target"]["description"]["joints"][0]["type"] == "Slide"
    assert doc["limit"]["input_matrix"] == [["0"], ["pi_gear_elbow"]]


@pytest.mark.parametrize("model", ["acrobot", "cartpole", "pendulum"])
def test_crosscheck_an_existing_mjcf(capsys, model):
    code, out, _ = run(capsys, "crosscheck", "--mjcf", os.path.join(SUITE, f"{model}.xml"),
                       "--states", "20", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["passed"] and doc["mass_matrix_rel_err"] <= doc["tolerance"]
    code, out, _ = run(capsys, "derive", "--mjcf", os.path.join(SUITE, f"{model}.xml"), "--json")
    assert code == 0 and json.loads(out)["order"] is None  # nothing grows unless asked


def test_derive_latex(capsys):
    code, out, _ = run(capsys, "derive", "three_link", "--latex")
    assert code == 0 and "\\lim" in out and "\\cos" in out


@pytest.mark.parametrize("args,message", [
    (("derive",), "give one SYSTEM or --mjcf FILE"),
    (("derive", "pendubot", "--mjcf", "x.xml"), "give one SYSTEM or --mjcf FILE"),
    (("derive", "pendubot", "--rule", "Lc1=L1/2"), "--rule needs --grow"),
    (("derive", "pendubot", "--grow", "L1", "--rule", "Lc1"), "NAME=EXPRESSION"),
    (("derive", "pendubot", "--repeating", "L2,m2"), "LENGTH,MASS,GRAVITY"),
    (("derive", "pendubot", "--grow", "m1"), "must be a length"),
    (("derive", "pendubot", "--grow", "L2", "--family", "tip"), "give --rule"),
    (("derive", "pendubot", "--repeating", "L1,L2,g"), "L1"),
    (("derive", "--mjcf", "/nonexistent.xml"), "nonexistent"),
    (("crosscheck", "pendubot", "--mjcf", "x.xml"), "not both"),
])
def test_derive_bad_input_is_one_line(capsys, args, message):
    code, _, err = run(capsys, *args)
    assert code == 2, err
    assert message in err and "Traceback" not in err and err.count("\n") == 1
