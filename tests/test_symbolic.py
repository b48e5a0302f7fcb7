"""The code's equations against the independent sympy derivation (Lagrange's
equation from the stated kinematics): full, dimensionless, morphed, and the
derived convergence order of each morph."""
import pytest
import sympy as sp

from morphval.checks import derivation as dv
from morphval import systems as S

from conftest import MORPH_CASES, SYSTEM_NAMES


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_full_form_is_lagrange(name):
    result = dv.check_full(S.get(name))
    assert all(result.values()), result


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_dimensionless_form_is_full_form_rescaled(name):
    result = dv.check_dimensionless(S.get(name))
    assert all(result.values()), result


@pytest.mark.parametrize("name,family", MORPH_CASES)
def test_limit_of_dimensionless_form_is_morphed_form_and_target(name, family):
    result = dv.check_morph(S.get(name), family)
    assert all(result.values()), result


@pytest.mark.parametrize("name,family", MORPH_CASES)
def test_derived_order_matches_the_hand_derivation(name, family):
    """The docstrings' hand-derived orders against sympy's leading powers."""
    assert dv.convergence_order(S.get(name), family) == S.get(name).growth_family(family).expected_order


def test_derivation_detects_a_wrong_term():
    """The check can fail: the cart-pole's M with the bob's inertia about its centre added."""
    d = dv.derive("cart_pole")
    p = S.SYSTEMS["cart_pole"].Params.symbols()
    wrong = S.get("cart_pole").equations(symbolic=True).mass_matrix(d.q) + sp.Matrix(
        [[0, 0], [0, p.m_p * p.l ** 2 / 12]])
    assert not dv.is_zero(wrong - d.mass_matrix)


def test_uniform_rod_target_mass_ratio_is_a_third_of_k1():
    """lim k1 k9^2 + k8 = k1/4 + k1/12 for a uniform first link (planar_arm docstring)."""
    system = S.get("pendubot")
    assert system.cart_mass_ratio("uniform_rod") == pytest.approx(system.params.m1 / system.params.m2 / 3)
    k = system.group_symbols()
    sub = dv.growth_substitution(system, "uniform_rod")
    assert sp.simplify((k.k1 * k.k9 ** 2 + k.k8).subs(sub) - k.k1 / 3) == 0
