"""The acrobot example (examples/acrobot.py) and its target, the free cart-pole
driven by a pendulum torque: the code's forms against the sympy derivation,
against MuJoCo, and the morph's convergence order on both engines."""
import pathlib

import numpy as np
import pytest

from morphval import systems as S
from morphval.checks import crosscheck as cc
from morphval.checks import derivation as dv
from morphval.checks import morph

EXAMPLE = pathlib.Path(__file__).parents[1] / "examples" / "acrobot.py"
FAMILIES = ("tip", "uniform_rod")


@pytest.fixture(scope="module", autouse=True)
def loaded():
    """The example's systems, registered while this module's tests run.

    Loaded here rather than at import so that the registry the other test
    modules collect over (conftest's SYSTEM_NAMES, test_render's morphing())
    stays the package's own; restored afterwards.
    """
    saved = dict(S.SYSTEMS)
    found = {cls.name: cls for cls in S.load_file(str(EXAMPLE))}
    yield found
    S.SYSTEMS.clear()
    S.SYSTEMS.update(saved)


def test_file_defines_the_acrobot_and_its_target(loaded):
    assert set(loaded) == {"acrobot", "cart_pole_torque"}
    acrobot = S.lookup("acrobot")
    assert acrobot.target is S.lookup("cart_pole_torque")
    assert acrobot.family_names() == FAMILIES
    assert all(f.expected_order == 1 for f in acrobot.families)


@pytest.mark.parametrize("name", ["acrobot", "cart_pole_torque"])
def test_full_and_dimensionless_forms_are_lagrange(name):
    system = S.get(name)
    full, dimless = dv.check_full(system), dv.check_dimensionless(system)
    assert all(full.values()), full
    assert all(dimless.values()), dimless


def test_elbow_torque_is_absent_from_the_cart_row():
    """B_n's rho row is zero exactly (q2 is relative), not only in the limit."""
    import sympy as sp

    acrobot = S.get("acrobot")
    assert acrobot.equations("dimensionless", symbolic=True).input_matrix() == sp.Matrix([[0], [-1]])
    assert acrobot.equations("morphed", symbolic=True).input_matrix() == sp.Matrix([[0], [1]])
    # tau_N = -gamma^2 u / (m2 L2^2): O(1) for u ~ m2 g L2
    p = acrobot.params
    assert acrobot.scaling().input([p.m2 * p.g * p.L2]) == pytest.approx([-1.0])


@pytest.mark.parametrize("family", FAMILIES)
def test_limit_is_the_torque_driven_cart_pole_with_order_one(family):
    acrobot = S.get("acrobot")
    result = dv.check_morph(acrobot, family)
    assert all(result.values()), result
    assert dv.convergence_order(acrobot, family) == acrobot.growth_family(family).expected_order == 1
    k1 = acrobot.params.m1 / acrobot.params.m2
    assert acrobot.target_params(family).m_c / acrobot.params.m2 == pytest.approx(
        k1 if family == "tip" else k1 / 3)


def test_morph_check_rejects_the_unflipped_elbow_angle():
    """The check can fail: with theta = +q2 (target_signs (1, 1)) the limit is not the target."""
    wrong = type("AcrobotUnflipped", (S.lookup("acrobot"),), {"target_signs": (1, 1)})()
    result = dv.check_morph(wrong, "tip")
    assert not all(result.values()), result


@pytest.mark.parametrize("name", ["acrobot", "cart_pole_torque"])
def test_equations_agree_with_mujoco(name):
    r = cc.check_system(name, states=50)
    assert r.parameter_sets >= 4 and r.states >= 200
    assert r.mass_matrix_rel_err <= cc.MUJOCO_TOLERANCE
    assert r.bias_rel_err <= cc.MUJOCO_TOLERANCE
    assert r.input_map_err <= cc.MUJOCO_TOLERANCE
    assert r.dimensionless_rel_err <= cc.RESCALE_TOLERANCE
    assert r.passed


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
@pytest.mark.parametrize("family", FAMILIES)
def test_vector_field_converges_with_the_derived_order(family, engine):
    r = morph.convergence("acrobot", family=family, engine=engine)
    assert r.target == "cart_pole_torque" and r.expected_order == 1
    assert np.all(np.diff(r.errors) < 0), r.errors
    assert abs(r.order - r.expected_order) <= morph.ORDER_TOLERANCE, r.order
    assert r.passed
