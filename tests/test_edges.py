"""Issue 17, item 3: what the API's edges answer. A law that fails or gives garbage
(at t = 0 too) is a diverged run with its cause on both engines; a law that cannot be
called, an option of the other engine, an integer beyond float range and a degenerate
model are refused with a clear error; an extreme legal model compiles (its tiny visual
segments drawn as spheres) and warns where MuJoCo misses the cross-check's bar."""
import math
import warnings

import numpy as np
import pytest

from controllers.base import Controller, guard
from morphval import systems as S
from morphval.errors import AccuracyWarning, InputError
from morphval.sim.plant import MUJOCO_TOLERANCE, MujocoPlant
from morphval.sim.simulate import ENGINE_NAMES, ENGINE_OPTIONS, ENGINES, simulate
from morphval.systems import mjcf_util as mu

DT = 1e-3   # MuJoCo's step, and the analytic runs' output sample below


def run(engine, law, **kw):
    extra = {"sample": DT} if engine == "analytic" else {}
    return simulate(S.get("cart_pole"), engine=engine, controller=law, duration=0.05,
                    **extra, **kw)


class Singular(Controller):
    """u = 1 / theta, guarded: singular at theta = 0, where the run starts."""

    name, system = "singular", "cart_pole"

    def inputs(self, t, q, qd):
        return (1.0 / guard(q[1], 1.0, "theta"),)

    def denominators(self, q, qd):
        return {"theta": q[1]}


def from_time(t_bad, value):
    """A law that gives 0 before ``t_bad`` and ``value()`` from then on."""
    return lambda t, q, qd: [0.0] if t < t_bad else value()


def raises(exc):
    def f():
        raise exc
    return f


#: (what the law gives from t_bad, a fragment of the run's cause)
GARBAGE = [(lambda: [math.nan], "non-finite"), (lambda: [math.inf], "non-finite"),
           (lambda: [1.0, 2.0], "misshapen"), (lambda: [[1.0], [2]], "misshapen"),
           (lambda: [1j], "complex input"), (lambda: None, "not real numbers"),
           (lambda: "a", "not real numbers"), (raises(ZeroDivisionError("division by zero")),
                                                "division by zero"),
           (raises(TypeError("unsupported operand")), "TypeError: unsupported operand")]


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("t_bad", [0.0, 0.02])
@pytest.mark.parametrize("value,cause", GARBAGE)
def test_garbage_from_a_law_is_a_diverged_run_with_its_cause(engine, t_bad, value, cause):
    """Today the analytic engine raised IndexError at t = 0, and TypeError (complex, a
    law's own TypeError) on both engines: now each is a diverged run, stopped within one
    step (or sample) of t_bad, nothing kept from the failing sample on."""
    traj = run(engine, from_time(t_bad, value))
    assert traj.diverged and cause in traj.cause, traj.cause
    assert t_bad <= traj.diverged_at <= t_bad + DT * (1 + 1e-9)
    assert len(traj.t) == round(traj.diverged_at / DT) if t_bad else len(traj.t) == 0
    assert np.all(np.isfinite(traj.q)) and np.all(np.isfinite(traj.u))


@pytest.mark.parametrize("engine", ENGINES)
def test_a_law_singular_at_t0_is_named_on_both_engines(engine):
    traj = run(engine, Singular())
    assert traj.diverged and traj.diverged_at == 0.0 and len(traj.t) == 0
    assert traj.cause == "theta = 0 (singular)"   # the law's guard, as MuJoCo reported it


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("law", [lambda t: [0.0], lambda t, q: [0.0], lambda: 0.0,
                                 lambda t, q, qd, extra: [0.0], 3.0, "lqr"])
def test_a_law_that_cannot_be_called_is_bad_input(engine, law):
    with pytest.raises(InputError, match=r"^controller: must be callable as u\(t, q, qd\)"):
        run(engine, law)


def test_a_law_with_defaults_or_varargs_is_callable():
    for law in (lambda t, q, qd, k=2.0: [0.0], lambda *a: [0.0]):
        assert run("analytic", law).ok


@pytest.mark.parametrize("option", sorted(ENGINE_OPTIONS))
def test_each_engine_refuses_the_others_options(option):
    """Today simulate(engine="analytic", integrator=..., timestep=...) ran and ignored them
    (and MuJoCo ignored sample, rtol and atol)."""
    owner, _ = ENGINE_OPTIONS[option]
    value = {"integrator": "Euler", "timestep": 1e-3, "stages": True, "sample": 1e-3,
             "rtol": 1e-8, "atol": 1e-9, "hold": 1e-3}[option]
    other = next(e for e in ENGINES if e != owner)
    with pytest.raises(InputError, match=f"^{option}: is for the {ENGINE_NAMES[owner]} engine"):
        simulate(S.get("cart_pole"), engine=other, duration=0.01, **{option: value})
    assert simulate(S.get("cart_pole"), engine=owner, duration=0.01, **{option: value}).ok


@pytest.mark.parametrize("name", ["cart_pole", "pendubot", "acrobot", "rotary_double_pendulum"])
def test_an_integer_beyond_float_range_is_refused_naming_the_parameter(name):
    """10**400 raised OverflowError in Params, errors.real and errors.vector."""
    param = S.SYSTEMS[name].Params.names()[1]
    with pytest.raises(InputError, match=f"^parameter {param}: .*401 digits"):
        S.get(name, **{param: 10 ** 400})
    n = len(S.SYSTEMS[name].coordinates)
    for kw in ({"q0": [10 ** 400] + [0] * (n - 1)}, {"duration": -10 ** 400},
               {"state_limit": 10 ** 400}):
        with pytest.raises(InputError, match=f"^{next(iter(kw))}: must be finite"):
            simulate(S.get(name), **kw)


def test_a_degenerate_model_is_named():
    """Link 1 of the arm weighing 1e-27 kg m^2 about its hinge against the load's 1e27:
    M(0) is singular in double precision. The public accelerations refuse it with the
    parameters, the analytic run (which divided by zero) names the equations as its cause."""
    system = S.get("two_link", m1=1e-9, Lc1=1e-9, I1=0.0, m2=1e15, L1=1e6)
    with pytest.raises(InputError, match=r"^parameters of two_link: M\(q\) is singular.*m1 = 1e-09"):
        system.equations("full").accelerations([0, 0], [0, 0], [0, 0])
    traj = simulate(system, engine="analytic", duration=0.01)
    assert traj.diverged and traj.diverged_at == 0.0
    assert traj.cause.startswith("the equations of motion have no solution at t = 0")


@pytest.mark.parametrize("name,params", [("cart_pole", {"l": 1e-9}),
                                         ("pendubot", {"L1": 1e-9, "Lc1": 1e-9}),
                                         ("rotary_pendulum", {"R": 1e-9}),
                                         ("acrobot", {"L2": 1e-9, "Lc2": 1e-9})])
def test_a_tiny_legal_length_compiles(name, params):
    """MuJoCo refuses fromto points closer than ~1e-7 m, and the error blamed 'a mass or
    inertia': the visual segment (no mass, no contact) is drawn as a sphere instead, so
    the model compiles and its mass matrix is the analytic one (the point-mass floor's
    AccuracyWarning aside, which says what it costs)."""
    system = S.get(name, **params)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)
        plant = MujocoPlant(system)
        traj = simulate(system, duration=0.01)
    assert traj.status in ("ok", "invalid", "diverged")
    q = np.full(len(system.coordinates), 0.3)
    M = system.equations("full").mass_matrix(q)
    assert np.abs(plant.mass_matrix(q) - M).max() / np.abs(M).max() < 1e-8


def test_a_short_segment_becomes_a_sphere_and_a_long_one_stays():
    from dm_control import mjcf

    root = mjcf.RootElement()
    mu.visual(root.worldbody, name="short", type="capsule", fromto=(0, 0, 0, 0, 0, 1e-9),
              size=(0.01,))
    mu.visual(root.worldbody, name="long", type="capsule", fromto=(0, 0, 0, 0, 0, 2e-6),
              size=(0.01,))
    short, long_ = root.find("geom", "short"), root.find("geom", "long")
    assert short.type == "sphere" and short.fromto is None
    np.testing.assert_allclose(short.pos, (0, 0, 5e-10))
    assert long_.type == "capsule" and long_.fromto is not None
    mu.compile_model(root)


def test_a_rejected_model_names_the_likely_cause():
    from dm_control import mjcf

    root = mjcf.RootElement(model="bad")
    body = root.worldbody.add("body")
    body.add("joint", type="hinge")
    body.add("geom", type="capsule", fromto=(0, 0, 0, 0, 0, 1e-9), size=(0.01,))
    with pytest.raises(InputError, match="a length or size below what MuJoCo can place"):
        mu.compile_model(root)


def test_a_mass_matrix_that_misses_the_bar_warns():
    """Found by the fuzz: the pendubot with m1 = 1.26e14 kg at Lc1 = 1.8e-6 m compiles,
    and MuJoCo's M missed the analytic one by 1.2 (relative) with no word; the point-mass
    floor's warning (for link 2) does not say it. Now an AccuracyWarning names the miss."""
    system = S.get("pendubot", m1=125506191886970.58, Lc1=1.8041080913652055e-06,
                   I2=5.87570934969317e-07)
    with pytest.warns(AccuracyWarning, match=r"mass matrix misses the analytic M\(q\) by"):
        MujocoPlant(system)
    with pytest.warns(AccuracyWarning, match="mass matrix misses"):
        simulate(system, duration=0.01)


def test_a_default_model_meets_the_bar_without_a_word():
    for name in ("cart_pole", "pendubot", "ball_arc"):
        with warnings.catch_warnings():
            warnings.simplefilter("error", AccuracyWarning)
            simulate(S.get(name), duration=0.01)
    assert MUJOCO_TOLERANCE == 1e-9
