"""Sampled-data truth: MuJoCo holds the law over each step; the analytic engine, told to
hold it too, is the same closed loop, and the continuous law differs from it to first
order in the hold."""
import mujoco
import numpy as np
import pytest

import controllers
from morphval import systems as S
from morphval.checks import sampled
from morphval.errors import InputError
from morphval.sim.simulate import simulate


@pytest.fixture(scope="module")
def cart_pole():
    """The cart-pole's sampled-data document over 3 s, computed once for the two tests
    that read it (the held law's order, the law at the stages)."""
    return sampled.sampled_data("cart_pole", duration=3.0)


def test_mujoco_is_the_held_ode_and_the_hold_is_first_order(cart_pole):
    doc = cart_pole
    assert doc["status"] == "ok" and sampled.passed(doc)
    assert doc["mujoco_vs_held"] <= sampled.TOLERANCE  # measured 5e-11 over 10 s
    assert all(p["status"] == "ok" for p in doc["points"])
    diffs = [p["continuous_vs_held"] for p in doc["points"]]
    assert diffs[0] > diffs[1] > diffs[2] > 0
    assert abs(doc["order"] - 1) <= 0.1  # a zero-order hold lags by dt/2: order 1 (1.002)


def test_the_law_at_mujocos_rk4_stages_is_the_continuous_closed_loop(cart_pole):
    """With the law evaluated at every RK4 stage (MuJoCo's control callback) MuJoCo is
    RK4 of the continuous closed loop: measured 1.3e-10, 1.2e-11 and 7.5e-12 at 4, 2 and
    1 ms against the held law's 5.5e-2, 2.7e-2 and 1.4e-2. The bars: within TOLERANCE at
    1 ms, and a tenfold fall from 4 to 2 ms (order > 3; 11.5x measured, the 2 ms point
    already near the ODE's own 1e-11)."""
    doc = cart_pole
    stages = [p["mujoco_stages_vs_continuous"] for p in doc["points"]]
    held = [p["continuous_vs_held"] for p in doc["points"]]
    assert stages[-1] <= sampled.TOLERANCE and stages[-1] < 1e-6 * held[-1]
    assert stages[0] > 10 * stages[1]
    assert not sampled.passed({**doc, "points": [{**p, "mujoco_stages_vs_continuous": 1e-3}
                                                 for p in doc["points"]]})


def test_a_law_that_fails_between_steps_fails_only_at_the_stages():
    """Stage times are not step times: a law that raises (or gives NaN) only between
    steps never fails under the hold, and diverges at the stages, naming the step; the
    control callback is put back either way."""
    system = S.get("cart_pole")

    def raises(t, q, qd):
        if abs(t * 1e3 - round(t * 1e3)) > 1e-6:
            raise ZeroDivisionError("between steps")
        return np.zeros(1)

    def not_a_number(t, q, qd):
        return np.array([np.nan if 0.0505 < t < 0.0506 else 0.0])
    calls = []

    def warns_then_raises(t, q, qd):  # MuJoCo warns (BADCTRL) at one stage, then it raises
        if 0.0503 < t < 0.0506:
            calls.append(t)
            if len(calls) % 2 == 0:
                raise ZeroDivisionError("after a warning")
            return np.array([1e200])
        return np.zeros(1)
    for law, cause, at in [(raises, "RK4 stage of the step from t = 0", 0.0),
                           (not_a_number, "BADCTRL", 0.05),
                           (warns_then_raises, "after a warning (at an RK4 stage", 0.05)]:
        assert simulate(system, controller=law, q0=[0, 0.1], duration=0.1).status == "ok"
        run = simulate(system, controller=law, q0=[0, 0.1], duration=0.1, stages=True)
        assert run.status == "diverged" and cause in run.cause
        assert run.diverged_at == pytest.approx(at, abs=1e-12)
        assert run.settings["law_at"] == "stages"
        assert mujoco.get_mjcb_control() is None


def test_the_stages_in_a_dimensionless_run_are_its_continuous_law():
    """The callback reads and writes through the form's scaling: the dimensionless
    cart-pole at its stages against the dimensionless ODE over 50 t/gamma, measured 4.4e-11."""
    system = S.get("cart_pole")
    law = controllers.make(None, system, "dimensionless")
    q0, _ = system.scaling().state(np.array(system.closed_loop_state), np.zeros(2))
    run = simulate(system, form="dimensionless", controller=law, q0=q0, duration=50.0,
                   stages=True)
    ode = simulate(system, form="dimensionless", engine="analytic", controller=law, q0=q0,
                   duration=50.0, sample=run.t[1] - run.t[0])
    assert run.status == ode.status == "ok"
    assert sampled._difference(ode, run) <= sampled.TOLERANCE


def test_the_check_can_fail():
    """The continuous law is not MuJoCo's: over 3 s it is 1e6 times further off."""
    system = S.get("cart_pole")
    law = controllers.make(None, system, "full")
    q0 = system.closed_loop_state
    mj = simulate(system, controller=law, q0=q0, duration=3.0)
    cont = simulate(system, engine="analytic", controller=law, q0=q0, duration=3.0, sample=1e-3)
    assert np.max(np.abs(mj.q - cont.q[: len(mj.q)])) > 1e3 * sampled.TOLERANCE


@pytest.mark.parametrize("kwargs,message", [
    (dict(engine="analytic", hold=0.0), "hold"), (dict(engine="analytic", hold=-1e-3), "hold"),
    (dict(engine="analytic", hold=float("nan")), "hold"), (dict(hold=1e-3), "analytic engine"),
    (dict(engine="analytic", hold=1e-9, duration=1.0), "exceeds the limit"),
    (dict(stages="yes"), "True or False"), (dict(stages=1), "True or False"),
    (dict(engine="analytic", stages=True), "MuJoCo engine"),
    (dict(integrator="Euler", stages=True), "RK4")])
def test_bad_holds_are_input_errors(kwargs, message):
    with pytest.raises(InputError, match=message):
        simulate(S.get("cart_pole"), **{"duration": 0.1, **kwargs})


def test_a_diverged_run_fails_the_check():
    """A run cut short proves nothing: differences over what is left must not pass."""
    doc = {"status": "diverged", "mujoco_vs_held": 0.0}
    assert not sampled.passed(doc)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["cart_pole_full", "rotary_pendulum_full", "pendubot_full",
                                  "two_link_full"])
def test_mujoco_is_the_held_ode_over_a_scenarios_full_duration(name):
    """Over the thesis scenarios' full durations (60, 60, 600 and 20 s) MuJoCo and the
    held ODE stay one closed loop: measured 9.2e-11 (cart-pole), 1.2e-9 (rotary
    pendulum), 2.0e-11 (pendubot, 600 s: ~5 min) and 1.4e-12 (two-link); the issue's bar
    is 1e-6."""
    from morphval.checks.sampled import _difference
    from morphval.studies.scenarios import by_name

    s = by_name()[name]
    system = s.system_object()
    law = s.make_controller(system)
    mj = simulate(system, controller=law, q0=s.q0, qd0=s.qd0, duration=s.duration)
    dt = mj.settings["timestep"]
    held = simulate(system, engine="analytic", controller=law, q0=s.q0, qd0=s.qd0,
                    duration=s.duration, sample=dt, hold=dt)
    assert mj.status == held.status == "ok"
    assert _difference(mj, held) <= sampled.TOLERANCE


def test_the_reports_section_fails_with_any_law_that_fails(monkeypatch, tmp_path):
    """The main job's sampled-data section: one JSON document for every law, and a law
    whose run diverged fails the section (so the report says checks failed)."""
    import json

    from morphval import report

    good = {"system": "x", "law": "l", "duration": 1.0, "status": "ok", "order": 1.0,
            "mujoco_vs_held": 1e-12,
            "points": [{"hold": 1e-3, "status": "ok", "continuous_vs_held": 1e-2,
                        "mujoco_stages_vs_continuous": 1e-11}]}
    seen = []
    monkeypatch.setattr(sampled, "sampled_data",
                        lambda name: seen.append(name) or {**good, "system": name})
    lines, ok = report.sampled_markdown(str(tmp_path))
    spatial = {"bridge_crane", "tower_crane", "cart_spherical_pendulum",
               "rotary_spherical_pendulum", "cart_furuta_pole", "furuta"}  # their LQR
    assert ok and seen[:4] == ["cart_pole", "rotary_pendulum", "pendubot", "two_link"]
    assert set(seen[4:]) == spatial and len(seen) == 4 + len(spatial)
    doc = json.loads((tmp_path / "sampled.json").read_text())
    assert [d["system"] for d in doc["sampled_data"]] == seen and doc["passed"]
    monkeypatch.setattr(sampled, "sampled_data", lambda name: {
        **good, "system": name, "status": "diverged" if name == "pendubot" else "ok"})
    lines, ok = report.sampled_markdown(str(tmp_path))
    assert not ok and "FAILED" in "\n".join(lines)


def test_a_run_with_no_sample_is_no_difference_and_passes_no_bar():
    from types import SimpleNamespace

    grid = SimpleNamespace(t=np.arange(5) * 1e-3, q=np.zeros((5, 2)))
    empty = SimpleNamespace(t=np.empty(0), q=np.empty((0, 2)))
    assert np.isnan(sampled._difference(grid, empty))
    assert np.isnan(sampled._difference(empty, grid))
    late = SimpleNamespace(t=np.array([1.0]), q=np.zeros((1, 2)))  # beyond the grid's end
    assert np.isnan(sampled._difference(grid, late))
    point = {"hold": 1e-3, "mujoco_stages_vs_continuous": 1e-12}
    assert not sampled.passed({"status": "ok", "mujoco_vs_held": np.nan, "points": [point]})
    assert not sampled.passed({"status": "ok", "mujoco_vs_held": 1e-12,
                               "points": [{**point, "mujoco_stages_vs_continuous": np.nan}]})
