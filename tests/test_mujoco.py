"""MuJoCo against the analytic equations: the model contract, M, bias, inputs."""
import mujoco
import numpy as np
import pytest

from morphval.checks import crosscheck as cc
from morphval.errors import InputError
from morphval.systems import mjcf_util as mu
from morphval import systems as S
from morphval.sim.plant import MujocoPlant, reduction

from conftest import SYSTEM_NAMES


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_mass_matrix_bias_and_inputs_agree_with_mujoco(name):
    """>= 100 seeded random states at each of >= 4 parameter sets, to 1e-9 relative."""
    r = cc.check_system(name, states=100, n_random=3, seed=7)
    assert r.parameter_sets >= 4 and r.states >= 400
    assert r.mass_matrix_rel_err <= cc.MUJOCO_TOLERANCE
    assert r.bias_rel_err <= cc.MUJOCO_TOLERANCE
    assert r.input_map_err <= cc.MUJOCO_TOLERANCE
    assert r.dimensionless_rel_err <= cc.RESCALE_TOLERANCE


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_model_contract_holds_for_random_valid_parameters(name, rng):
    """First n joints are the coordinates by name; further joints are tied;
    actuators are the thesis inputs, gear 1, unlimited; qpos[:n] = q."""
    cls = S.SYSTEMS[name]
    for params in [cls.Params()] + [cls.Params.sample(rng) for _ in range(3)]:
        system = cls(params)
        model = mu.compile_model(system.mjcf("joint"))
        n = len(system.coordinates)
        assert [model.joint(i).name for i in range(n)] == list(system.coordinates)
        hinge_or_slide = {int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)}
        assert {int(t) for t in model.jnt_type} <= hinge_or_slide
        J = reduction(model, n)  # raises if a further joint is untied
        assert J.shape == (model.nv, n)
        assert [model.actuator(i).name for i in range(model.nu)] == list(system.inputs)
        assert np.all(model.actuator_gear[:, 0] == 1) and not np.any(model.actuator_ctrllimited)
        assert [model.actuator_trnid[i, 0] for i in range(model.nu)] == \
            [int(np.flatnonzero(system.equations().input_matrix()[:, i])[0]) for i in range(model.nu)]


@pytest.mark.parametrize("name", ["ball_beam", "ball_arc"])
def test_contact_variant_has_a_real_sphere_on_a_real_surface(name):
    system = S.get(name)
    model = mu.compile_model(system.mjcf("contact"))
    ball, surface = model.geom("ball"), model.geom("beam" if name == "ball_beam" else "arc")
    assert ball.type[0] == int(mujoco.mjtGeom.mjGEOM_SPHERE) and ball.size[0] == system.params.R_o
    expected = int(mujoco.mjtGeom.mjGEOM_BOX if name == "ball_beam" else mujoco.mjtGeom.mjGEOM_CYLINDER)
    assert surface.type[0] == expected
    assert model.neq == 0  # no rolling constraint written in
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.ncon >= 1  # the ball rests on the surface at qpos0
    assert model.body("ball").mass[0] == system.params.m


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_stacked_states_are_the_per_state_ones(name, rng):
    """The cross-check's stacked evaluation (many states at once) against one state at a
    time. MuJoCo's reduced M, bias and accelerations: the same mj_forward per state;
    M is bit-identical, so equal is its bar, the bias and accelerations within rounding. The analytic forms (elementwise on the
    stacked backend, or per state for a described system): rounding in the order of
    the products, measured <= 1e-15 relative; 1e-13 is the bar. The random states are
    the very ones ``random_state`` and ``uniform(-1, 1)`` draw in turn."""
    system = S.get(name)
    m = len(system.inputs)
    draws = np.random.default_rng(5)
    expected = [(*system.random_state(draws), draws.uniform(-1, 1, m)) for _ in range(30)]
    q, qd, u = system.random_states(np.random.default_rng(5), 30, m)
    np.testing.assert_array_equal(np.hstack([q, qd, u]), [np.concatenate(x) for x in expected])
    plant = MujocoPlant(system)
    M, bias = plant.stacked(q, qd)
    one = [plant.mass_matrix_and_bias(x, v) for x, v in zip(q, qd)]
    np.testing.assert_array_equal(M, [o[0] for o in one])
    # the bias's reduction J^T f is a sum whose order numpy's batched matmul may choose
    # apart from the 2-D one: measured 0 on most machines, 1.2e-16 relative on one (ball_beam)
    np.testing.assert_allclose(bias, [o[1] for o in one], rtol=1e-15, atol=0)
    np.testing.assert_allclose(plant.stacked_accelerations(q, qd, u),   # solves of that bias:
                               [plant.accelerations(*x) for x in zip(q, qd, u)],  # 2.7e-16
                               rtol=1e-15, atol=0)
    for form in ("full", "dimensionless") + (("morphed",) if system.target else ()):
        e = system.equations(form)
        stacked = e.stacked()
        for got, want in [(stacked.mass_matrix(q), [e.mass_matrix(x) for x in q]),
                          (stacked.coriolis_forces(q, qd) + stacked.gravity(q),
                           [e.bias(x, v) for x, v in zip(q, qd)]),
                          (stacked.accelerations(q, qd, u),
                           [e.accelerations_of(*x) for x in zip(q, qd, u)])]:
            want = np.array(want)
            assert got.shape == want.shape
            assert np.max(np.abs(got - want)) <= 1e-13 * np.max(np.abs(want)), form


def test_crosscheck_needs_a_state():
    with pytest.raises(InputError, match="states"):
        cc.check_system("cart_pole", states=0)


def test_crosscheck_detects_a_wrong_model():
    """The check can fail: a MuJoCo model built with another bob mass."""
    system = S.get("cart_pole")
    plant = MujocoPlant(S.get("cart_pole", m_p=0.15))
    m_err, b_err = cc.mass_and_bias_errors(system, plant, np.array([0.1, 0.4]), np.array([0.3, -1.0]))
    assert m_err > 1e-3 and b_err > 1e-3


def test_reduction_rejects_an_untied_extra_joint():
    system = S.get("cart_pole")
    root = system.mjcf()
    root.find("body", "pole").add("joint", name="extra", type="hinge", axis=(1, 0, 0))
    with pytest.raises(ValueError, match="not tied"):
        reduction(mu.compile_model(root), 2)


def test_a_nan_error_is_the_worst_and_fails_the_crosscheck(monkeypatch):
    """Python's max(0.0, nan) is 0.0: an error that came out NaN (a model gone bad) would
    vanish from the worst-case and the check pass. ``worst`` keeps it, and check_system
    fails on it."""
    assert np.isnan(cc.worst(0.0, np.array([1e-12, np.nan])))
    assert np.isnan(cc.worst(np.nan, 1e-12)) and cc.worst(1e-12, 3e-12) == 3e-12
    stacked = MujocoPlant.stacked
    monkeypatch.setattr(MujocoPlant, "stacked", lambda self, q, qd: tuple(
        np.where(np.arange(len(q)).reshape(-1, *[1] * (x.ndim - 1)) == 3, np.nan, x)
        for x in stacked(self, q, qd)))
    r = cc.check_system("cart_pole", states=10)
    assert np.isnan(r.mass_matrix_rel_err) and not r.passed
