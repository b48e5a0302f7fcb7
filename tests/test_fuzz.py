"""Users break things: property-based fuzzing of every public entrance with bad input.

Each interface below gets hundreds of generated bad inputs (wrong types, NaN,
infinities, values at the edge of float range, near-miss names, wrong shapes,
unwritable paths) and must answer each with the project's ``InputError`` (the
command line: exit status 2 and one line on stderr): never another exception,
never a traceback, never a hang (hypothesis's deadline bounds each case). The
counts per interface are the ``max_examples`` below (1,500 in all).
"""
import io
import math
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import controllers
from controllers.controlled_lagrangian import CLGains
from controllers.pendubot_ida_pbc import IdaPbcGains
from morphval import systems as S
from morphval.cli import main
from morphval.errors import InputError
from morphval.sim.simulate import simulate
from morphval.studies import study

def fuzz(n):
    """n generated cases, each bounded to 2 s, the same cases on every run."""
    return settings(max_examples=n, deadline=2000, derandomize=True, database=None,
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


@fuzz(300)
@given(name=st.sampled_from(NAMES), option=st.sampled_from(sorted(SIM_OPTIONS)), data=st.data())
def test_simulate(name, option, data):
    system = S.get(name)
    value = data.draw(SIM_OPTIONS[option])
    if option == "plant" and value.name == name or (
            value is None and option in ("q0", "qd0", "sample", "timestep")) or (
            option in ("q0", "qd0") and isinstance(value, list)
            and len(value) == len(system.coordinates) and all(abs(x) <= 1 for x in value)):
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
