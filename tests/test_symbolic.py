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


def test_the_zero_proof_relates_the_ball_on_the_arcs_angles():
    """The ball on the arc's dimensionless identities hold five angles that are integer
    combinations of two (phi, theta, phi - theta, phi (R + R_o)/(R_o (R/R_o + 1)), which
    is phi, and theta less that): the zero proof writes them on one basis
    (``angle_lattice``), so it proves every entry itself, with no simplify (with each
    angle's sin and cos independent variables it proves none of M, C q' or G)."""
    differences = dv.dimensionless_differences(S.get("ball_arc"))
    angles = {f.args[0] for v in differences.values() for f in v.atoms(sp.sin, sp.cos)}
    assert dv.angle_lattice(sorted(angles, key=sp.default_sort_key))[1] < len(angles)
    assert all(dv.trig_polynomial_zero(x) for v in differences.values() for x in v)


def test_the_zero_proof_on_related_angles_proves_only_identities():
    """Sums, differences and integer multiples of angles are proved by the addition
    formulas; a related-angle expression that is not zero is never proved zero."""
    R, R_o, phi, m = sp.symbols("R R_o phi m", positive=True)
    a, b = R * phi / (R + R_o), R_o * phi / (R + R_o)
    identities = [sp.sin(phi) - sp.sin(a) * sp.cos(b) - sp.cos(a) * sp.sin(b),
                  m * sp.cos(a - phi) - m * sp.cos(b),
                  sp.sin(2 * phi) - 2 * sp.sin(a + b) * sp.cos(phi),
                  sp.cos(phi / 3) ** 2 - (1 + sp.cos(2 * phi / 3)) / 2]
    assert all(dv.trig_polynomial_zero(e) for e in identities)
    nonzero = [sp.cos(phi) - sp.cos(a) * sp.cos(b),
               identities[0] + sp.Rational(1, 10 ** 20),
               sp.sin(2 * a) - 2 * sp.sin(a) * sp.cos(b), sp.cos(a) - sp.cos(phi)]
    assert not any(dv.trig_polynomial_zero(e) for e in nonzero)
    assert not any(dv.is_zero(e) for e in nonzero)
