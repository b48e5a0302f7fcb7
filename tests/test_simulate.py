"""Rollouts: MuJoCo against the analytic ODE, full against dimensionless, and
divergence as a reported result."""
import json

import numpy as np
import pytest

from controllers.base import Controller, ControllerSingularity
from morphval import systems as S
from morphval.sim.simulate import simulate

from conftest import SYSTEM_NAMES

#: MuJoCo RK4 at dt = 1e-3 s against DOP853 at rtol 1e-11 over 2 s, open loop.
#: Measured worst 1.3e-8 rad (pendubot); halving dt divides the error of the
#: unconstrained systems by 16-60 (RK4's fourth order: the bound is C dt^4 with
#: C ~ 1e4 from the dt = 2e-3 run), while the rolling systems sit at a floor of
#: 6e-9 / 1e-8 set by the soft spin constraint (solref 0.002 s, mjcf_util.EQUALITY_SOLREF).
#: The issue's aim, 1e-6, is eighty times the worst measurement.
MUJOCO_VS_ODE = 1e-6


def initial_states(system, rng, n=3):
    """n random starts within a quarter of the state ranges (a 2 s run stays regular)."""
    lo, hi = np.array(system.state_ranges).T
    mid = (lo + hi) / 2
    if system.name == "pendubot":
        mid = np.array([np.pi, 0.0])
    k = len(system.coordinates)
    return [(mid + rng.uniform(-0.25, 0.25, k) * (hi - lo) / 2, rng.uniform(-0.5, 0.5, k))
            for _ in range(n)]


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_mujoco_matches_the_analytic_ode(name, rng):
    system = S.get(name)
    # a double pendulum is chaotic: its 1 ms RK4 error grows to 4e-5 over 2 s (measured,
    # cart_double_pole); over 0.5 s it is 4.6e-8 at worst, within the 1e-6 bar
    duration = 2.0 if len(system.coordinates) == 2 else 0.5
    for q0, qd0 in initial_states(system, rng):
        ode = simulate(system, engine="analytic", q0=q0, qd0=qd0, duration=duration, sample=1e-3)
        mj = simulate(system, engine="mujoco", q0=q0, qd0=qd0, duration=duration)
        # both engines integrate one model, so they leave its validity (the unforced
        # beam and arc fall until the ball slips or rolls off) at the same sample
        assert ode.status == mj.status in ("ok", "invalid")
        assert ode.monitors == pytest.approx({k: mj.monitors[k] for k in ode.monitors}, abs=1.5e-3)
        k = min(len(ode.t), len(mj.t))
        assert k > 200  # at least 0.2 s compared
        np.testing.assert_allclose(mj.t[:k], ode.t[:k], atol=1e-9)
        assert np.max(np.abs(mj.q[:k] - ode.q[:k])) < MUJOCO_VS_ODE


@pytest.mark.parametrize("name", ["cart_pole", "pendubot", "two_link"])
def test_mujoco_error_is_fourth_order_in_the_timestep(name):
    system = S.get(name)
    q0 = [np.pi - 0.4, 0.3] if name == "pendubot" else [0.3, 0.2]
    ode = simulate(system, engine="analytic", q0=q0, duration=2.0, sample=2e-3)
    err = [np.max(np.abs(simulate(system, q0=q0, duration=2.0, timestep=dt).q[::k] - ode.q))
           for dt, k in ((2e-3, 1), (1e-3, 2))]
    assert err[0] / err[1] > 8  # >= third order seen; RK4 gives ~16


@pytest.mark.parametrize("name", SYSTEM_NAMES)
def test_full_and_dimensionless_are_one_trajectory(name, rng):
    """Time scaled by gamma and coordinates by Tables 3.1-6.1 (Figures 4.2, 4.4, 5.2, 6.2)."""
    system = S.get(name)
    sc = system.scaling()
    (q0, qd0), = initial_states(system, rng, 1)
    full = simulate(system, engine="analytic", q0=q0, qd0=qd0, duration=2.0, sample=1e-2)
    qn0, qnd0 = sc.state(q0, qd0)
    dimless = simulate(system, form="dimensionless", engine="analytic", q0=qn0, qd0=qnd0,
                       duration=2.0 / sc.gamma, sample=1e-2 / sc.gamma)
    q, qd = sc.state_back(dimless.q, dimless.qd)
    np.testing.assert_allclose(dimless.t * sc.gamma, full.t, atol=1e-12)
    assert np.max(np.abs(q - full.q)) < 1e-8  # ten times the ODE tolerance over 2 s


class _Blowup(Controller):
    name = "blowup"

    def __call__(self, t, q, qd):
        if t > 0.5:
            raise ControllerSingularity("denominator = 0 (singular)")
        return np.zeros(1)


@pytest.mark.parametrize("engine", ["mujoco", "analytic"])
def test_controller_singularity_is_a_reported_divergence(engine):
    traj = simulate(S.get("cart_pole"), engine=engine, controller=_Blowup(), duration=2.0)
    assert traj.diverged and traj.cause.startswith("denominator")
    assert 0.5 <= traj.diverged_at <= 0.52 and traj.t[-1] <= 0.52


@pytest.mark.parametrize("engine", ["mujoco", "analytic"])
def test_runaway_state_is_reported_as_unbounded(engine):
    push = lambda t, q, qd: np.array([1e3])  # noqa: E731  x' ~ 1e3 N / 0.58 kg * t
    traj = simulate(S.get("cart_pole"), engine=engine, controller=push, duration=5.0,
                    state_limit=1e3)
    assert traj.diverged and "unbounded" in traj.cause and 0.5 < traj.diverged_at < 0.65


def test_bad_qacc_is_reported_not_reset():
    """A force MuJoCo finds absurd: mjWARN_BADQACC stops the run (autoreset is off)."""
    traj = simulate(S.get("cart_pole"), controller=lambda t, q, qd: np.array([1e9]),
                    q0=[0.0, 0.2], duration=1.0)
    assert traj.diverged and "BADQACC" in traj.cause
    assert traj.q[-1][1] == 0.2  # the last kept state is the real one, not qpos0


@pytest.mark.parametrize("engine", ["mujoco", "analytic"])
def test_non_finite_controller_input_is_a_divergence(engine):
    nan = lambda t, q, qd: np.array([np.nan if t > 0.1 else 0.0])  # noqa: E731
    traj = simulate(S.get("cart_pole"), engine=engine, controller=nan, q0=[0.0, 0.2], duration=1.0)
    assert traj.diverged and "non-finite" in traj.cause and 0.1 <= traj.diverged_at < 0.12


def test_trajectory_files_round_trip(tmp_path):
    traj = simulate(S.get("pendubot"), q0=[np.pi - 0.2, 0.1], duration=0.2)
    traj.save(str(tmp_path / "a.csv"))
    data = np.loadtxt(tmp_path / "a.csv", delimiter=",", skiprows=2)
    np.testing.assert_allclose(data[:, 1:3], traj.q, rtol=1e-15)
    header = (tmp_path / "a.csv").read_text().splitlines()[1]
    assert header == "t,q1,q2,q1_dot,q2_dot,u"
    traj.save(str(tmp_path / "a.npz"))
    npz = np.load(tmp_path / "a.npz")
    np.testing.assert_array_equal(npz["qd"], traj.qd)
    assert json.loads(str(npz["meta"]))["params"]["L1"] == 2.0
    with pytest.raises(ValueError, match="csv or .npz"):
        traj.save(str(tmp_path / "a.txt"))


@pytest.mark.parametrize("name", ["ball_beam", "ball_arc", "cart_pole", "rotary_pendulum",
                                  "pendubot", "two_link", "cart_pole_fa"])
def test_the_engines_float_field_is_numpys(name, rng):
    """``Equations.scalar`` (math, Cramer's rule) against ``accelerations_of`` (numpy,
    LAPACK) in every form at random states: rounding only, measured <= 4e-15 relative;
    1e-12 is the bar."""
    system = S.get(name)
    for form in ("full", "dimensionless") + (("morphed",) if system.target else ()):
        equations = system.equations(form)
        fast = equations.scalar()
        assert fast is not None
        for _ in range(20):
            q, qd = system.random_state(rng)
            u = rng.uniform(-1, 1, len(system.inputs))
            exact = equations.accelerations_of(q, qd, u)
            got = fast(q.tolist(), qd.tolist(), u.tolist())
            assert np.max(np.abs(got - exact)) <= 1e-12 * np.max(np.abs(exact))


def test_elimination_solves_beyond_two_coordinates(rng):
    from morphval.systems.base import _solve

    for n in (1, 3, 4):
        A = rng.uniform(-1, 1, (n, n)) + n * np.eye(n)
        b = rng.uniform(-1, 1, n)
        np.testing.assert_allclose(_solve(A.tolist(), b.tolist()), np.linalg.solve(A, b),
                                   rtol=1e-13, atol=1e-14)


def test_a_system_compiles_each_setting_once_and_every_run_steps_its_own_copy(monkeypatch):
    """``sim.plant.compiled``: the second run of one system, another object of its class
    and parameters included, builds no MJCF, steps a copy (a write to one run's model
    reaches no other) and gives the first run's samples bit for bit; another timestep is
    another model."""
    import mujoco

    from morphval.sim import plant

    system = S.get("cart_pole", m_c=0.4401)      # parameters no other test compiles
    built = []
    mjcf = type(system).mjcf
    monkeypatch.setattr(type(system), "mjcf", lambda self, variant="joint": (
        built.append(variant), mjcf(self, variant))[1])
    runs = [simulate(s, q0=[0.1, 0.2], duration=0.2)
            for s in (system, system, S.get("cart_pole", m_c=0.4401))]
    assert built == ["joint"]
    for k in ("t", "q", "qd"):
        assert np.array_equal(getattr(runs[0], k), getattr(runs[1], k))
        assert np.array_equal(getattr(runs[0], k), getattr(runs[2], k))
    a, b = plant.compiled(system), plant.compiled(system)    # the model's own integrator
    a.opt.timestep = 0.5
    assert b.opt.timestep == 1e-3 and plant.compiled(system).opt.timestep == 1e-3
    assert len(built) == 2
    assert plant.compiled(system, timestep=2e-3).opt.timestep == 2e-3 and len(built) == 3
    contact = mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert b.opt.disableflags & contact                      # no geom of it can collide
    assert not plant.compiled(S.get("ball_beam"), "contact").opt.disableflags & contact


def test_collision_off_where_nothing_can_collide_changes_no_step():
    """A joint model's steps with MuJoCo's collision detection on and off (what
    ``compiled`` sets where no geom can touch): the same state, bit for bit."""
    import copy

    import mujoco

    from morphval.sim import plant

    for name in ("pendubot", "ball_arc"):
        off = plant.compiled(S.get(name))
        on = copy.copy(off)
        on.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
        states = []
        for model in (on, off):
            data = mujoco.MjData(model)
            data.qpos[:2], data.qvel[:2] = (0.3, 0.2), (0.1, -0.1)
            for i in range(500):
                data.ctrl[:] = np.sin(1e-2 * i)
                mujoco.mj_step(model, data)
            states.append(np.concatenate([data.qpos, data.qvel]))
        assert np.array_equal(*states)
