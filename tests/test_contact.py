"""The contact variant: a real sphere rolls on a real beam / arc by friction."""
import mujoco
import numpy as np
import pytest

from morphval.systems import mjcf_util as mu
from morphval import systems as S
from morphval.sim.contact import slip_speed
from morphval.sim.simulate import simulate

#: Over 1 s, from (theta, r/phi) = (0.02, 0.05) with a heavy beam / arc (J = 5
#: kg m^2), with the contact settings of mjcf_util (solref 0.001 s, elliptic
#: cones, impratio 100, dt 1e-4 s) the coordinates follow the rolling ODE to
#: 1e-6 (beam) and 1.8e-5 rad (arc): the issue's aim of 1e-4 rad holds with a
#: five-fold margin. (Default contact settings: 3e-4 and 2e-3.)
ROLLING_VS_ODE = 1e-4
#: The ball's spin follows eq 3.1.15 / 3.2.16 to within this fraction of the
#: angle it turned (measured 1e-3 / 1.5e-4: the soft contact's penetration
#: changes the rolling radius by ~1e-3 R_o).
SPIN_REL = 5e-3
#: Slip speed against the ball's speed (measured below 3e-3 on the arc, 1e-3 on
#: the beam, mostly the first steps' settling into the contact).
SLIP_REL = 1e-2

CASES = [("ball_beam", {"J_beam": 5.0}), ("ball_arc", {"J_arc": 5.0})]


def rolling_run(name, params, duration=1.0):
    system = S.get(name, **params)
    model = mu.compile_model(system.mjcf("contact"))
    data = mujoco.MjData(model)
    q0 = np.array([0.02, 0.05])
    system.contact_set_state(model, data, q0, np.zeros(2))
    mujoco.mj_forward(model, data)
    qs, slips, speeds, spins = [], [], [], []
    for _ in range(int(round(duration / model.opt.timestep)) + 1):
        q, qd = system.contact_state(model, data)
        qs.append(q)
        slips.append(slip_speed(model, data))
        speeds.append(np.linalg.norm([data.joint("ball_x").qvel[0], data.joint("ball_z").qvel[0]]))
        spins.append(data.joint("ball_spin").qpos[0])
        mujoco.mj_step(model, data)
    return system, q0, np.array(qs), np.array(slips), np.array(speeds), np.array(spins)


@pytest.mark.parametrize("name,params", CASES)
def test_ball_rolls_without_slip_and_follows_the_ode(name, params):
    system, q0, qs, slips, speeds, spins = rolling_run(name, params)
    ode = simulate(system, engine="analytic", q0=q0, duration=1.0, sample=1e-4)
    assert np.max(np.abs(qs - ode.q)) < ROLLING_VS_ODE
    assert np.max(slips) < SLIP_REL * np.max(speeds)
    predicted = np.array([system.ball_angle(q) for q in qs])  # eq 3.1.15 / 3.2.16
    turned = np.max(np.abs(spins - spins[0]))
    assert turned > 0.5  # the ball did roll
    assert np.max(np.abs(spins - predicted)) < SPIN_REL * turned


def test_the_angle_of_reference_4_is_refuted_by_the_spin():
    """[4] and [3] take the ball's angle as -r/R_o, forgetting theta (section 3.1.1)."""
    system, q0, qs, _, _, spins = rolling_run("ball_beam", {"J_beam": 0.05}, duration=0.5)
    thesis = qs[:, 0] - qs[:, 1] / system.params.R_o
    reference_4 = -qs[:, 1] / system.params.R_o
    assert np.max(np.abs(spins - thesis)) < 0.2 * np.max(np.abs(spins - reference_4))


def test_contact_coordinates_round_trip():
    for name in ("ball_beam", "ball_arc"):
        system = S.get(name)
        model = mu.compile_model(system.mjcf("contact"))
        data = mujoco.MjData(model)
        q, qd = np.array([0.3, -0.2]), np.array([0.5, 0.7])
        system.contact_set_state(model, data, q, qd)
        mujoco.mj_forward(model, data)
        got_q, got_qd = system.contact_state(model, data)
        np.testing.assert_allclose(got_q, q, atol=1e-12)
        np.testing.assert_allclose(got_qd, qd, atol=1e-12)
