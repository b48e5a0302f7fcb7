"""LQR morphing (thesis section 7.2): the law of ``controllers.lqr`` and the study of
``morphval.studies.lqr``."""
import json

import numpy as np
import pytest

import controllers
from controllers import lqr as C
from morphval import systems as S
from morphval.checks import morph
from morphval.errors import InputError
from morphval.sim import batch
from morphval.studies import lqr as L
from morphval.studies import pair
from morphval.studies import verdict as V
from morphval.studies.study import default_state

#: the thesis's systems and a described one (the other described systems cost seconds
#: of symbolic first use; ``morphval lqr`` checks them too)
LINEARIZED = ("ball_beam", "ball_arc", "cart_pole", "rotary_pendulum", "pendubot", "two_link",
              "cart_pole_fa", "cart_double_pole")
#: the LQR of the full linearization with the weights mapped against the mapped
#: dimensionless gains: measured worst 1.1e-13 relative (two Riccati solves)
MAPPED_RTOL = 1e-9


@pytest.mark.parametrize("name", LINEARIZED)
def test_mujoco_linearization_is_the_exact_one(name):
    """mjd_transitionFD on the joint model against the law's exact linearization, within
    the differencing's 1e-8 (the tied ball's spin: MuJoCo's soft equality's 1e-4)."""
    agreement = L.linearization_agreement(S.get(name))
    assert agreement["passed"], agreement


def test_a_wrong_model_fails_the_linearization_check():
    A_mj, B_mj = L.mujoco_linearization(S.get("pendubot", m2=1.0001))   # m2 off by 1e-4
    A, B = C.linearize(S.get("pendubot"), "full")
    error = max(np.max(np.abs(A_mj - A)) / np.max(np.abs(A)),
                np.max(np.abs(B_mj - B)) / np.max(np.abs(B)))
    assert error > 1e3 * L.LINEARIZATION_RTOL


@pytest.mark.parametrize("name", ("ball_arc", "pendubot", "two_link"))
def test_full_gains_are_the_lqr_of_the_full_linearization_with_the_weights_mapped(name):
    """K = s_u^-1 K_n T is the LQR with weights T^T Q T, s_u R s_u (controllers.lqr)."""
    system, weights = S.get(name), C.LQRWeights(Q=(1.0, 2.0, 3.0, 4.0), R=0.5)
    sc = system.scaling()
    T = np.diag(np.concatenate([sc.S, sc.gamma * sc.S]))
    A, B = C.linearize(system, "full")
    Q, R = weights.matrices(2, B.shape[1])
    K = C.design(A, B, T @ Q @ T, np.diag(sc.s_u) @ R @ np.diag(sc.s_u), name)
    np.testing.assert_allclose(controllers.make("lqr", system, "full", weights).K, K,
                               rtol=MAPPED_RTOL, atol=0)


@pytest.mark.parametrize("name,family", [("ball_arc", "fixed"), ("rotary_pendulum", "fixed"),
                                         ("pendubot", "tip"), ("pendubot", "uniform_rod"),
                                         ("two_link", "tip"), ("two_link", "uniform_rod")])
def test_the_morphed_law_is_the_targets_own_lqr(name, family):
    """The morphed equations are the target's dimensionless ones (measured: equal gains)."""
    base = S.get(name)
    morphed = controllers.make("lqr", base, "morphed", family=family)
    target = controllers.make("lqr", base.target_system(family), "dimensionless")
    np.testing.assert_allclose(morphed.K, target.K, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", ("ball_arc", "rotary_pendulum", "pendubot", "two_link",
                                  "three_link", "rotary_double_pendulum"))
def test_lqr_stabilizes_each_original_at_its_base_parameters_in_mujoco(name):
    """From the studies' start, over 10 time constants of the slowest pole, judged as the
    studies judge (the batch's law takes arrays: the elementwise ``inputs``)."""
    system = S.get(name)
    law = controllers.make("lqr", system, "dimensionless")
    A, B = C.linearize(system, "dimensionless")
    horizon = L.HORIZON_TIME_CONSTANTS / L.slowest_rate(A, B, np.array(law.K))
    q0, qd0 = system.from_target(*map(np.array, default_state(name)))
    run = batch.closed_loop(system, law, [q0], [qd0], horizon, form="dimensionless",
                            record=False, goal=np.zeros(len(q0)), tail=V.SETTLE_WINDOW)
    assert run.status.tolist() == ["ok"]
    assert V.settled(run.t, run.goal_error, diverged=run.status != "ok").all()


@pytest.mark.parametrize("name,family", [("pendubot", "tip"), ("pendubot", "uniform_rod"),
                                         ("two_link", "tip"), ("two_link", "uniform_rod")])
def test_arm_gains_morph_with_order_one_and_stabilize_at_every_L1(name, family):
    """The pendubot's LQR morphs where its IDA-PBC does not (README, controller morphing)."""
    doc = L.lqr(name, family=family)
    distances = [p["gain_distance"] for p in doc["points"]]
    assert np.all(np.diff(distances) < 0)
    assert abs(doc["fitted_order"] - doc["expected_order"]) <= morph.ORDER_TOLERANCE
    assert doc["stabilized_everywhere"]


def test_rotary_gains_are_the_cart_poles_at_every_radius():
    """The rotary pendulum's R^-2 terms are all quadratic in the state about the upright,
    so its linearization is the cart-pole's at every R: no order 2 to fit, the gains
    are equal."""
    doc = L.lqr("rotary_pendulum")
    scale = np.max(np.abs(doc["target_gains"]))
    assert doc["exact"] and doc["fitted_order"] is None
    assert all(p["gain_distance"] <= L.EXACT_RTOL * scale for p in doc["points"])
    assert doc["stabilized_everywhere"]


def test_ball_arc_gains_morph_with_order_one():
    base = S.get("ball_arc")
    values = morph.default_values(base)[::3]
    K_t = np.array(controllers.make("lqr", base, "morphed").K)
    distances = [np.max(np.abs(np.array(controllers.make("lqr", base.grow(v), "dimensionless").K)
                               - K_t)) for v in values]
    assert abs(morph.fit_order(values, distances).order - 1) <= morph.ORDER_TOLERANCE


def test_held_laws_hold_the_weights():
    base = S.get("pendubot")
    laws = pair.held_laws("lqr", base, base.grow(50.0), None)
    assert [law.gains for law in laws] == [C.LQRWeights()] * 2
    assert [law.form for law in laws] == ["dimensionless", "morphed"]


def test_the_document_keeps_its_keys(tmp_path):
    doc = L.lqr("pendubot", values=[10.0, 100.0])
    assert {"system", "target", "points", "target_gains", "fitted_order", "family",
            "expected_order", "weights", "linearization_agreement"} <= set(doc)
    assert {"value", "gains", "gain_distance", "stabilized"} <= set(doc["points"][0])
    assert np.shape(doc["points"][0]["gains"]) == np.shape(doc["target_gains"]) == (1, 4)
    json.dumps(doc, allow_nan=False)
    assert "stabilized at 2/2 values" in L.table(doc)
    L.plot(doc, str(tmp_path / "lqr.png"))
    assert (tmp_path / "lqr.png").stat().st_size > 0


@pytest.mark.parametrize("kwargs", [
    {"system": "cart_pole"}, {"system": "pendubott"}, {"system": 3}, {"system": "acrobot"},
    {"system": "pendubot", "weights": C.LQRWeights(Q=(1.0, 2.0, 3.0))},
    {"system": "pendubot", "weights": (1.0, 1.0)}, {"system": "pendubot", "values": [5.0]},
    {"system": "pendubot", "family": "rod"}, {"system": "pendubot", "progress": 3}])
def test_bad_input_is_an_input_error(kwargs):
    with pytest.raises(InputError):
        L.lqr(**kwargs)


@pytest.mark.parametrize("weights", [{"Q": -1.0}, {"R": 0.0}, {"Q": float("nan")}, {"R": "1"},
                                     {"Q": ()}, {"Q": (1.0, True)}, {"R": 1e10}])
def test_bad_weights_are_refused_when_built(weights):
    with pytest.raises(InputError):
        C.LQRWeights(**weights)
