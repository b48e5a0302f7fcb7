"""Users break things: property-based fuzzing of every public entrance with bad input.

Each interface below gets hundreds of generated bad inputs (wrong types, NaN,
infinities, values at the edge of float range, near-miss names, wrong shapes,
unwritable paths) and must answer each with the project's ``InputError`` (the
command line: exit status 2 and one line on stderr): never another exception,
never a traceback, never a hang (hypothesis's deadline bounds each case). Then
every system, the described ones too, under every engine option, at extreme legal
parameters and under laws that give garbage must give a reported run or a clear
refusal (the second half, whose rollouts have no deadline). The counts per interface
are the ``max_examples`` below (2,010 in all); every case is the same on every run.
"""
import io
import math
import warnings
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import controllers
from controllers.controlled_lagrangian import CLGains
from controllers.pendubot_ida_pbc import IdaPbcGains
from morphval import systems as S
from morphval.cli import main
from morphval.errors import AccuracyWarning, InputError
from morphval.sim.plant import MUJOCO_TOLERANCE, PROBE_STATE, MujocoPlant
from morphval.sim.simulate import ENGINE_OPTIONS, INTEGRATORS, STATE_LIMIT, simulate
from morphval.studies import basin as basin_mod
from morphval.studies import lqr as lqr_mod
from morphval.studies import study
from morphval.systems.base import FORMS, PARAM_MAGNITUDE

def fuzz(n):
    """n generated cases, each bounded to 2 s, the same cases on every run."""
    return settings(max_examples=n, deadline=2000, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])


def runs(n):
    """n generated rollouts, the same ones every run; a rollout's cost varies with the
    system's first use (a described system compiles its model) and with the machine's
    load, so no deadline."""
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])


NAMES = list(S.SYSTEMS)

#: numbers that are no parameter, coordinate or option: NaN, infinities, the edges
#: of float range, and things that are not numbers at all
BAD_NUMBERS = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e-320, 1e300, -1e300]),
    st.floats(min_value=1e10, max_value=1e308), st.floats(max_value=-1e10, min_value=-1e308),
    st.text(max_size=5), st.none(), st.booleans(), st.lists(st.floats(), max_size=3),
    st.just(object()), st.just(np.array([1.0, 2.0, 3.0])))
#: no number at all, or not a finite one (for options whose finite range is wide)
NOT_FINITE = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf]), st.text(max_size=5), st.none(),
    st.booleans(), st.lists(st.floats(), max_size=3), st.just(object()))
NUMERIC = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                    st.integers(min_value=-10 ** 30, max_value=10 ** 30),
                    st.sampled_from([np.float32(0.5), np.int64(2), np.float16(1.0)]))
NEAR_MISS = st.one_of(st.text(max_size=12),
                      st.sampled_from(NAMES).map(lambda s: s.replace("_", "")),
                      st.sampled_from(NAMES).map(lambda s: s.upper()), st.none(), st.integers())


def rejected(call) -> bool:
    """True when ``call`` raised InputError; fails the test on any other exception."""
    try:
        call()
    except InputError:
        return True
    return False


@fuzz(300)
@given(name=st.sampled_from(NAMES), field=st.data(), value=st.one_of(BAD_NUMBERS, NUMERIC))
def test_systems_get(name, field, value):
    """Any value of any parameter: a valid system, or InputError; never a NaN inside."""
    param = field.draw(st.sampled_from(S.SYSTEMS[name].Params.names()))
    try:
        system = S.get(name, **{param: value})
    except InputError:
        return
    assert all(math.isfinite(v) for v in system.params.asdict().values())


@fuzz(100)
@given(name=NEAR_MISS, key=st.text(min_size=1, max_size=8))
def test_unknown_names(name, key):
    assert name in NAMES or rejected(lambda: S.get(name))
    assert key in S.SYSTEMS["cart_pole"].Params.names() or rejected(
        lambda: S.get("cart_pole", **{key: 1.0}))


#: never a state of two finite coordinates: wrong lengths, or a non-finite entry
SHAPES = st.one_of(
    BAD_NUMBERS, st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=1),
    st.lists(st.floats(min_value=-1, max_value=1), min_size=3, max_size=4),
    st.tuples(st.floats(min_value=-1, max_value=1),
              st.sampled_from([math.nan, math.inf, -math.inf, 1e300])).map(list))


@pytest.fixture(scope="module")
def warm():
    """Every system's equations evaluated once: a described system derives and compiles
    its forms on first use, which is not what the deadline measures."""
    for name in NAMES:
        for form in ("full", "dimensionless"):
            S.get(name).equations(form).accelerations(
                *[np.zeros(len(S.SYSTEMS[name].coordinates))] * 2,
                np.zeros(len(S.SYSTEMS[name].inputs)))


@fuzz(250)
@given(name=st.sampled_from(NAMES), form=st.sampled_from(["full", "dimensionless"]),
       which=st.integers(0, 2), bad=SHAPES)
def test_accelerations(warm, name, form, which, bad):
    e = S.get(name).equations(form)
    n = len(S.SYSTEMS[name].coordinates)
    args = [np.zeros(n), np.zeros(n), np.zeros(len(S.SYSTEMS[name].inputs))]
    args[which] = bad
    try:
        out = e.accelerations(*args)
    except InputError:
        return
    assert np.all(np.isfinite(out))  # a valid draw (e.g. two small floats) is answered


SIM_OPTIONS = {
    "form": st.one_of(st.text(max_size=6), st.none(), st.integers()),
    "engine": st.one_of(st.text(max_size=6), st.none()),
    "variant": st.one_of(st.text(max_size=6), st.none()),
    "integrator": st.one_of(st.text(max_size=6), st.none()),
    "duration": st.one_of(BAD_NUMBERS, st.floats(max_value=0), st.just(1e300)),
    "timestep": st.one_of(BAD_NUMBERS, st.floats(max_value=0), st.just(-1e-3)),
    "rtol": st.one_of(BAD_NUMBERS, st.just(0.0), st.just(-1.0)),
    "atol": st.one_of(BAD_NUMBERS, st.just(0.0)),
    "q0": SHAPES, "qd0": SHAPES,
    "plant": st.sampled_from(NAMES).map(lambda n: S.get(n)),
    "controller": st.one_of(st.integers(), st.text(max_size=3)),
    "state_limit": st.one_of(NOT_FINITE, st.just(0.0), st.just(-1.0), st.just(1e300)),
    "sample": st.one_of(BAD_NUMBERS, st.just(0.0), st.just(1e-300)),
    "stages": st.one_of(st.integers(), st.text(max_size=3), st.none(), st.floats()),
}


def is_state(value, n) -> bool:
    """Whether ``value`` is n finite numbers within the state limit (a valid q0)."""
    try:
        x = np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        return False
    return x.shape == (n,) and bool(np.all(np.abs(x) <= STATE_LIMIT))


@runs(300)
@given(name=st.sampled_from(NAMES), option=st.sampled_from(sorted(SIM_OPTIONS)), data=st.data())
def test_simulate(warm, name, option, data):
    system = S.get(name)
    value = data.draw(SIM_OPTIONS[option])
    if option == "plant" and value.name == name or (
            value is None and option in ("q0", "qd0", "sample", "timestep", "integrator", "rtol",
                                         "atol")) or (
            option in ("q0", "qd0") and is_state(value, len(system.coordinates))):
        return  # the valid draws: the same system, the defaults, a state of the right size
    engine = "analytic" if option in ("rtol", "atol", "sample") else "mujoco"
    kwargs = {"engine": engine, "duration": 0.01, option: value}
    if option == "variant" and value in system.variants:
        return
    assert rejected(lambda: simulate(system, **kwargs))


@fuzz(100)
@given(name=st.sampled_from(NAMES), variant=st.one_of(st.text(max_size=8), st.none(), st.integers()))
def test_mjcf_generators(name, variant):
    system = S.get(name)
    assert variant in system.variants or rejected(lambda: system.mjcf(variant))


GAINS = st.one_of(
    st.builds(lambda x: CLGains(xi=x), st.one_of(BAD_NUMBERS, st.just(0.0))),
    st.builds(lambda x: CLGains(kappa=x), BAD_NUMBERS),
    st.builds(lambda x: IdaPbcGains(k=x), st.one_of(BAD_NUMBERS, st.just(0.0))),
    st.builds(lambda x: IdaPbcGains(varphi=x), BAD_NUMBERS))


@fuzz(150)
@given(law=st.sampled_from(controllers.registered()), what=st.integers(0, 2),
       bad=st.one_of(st.text(max_size=10), st.none(), st.integers()), gains=st.data())
def test_controller_construction(law, what, bad, gains):
    system_name, name = law
    system = S.get(system_name)
    if what == 0:
        assert bad is None or bad in controllers.available(system_name) or rejected(
            lambda: controllers.make(bad, system, "full"))
    elif what == 1:
        assert bad in ("full", "dimensionless", "morphed") or rejected(
            lambda: controllers.make(name, system, bad))
    else:  # a bad gain value is refused when the gains are built
        assert rejected(lambda: gains.draw(GAINS))


STUDY_OPTIONS = {
    "original": NEAR_MISS, "family": st.one_of(st.text(max_size=6), st.integers()),
    "values": st.one_of(st.lists(st.one_of(BAD_NUMBERS, st.floats(max_value=0)), min_size=1,
                                 max_size=3), st.just([5.0]), st.just([])),
    "tolerance": st.one_of(NOT_FINITE, st.floats(max_value=0)),
    "workers": st.one_of(st.integers(max_value=0), st.integers(min_value=10 ** 3),
                         st.floats(), st.text(max_size=2)),
    "out": st.sampled_from(["/proc/x", "/etc/hostname/x", ""]),
    "q0": SHAPES,
}


@fuzz(150)
@given(option=st.sampled_from(sorted(STUDY_OPTIONS)), data=st.data())
def test_study_refuses_before_any_work(option, data, tmp_path_factory):
    value = data.draw(STUDY_OPTIONS[option])
    if option == "original" and value in S.morphing() or option == "q0" and value is None:
        return
    kwargs = {"original": "rotary_pendulum", "values": [1.0, 2.0], "closed_loop": False,
              "out": str(tmp_path_factory.mktemp("s")), option: value}
    original = kwargs.pop("original")
    assert rejected(lambda: study.study(original, **kwargs))


CLI_CASES = st.one_of(
    st.tuples(st.just("simulate"), st.sampled_from(NAMES), st.sampled_from(["--set", "--ic"]),
              st.builds(lambda k, v: f"{k}={v}", st.sampled_from(["l", "m_p", "R", "x", "theta",
                                                                   "theta_dot", "zz"]),
                        st.sampled_from(["nan", "inf", "-inf", "1e400", "1e308", "-1e300",
                                         "abc", "", "1e-400", "0x10"]))),
    st.tuples(st.just("simulate"), st.sampled_from(NAMES),
              st.sampled_from(["--duration", "--every", "--form", "--engine", "--variant",
                               "--controller", "--out", "--hold"]),
              st.sampled_from(["nan", "-1", "0", "1e300", "abc", "/proc/x.csv", "x.txt", ""])),
    st.tuples(st.sampled_from(["crosscheck", "report"]), st.just("--states"),
              st.sampled_from(["-1", "0", "100000000", "abc", "1.5", "nan"])),
    st.tuples(st.just("crosscheck"), st.just("--seed"),
              st.sampled_from(["-1", "abc", "1.5", "nan", "4294967296"])),
    st.tuples(st.just("study"), st.sampled_from(NAMES), st.just("--workers"),
              st.sampled_from(["0", "-3", "100000", "nan", "abc"])),
    st.tuples(st.just("study"), st.sampled_from(NAMES), st.just("--values"),
              st.sampled_from(["nan", "1,1", "abc", "-1,2", "0,1", "1", "inf,2", ""])),
    st.tuples(st.just("study"), st.sampled_from(NAMES), st.just("--tolerance"),
              st.sampled_from(["0", "-3", "nan", "inf", "abc"])),
    st.tuples(st.just("study"), st.sampled_from(NAMES), st.just("--family"),
              st.sampled_from(["abc", "tipp", "", "0"])),
    st.tuples(st.just("study"), st.sampled_from(NAMES), st.just("--out"),
              st.sampled_from(["/proc/x", "/etc/hostname/x", ""])),
    st.tuples(st.just("model"), NEAR_MISS.filter(lambda s: isinstance(s, str) and s
                                                 and not s.startswith("-"))),
    st.tuples(st.just("render"), st.sampled_from(NAMES), st.just("-o"),
              st.sampled_from(["/nonexistent/x.mp4", "x.avi", "/proc/x.mp4"])),
    st.tuples(st.just("derive"), st.sampled_from(NAMES),
              st.sampled_from(["--grow", "--family", "--repeating", "--rule"]),
              st.sampled_from(["", "zz", "g", "1e3", "a,b", "L1,L1,g", "x=1", "=", "abc"])),
    st.tuples(st.sampled_from(["derive", "crosscheck"]), st.just("--mjcf"),
              st.sampled_from(["/nonexistent.xml", "/etc/hostname", "", "x.txt", "/proc"])),
)


@fuzz(200)
@given(argv=CLI_CASES)
def test_cli_bad_input_is_exit_2_and_one_line(argv):
    argv = [str(a) for a in argv]
    if argv[0] == "model" and argv[1] in NAMES:
        return
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(argv + (["--duration", "0.01"] if argv[0] == "simulate"
                            and "--duration" not in argv else []))
    text = err.getvalue()
    assert "Traceback" not in text
    if code == 0:  # a draw that happens to be valid (e.g. --every 1e300 is not, -1 is)
        pytest.fail(f"accepted {argv}")
    assert code == 2, (argv, code, text)
    assert text.strip().count("\n") == 0 or text.startswith("usage:"), text


# --------------------------------------------------------------------------
# Every described system and every engine option (issue 17, item 3): legal draws must
# give a run (ok, diverged or invalid, finite, with its cause), bad ones InputError.

#: each engine option's legal values (the other engine must refuse each), and a bad one
ENGINE_VALUES = {
    "integrator": st.sampled_from(INTEGRATORS + ("rk4", "")),
    "timestep": st.sampled_from([1e-4, 1e-3, 4e-3, 0.1, 0.2, 0.0]),
    "stages": st.booleans(),
    "sample": st.sampled_from([1e-3, 5e-3, 0.02, 0.05]),
    "rtol": st.sampled_from([1e-12, 1e-8, 1e-3, 1.0]),
    "atol": st.sampled_from([1e-14, 1e-9, 2.0]),
    "hold": st.sampled_from([1e-3, 5e-3, 0.02, 0.05]),
}
#: engine options, and what else simulate takes that shapes a run
RUN_OPTIONS = st.fixed_dictionaries(
    {"engine": st.sampled_from(["mujoco", "analytic"]), "form": st.sampled_from(FORMS)},
    optional={**ENGINE_VALUES, "variant": st.sampled_from(["joint", "contact"]),
              "plant": st.sampled_from(["same", "heavier", "other"])})
DURATION = 0.02


def plant_of(system, how):
    """The true plant: the system itself, one with its first parameter 10 % up, or another."""
    if how == "heavier":
        first = system.Params.names()[0]
        return type(system)(**{first: 1.1 * getattr(system.params, first)})
    return system if how == "same" else S.get(next(n for n in NAMES if n != system.name))


def check_run(traj):
    """What every run answers: a status, finite samples in time order, and a cause
    with a time exactly when it did not end ok."""
    assert traj.status in ("ok", "diverged", "invalid")
    assert np.all(np.isfinite(traj.q)) and np.all(np.isfinite(traj.qd))
    assert np.all(np.isfinite(traj.u)) and np.all(np.diff(traj.t) > 0)
    assert (traj.cause is None) == traj.ok == (traj.diverged_at is None)
    if not traj.ok:
        assert isinstance(traj.cause, str) and traj.cause and math.isfinite(traj.diverged_at)


@runs(160)
@given(name=st.sampled_from(NAMES), options=RUN_OPTIONS)
def test_every_system_and_engine_option(warm, name, options):
    system = S.get(name)
    engine = options["engine"]
    if "plant" in options:
        options["plant"] = plant_of(system, options["plant"])
    foreign = [o for o in ENGINE_OPTIONS if o in options
               and ENGINE_OPTIONS[o][0] != engine and options[o] not in (None, False)]
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AccuracyWarning)
            traj = simulate(system, duration=DURATION, **options)
    except InputError as exc:
        event(f"refused: {exc.name}")
        return
    event(f"ran: {traj.status}")
    assert not foreign, f"{engine} ignored {foreign}"
    check_run(traj)
    settings_ = traj.settings
    if engine == "mujoco":
        assert settings_["integrator"] == options.get("integrator", "RK4")
        if "timestep" in options:
            assert settings_["timestep"] == options["timestep"]
    else:
        assert settings_["hold"] == options.get("hold")


@runs(40)
@given(name=st.sampled_from(NAMES),
       where=st.sampled_from(["param", "q0", "qd0", "duration", "timestep", "state_limit",
                              "sample", "hold"]), sign=st.sampled_from([1, -1]))
def test_integers_beyond_float_range(name, where, sign):
    """10**400 anywhere is InputError (it raised OverflowError, in Params too)."""
    huge = sign * 10 ** 400
    cls = S.SYSTEMS[name]
    if where == "param":
        assert rejected(lambda: S.get(name, **{cls.Params.names()[-1]: huge}))
        return
    n = len(cls.coordinates)
    value = [huge] + [0] * (n - 1) if where in ("q0", "qd0") else huge
    engine = "analytic" if where in ("sample", "hold") else "mujoco"
    assert rejected(lambda: simulate(S.get(name), engine=engine, **{where: value}))


def legal_extremes(name):
    """Some parameters of ``name`` at log-uniform magnitudes over the legal range
    (``PARAM_MAGNITUDE``), the others at their defaults."""
    names = [f for f in S.SYSTEMS[name].Params.names()
             if S.SYSTEMS[name].Params.describe()[f]["default"] is not None]
    lo, hi = (math.log10(x) for x in PARAM_MAGNITUDE)
    return st.dictionaries(st.sampled_from(names),
                           st.floats(lo, hi).map(lambda e: 10.0 ** e), min_size=1, max_size=3)


@runs(60)
@given(name=st.sampled_from(NAMES), data=st.data())
def test_extreme_legal_parameters(warm, name, data):
    """Extreme legal parameters: refused (InputError), or a system whose accelerations are
    finite or refused naming its parameters, whose MuJoCo runs are reported, and whose
    MuJoCo mass matrix meets the cross-check's bar or says it does not (AccuracyWarning).
    The analytic engine is not rolled out here: at extreme mass ratios the equations are
    stiff and DOP853 (explicit, rtol 1e-11) takes steps of ~1e-9 s (three_link_target at
    m3 = 1.4e10 ran over 10 minutes for 0.02 s), a cost, not a wrong answer; its
    accelerations are checked above at the same parameters."""
    engine = "mujoco"
    params = data.draw(legal_extremes(name))
    try:
        system = S.get(name, **params)
    except InputError:
        return
    n = len(system.coordinates)
    q = np.full(n, PROBE_STATE)
    for form in ("full", "dimensionless"):
        try:
            out = system.equations(form).accelerations(q, np.zeros(n), np.zeros(len(system.inputs)))
        except InputError:
            continue
        assert np.all(np.isfinite(out))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", AccuracyWarning)
        try:
            plant = MujocoPlant(system)
        except InputError:
            return
        traj = simulate(system, engine=engine, q0=q, duration=DURATION)
    check_run(traj)
    M = system.equations("full").mass_matrix(q)
    with np.errstate(all="ignore"):
        error = np.max(np.abs(plant.mass_matrix(q) - M)) / np.max(np.abs(M))
    warned = any(issubclass(w.category, AccuracyWarning) for w in caught)
    assert error <= MUJOCO_TOLERANCE or warned, (params, error)


def misbehaving_laws(m):
    """Laws that give garbage (what, from when) or cannot be called at all."""
    values = {"nan": lambda: [math.nan] * m, "inf": lambda: [math.inf] * m,
              "short": lambda: [0.0] * (m + 1), "complex": lambda: [1j] * m,
              "none": lambda: None, "text": lambda: "u", "ragged": lambda: [[0.0], 1.0],
              "zero division": lambda: 1 / 0, "type error": lambda: None + 1}
    return st.sampled_from(sorted(values)).map(lambda k: values[k])


@runs(80)
@given(name=st.sampled_from(NAMES), engine=st.sampled_from(["mujoco", "analytic"]),
       t_bad=st.sampled_from([0.0, 0.01]), data=st.data())
def test_laws_that_give_garbage(warm, name, engine, t_bad, data):
    """A law gone wrong from t_bad is a diverged run from t_bad (within a step or sample)."""
    system = S.get(name)
    value = data.draw(misbehaving_laws(len(system.inputs)))
    zero = [0.0] * len(system.inputs)
    law = lambda t, q, qd: zero if t < t_bad else value()  # noqa: E731
    extra = {"sample": 1e-3} if engine == "analytic" else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", AccuracyWarning)
        traj = simulate(system, engine=engine, controller=law, duration=DURATION, **extra)
    check_run(traj)
    step = traj.settings.get("timestep", 1e-3)
    assert traj.diverged and t_bad <= traj.diverged_at <= t_bad + step * (1 + 1e-9), traj.cause


@fuzz(40)
@given(name=st.sampled_from(NAMES), engine=st.sampled_from(["mujoco", "analytic"]),
       law=st.sampled_from([lambda: 0, lambda t: 0, lambda t, q: 0, lambda t, q, qd, w: 0,
                            len, 1.0, "lqr"]))
def test_laws_that_cannot_be_called(name, engine, law):
    assert rejected(lambda: simulate(S.get(name), engine=engine, controller=law, duration=0.01))


#: bad values only: None is each option's default, and a draw accepted would run a study
GIVEN = BAD_NUMBERS.filter(lambda v: v is not None)
BASIN_BAD = {
    "grid": st.one_of(st.integers(max_value=1), st.integers(min_value=10 ** 4), GIVEN),
    "timestep": st.one_of(st.floats(max_value=0), st.just(10.0), GIVEN),
    "horizon": st.one_of(st.floats(max_value=0), NOT_FINITE.filter(lambda v: v is not None)),
    "values": st.one_of(st.just([]), st.lists(st.one_of(GIVEN, st.floats(max_value=0)),
                                              min_size=1, max_size=2)),
    "family": st.one_of(st.text(max_size=4), st.integers()),
    "controller": st.one_of(st.text(max_size=4), st.integers()),
    "ranges": st.one_of(GIVEN, st.just(((1.0, -1.0), (0.0, 1.0)))),
    "mirror": st.one_of(st.integers(), st.text(max_size=2)),
}
LQR_BAD = {"values": BASIN_BAD["values"] | st.just([1.0]),
           "family": BASIN_BAD["family"], "weights": st.one_of(GIVEN, st.text(max_size=3))}


@fuzz(80)
@given(name=st.sampled_from(S.morphing()), which=st.sampled_from(["basin", "lqr"]),
       data=st.data())
def test_basin_and_lqr_refuse_before_any_work(name, which, data):
    """Every morphing system (the described ones too): a bad option of basin or lqr is
    InputError before a run starts (a draw the function accepts would run: too slow)."""
    table = BASIN_BAD if which == "basin" else LQR_BAD
    option = data.draw(st.sampled_from(sorted(table)))
    value = data.draw(table[option])
    if option == "family" and value in [f.name for f in S.SYSTEMS[name].families] or (
            option == "controller" and value in controllers.available(name)):
        return
    call = basin_mod.basin if which == "basin" else lqr_mod.lqr
    assert rejected(lambda: call(name, **{option: value}))
