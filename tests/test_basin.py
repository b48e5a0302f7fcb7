"""``morphval basin``: basins of attraction as the system grows, beside the target's.

Every expected number below was measured (the module docstring of
``morphval.studies.basin`` has the measurements); each comment gives the margin.
"""
import json
import pickle

import numpy as np
import pytest

from morphval import distributed
from morphval.cli import main
from morphval.errors import InputError
from morphval.studies import basin as B

CONTRACT = {"system", "target", "controller", "points", "target_fraction", "fitted_order"}


@pytest.fixture(scope="module")
def rotary():
    """rotary_pendulum on a 6 x 6 grid at R = 1 m (the thesis's) and 21.5 m, defaults
    otherwise (rho in [-10, 10], theta in [-1.5, 1.5], 450 t/gamma, 30 ms steps)."""
    return B.basin("rotary_pendulum", values=[1.0, 21.5], grid=6)


def test_rotary_basin_is_the_cart_poles_at_large_R(rotary):
    # theta0 in {+-0.3, +-0.9} settles, +-1.5 crosses the shaping law's singularity
    # (cos^2 theta = (1 + k1)/(kappa + 1), |theta| ~ 1.16 rad): 24 of 36 states, at every
    # R from 1 m on exactly as on the cart (the 100 x 100 run: 74.0 % at all ten R).
    # The grid's rows sit 0.25 rad or more from that boundary, so the count is exact.
    assert rotary["target"] == "cart_pole" and rotary["controller"] == "controlled_lagrangian"
    assert rotary["target_fraction"] == pytest.approx(24 / 36)
    for p in rotary["points"]:
        assert p["stabilized_fraction"] == pytest.approx(24 / 36)
        assert p["distance_to_target"] == 0.0
        assert p["basin"] == rotary["target_basin"]
    assert rotary["fitted_order"] is None          # no value with distance > 0
    for rows in [rotary["target_basin"]] + [p["basin"] for p in rotary["points"]]:
        assert set(rows[0]) == set(rows[-1]) == {B.DIVERGED}      # theta0 = -+1.5
        assert all(set(r) == {B.STABILIZED} for r in rows[1:-1])


def test_rotary_small_arm_crosses_the_singularity_the_cart_does_not():
    # At R = 0.1 m (0.47 l) and the models' own 1 ms steps the arm's basin ends at
    # |theta0| = 0.56 rad (the cart's at 1.16, measured on a 0.02 rad sweep): from
    # theta0 = 0.9 the arm's law crosses its singularity within the first swing (by
    # t/gamma = 30 here), the cart's does not, and from theta0 = 0.3 neither does.
    doc = B.basin("rotary_pendulum", values=[0.1], grid=2, ranges=((-1.0, 1.0), (0.3, 0.9)),
                  horizon=30.0, timestep=0.001)
    low, high = doc["points"][0]["basin"]
    assert high == B.DIVERGED * 2 and B.DIVERGED not in low
    assert B.DIVERGED not in "".join(doc["target_basin"])
    assert "singular" in next(iter(doc["points"][0]["causes"]))


def test_pendubot_morphed_law_stabilizes_nothing():
    # Eq 5.2.31 has no theta' feedback (its linearization always has a root in the right
    # half plane): off the goal nothing settles, whatever the horizon. An even grid
    # leaves out the goal itself, the one state that stays put. Short horizon, as
    # nothing about the verdict needs the slow full law's 4000 t/gamma.
    doc = B.basin("pendubot", values=[2.0], grid=4, horizon=60.0)
    assert doc["target_fraction"] == 0.0
    assert B.STABILIZED not in "".join(doc["target_basin"])


@pytest.mark.slow
def test_pendubot_full_law_stabilizes_a_band_its_morph_nothing():
    # The full pendubot at its own L1 = 2 m settles (its slowest mode: ~500 t/gamma) from
    # 34 of 36 states of a 6 x 6 grid over rho in [-2, 2], q2 in [-1.2, 1.2] by 3200
    # t/gamma at 1, 2 and 5 ms alike; the default horizon of 4000 leaves the margin.
    doc = B.basin("pendubot", values=[2.0], grid=6, ranges=((-2.0, 2.0), (-1.2, 1.2)))
    assert doc["target_fraction"] == 0.0
    assert doc["points"][0]["stabilized_fraction"] >= 30 / 36     # measured 34/36
    assert doc["points"][0]["distance_to_target"] == 1.0


def test_json_contract_and_no_nan(rotary):
    assert CONTRACT <= set(rotary)
    for p in rotary["points"]:
        assert {"value", "stabilized_fraction", "distance_to_target"} <= set(p)
    text = json.dumps(rotary, allow_nan=False)
    assert json.loads(text)["fitted_order"] is None
    assert rotary["coordinates"] == ["rho", "theta"] and rotary["grid"] == 6


def test_mirrored_half_grid_equals_the_full_grid():
    # The thesis's closed loops are odd (f(-x) = -f(x) to 8e-15), so (-rho, -theta) runs
    # as the mirror of (rho, theta): the half grid gives the full grid's map exactly, at
    # any horizon. At 150 t/gamma (a third of the default 450) the map holds all three
    # verdicts (diverged, ok but not yet settled, stabilized: measured), so the equality
    # compares each kind.
    kw = dict(values=[1.0], grid=5, horizon=150.0)
    half, full = B.basin("rotary_pendulum", **kw), B.basin("rotary_pendulum", mirror=False, **kw)
    assert half["points"][0]["mirrored"] and not full["points"][0]["mirrored"]
    assert half["points"][0]["runs"] == 13 and full["points"][0]["runs"] == 25
    assert half["points"][0]["basin"] == full["points"][0]["basin"]
    assert half["target_basin"] == full["target_basin"]
    assert half["points"][0]["causes"] == full["points"][0]["causes"]
    assert {B.DIVERGED, B.UNSETTLED, B.STABILIZED} <= set("".join(full["points"][0]["basin"]))


def test_an_asymmetric_law_is_not_mirrored(monkeypatch):
    spec = B._spec("rotary_pendulum", None, None, 4, 10.0, 0.03, None, True)[0]
    assert B.odd(spec, 1.0) and B.odd(spec, None)
    system, form, law = B._closed_loops(spec, 1.0)
    monkeypatch.setattr(B, "_closed_loops", lambda s, v: (
        system, form, lambda t, q, qd: law(t, q, qd) + 0.1))   # the law plus a constant
    assert not B.odd(spec, 1.0)


def test_distance_and_order():
    a = np.array([[True, True], [False, False]])
    assert B.distance(a, a) == 0.0
    assert B.distance(a, ~a) == 1.0
    assert B.distance(np.zeros((2, 2), bool), np.zeros((2, 2), bool)) is None  # both empty
    assert B.distance(a, np.zeros((2, 2), bool)) == 1.0     # one empty beside one that is not
    assert B.distance(a, np.array([[True, False], [False, False]])) == pytest.approx(0.5)
    assert B.distance(["ss", "dd"], ["sd", "oo"]) == pytest.approx(0.5)
    points = [{"value": v, "distance_to_target": 3.0 * v ** -2} for v in (10.0, 100.0, 1000.0)]
    assert B.fitted_order(points).order == pytest.approx(2.0)
    none = B.fitted_order(points[:1] + [{"value": 50.0, "distance_to_target": 0.0}])
    assert none.order is None and "1 of 2 values with distance > 0" in none.reason
    assert B.fitted_order(points + [{"value": 1e4, "distance_to_target": None}]).order == \
        pytest.approx(2.0)                                   # a null distance is left out


def test_plot_and_table(rotary, tmp_path):
    path = tmp_path / "basins.png"
    B.plot(rotary, str(path))
    assert path.stat().st_size > 10_000
    text = B.table(rotary)
    assert "rotary_pendulum -> cart_pole" in text and "target" in text


def test_scheduler_runs_picklable_jobs(monkeypatch):
    calls = []

    def fake_map_jobs(function, jobs, scheduler, on_done, systems=()):  # a Dask worker's
        function, jobs = pickle.loads(pickle.dumps((function, list(jobs))))
        calls.append(scheduler)
        for job in reversed(jobs):                             # in any order
            on_done(job, function(job))

    monkeypatch.setattr(distributed, "map_jobs", fake_map_jobs)
    kw = dict(values=[1.0, 2.0], grid=3, horizon=20.0)
    remote, local = B.basin("rotary_pendulum", scheduler="local", **kw), B.basin("rotary_pendulum", **kw)
    assert calls == ["local"]
    assert [p["basin"] for p in remote["points"]] == [p["basin"] for p in local["points"]]
    assert remote["target_basin"] == local["target_basin"]


@pytest.mark.parametrize("kwargs,name", [
    (dict(system="nope"), "system"),
    (dict(system="acrobot"), "controller"),           # morphs, but has no law
    (dict(system="cart_pole"), "system"),             # a law, but no target
    (dict(system="rotary_pendulum", values=[0.0]), "values[0]"),
    (dict(system="rotary_pendulum", values=[-1.0, 2.0]), "values[0]"),
    (dict(system="rotary_pendulum", values=[1.0, 1.0]), "values"),
    (dict(system="pendubot", values=[0.5]), "values[0]"),   # tip family: L1 > L1 - Lc1
    (dict(system="rotary_pendulum", grid=1), "grid"),
    (dict(system="rotary_pendulum", horizon=0.0), "horizon"),
    (dict(system="rotary_pendulum", controller="ida_pbc"), "controller"),
    (dict(system="rotary_pendulum", ranges=((1.0, -1.0), (0.0, 1.0))), "ranges[0]"),
    (dict(system="rotary_pendulum", scheduler=""), "scheduler"),
])
def test_bad_input(kwargs, name):
    with pytest.raises(InputError) as info:
        B.basin(**kwargs)
    assert info.value.name == name


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("argv,message", [
    (["basin", "nope"], "unknown system 'nope'"),
    (["basin", "acrobot"], "no default control law"),
    (["basin", "rotary_pendulum", "--values", "0,1"], "positive"),
    (["basin", "rotary_pendulum", "--values", "a,b"], "numbers separated by commas"),
    (["basin", "rotary_pendulum", "--grid", "1"], "grid"),
    (["basin", "rotary_pendulum", "--ranges", "1,2,3"], "four numbers"),
])
def test_cli_bad_input_exit_2(capsys, tmp_path, argv, message):
    code, out, err = run(capsys, *argv, "--out", str(tmp_path))
    assert code == 2 and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and out == ""


def test_cli_json_and_files(capsys, tmp_path):
    code, out, _ = run(capsys, "basin", "rotary_pendulum", "--values", "1,3", "--grid", "3",
                       "--horizon", "20", "--out", str(tmp_path), "--json", "--quiet")
    assert code == 0                     # it ran and wrote its files: a result, whatever it shows
    doc = json.loads(out)
    assert CONTRACT <= set(doc) and [p["value"] for p in doc["points"]] == [1.0, 3.0]
    assert (tmp_path / "rotary_pendulum_fixed_basin.json").exists()
    assert (tmp_path / "rotary_pendulum_fixed_basin.png").exists()


@pytest.mark.slow
def test_ten_thousand_states_ten_values():
    """The issue's size: 10^4 states x 10 values (see the module docstring for times)."""
    doc = B.basin("rotary_pendulum", grid=100)
    assert doc["states"] == 10_000 and len(doc["points"]) == 10


# ---- two empty basins are no agreement; a timestep too coarse is refused ---------------
#: every state beyond the shaping law's singular band (|theta0| > 1.16 rad, the rotary
#: pendulum's and the cart's alike) crosses it within the first swing (by t/gamma = 30)
SINGULAR_BOX = dict(values=[10.0, 100.0], grid=2, ranges=((-1.0, 1.0), (1.45, 1.5)),
                    horizon=30.0)


def test_two_empty_basins_have_a_null_distance_with_the_reason():
    doc = B.basin("rotary_pendulum", **SINGULAR_BOX)
    assert doc["target_fraction"] == 0.0 and doc["target_ok_fraction"] == 0.0
    for p in doc["points"]:
        assert p["stabilized_fraction"] == 0.0 and p["ok_fraction"] == 0.0
        assert p["distance_to_target"] is None and p["distance_reason"] == B.EMPTY
        assert "singular" in next(iter(p["causes"]))
    assert doc["ended_ok"] is False and doc["fitted_order"] is None
    json.dumps(doc, allow_nan=False)
    text = B.table(doc)
    assert "nothing ended ok" in text and B.EMPTY in text


def test_cli_exits_1_when_nothing_ended_ok(capsys, tmp_path):
    (lo_x, hi_x), (lo_a, hi_a) = SINGULAR_BOX["ranges"]
    code, out, _ = run(capsys, "basin", "rotary_pendulum", "--values", "10,100", "--grid", "2",
                       f"--ranges={lo_x},{hi_x},{lo_a},{hi_a}", "--horizon", "30",
                       "--out", str(tmp_path), "--json", "--quiet")
    doc = json.loads(out)
    assert code == 1 and not doc["ended_ok"]
    assert [p["distance_to_target"] for p in doc["points"]] == [None, None]


def test_a_timestep_beyond_the_closed_loops_bar_is_refused(capsys, tmp_path):
    """The issue's run: 1 s is 6.75 t/gamma (gamma = sqrt(l/g) = 0.148 s), beyond RK4's
    h |lambda| = 2.785 at the natural frequency 1 per t/gamma (the rotary pendulum's
    closed loop is slower: its fastest mode 0.395 per t/gamma), so at most 0.412 s."""
    with pytest.raises(InputError) as info:
        B.basin("rotary_pendulum", timestep=1.0, grid=4, values=[10.0, 100.0])
    assert info.value.name == "timestep" and "at most 0.412 s" in str(info.value)
    code, out, err = run(capsys, "basin", "rotary_pendulum", "--timestep", "1", "--grid", "4",
                         "--values", "10,100", "--out", str(tmp_path))
    assert code == 2 and "timestep" in err and out == "" and len(err.strip().splitlines()) == 1


def test_the_bar_is_the_fastest_closed_loop_mode_and_passes_the_measured_defaults():
    """Each default timestep (measured against 1 ms: module docstrings of the systems) is
    below the bar, and the bar follows the law: the pendubot's IDA-PBC has modes far
    faster than the natural frequency (57 per t/gamma on the morphed law at its base)."""
    from morphval.systems import lookup

    for name in ("rotary_pendulum", "pendubot", "two_link"):
        spec, base = B._spec(name, None, None, None, None, None, None, True)
        values = list(base.reference() * np.logspace(*B.defaults(name).decades, B.DEFAULT_VALUES))
        B.check_timestep(spec, base, values)         # no InputError
        omega, _ = B.fastest_rate(spec, values)
        assert spec.timestep / base.scaling().gamma * omega <= B.RK4_BOUND
    spec, base = B._spec("pendubot", None, None, None, None, None, None, True)
    omega, where = B.fastest_rate(spec, [2.0])
    assert omega > 10 and where.endswith("on the target")
    gamma = lookup("pendubot")().scaling().gamma
    with pytest.raises(InputError):
        B.check_timestep(B._spec("pendubot", None, None, None, None,
                                 1.01 * B.RK4_BOUND * gamma / omega, None, True)[0], base, [2.0])


def test_a_system_without_declared_basin_settings_gets_the_defaults():
    from morphval.systems import BasinSettings, lookup

    cls = lookup("three_link")
    assert cls.basin == BasinSettings() and "basin" not in vars(cls)
    d = B.defaults("three_link")
    assert d.horizon == cls.closed_loop_horizon and d.timestep is None
    assert B.defaults("rotary_pendulum") is lookup("rotary_pendulum").basin
