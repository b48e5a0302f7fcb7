"""``morphval bench``'s figures are ratios of timings taken in one run (no timed
assertions: the machines are shared and noisy)."""
import math

import numpy as np
import pytest

import controllers
from morphval import bench, systems
from morphval.sim import batch
from morphval.sim.simulate import simulate


def test_closed_loop_and_batch_figures_are_positive_ratios(monkeypatch):
    monkeypatch.setattr(bench, "REPEATS", 1)
    doc = bench.closed_loop(duration=0.05)
    laws = {"cart_pole", "rotary_pendulum", "pendubot", "two_link"}
    assert set(doc) >= laws
    for r in doc.values():
        assert math.isfinite(r["ratio"]) and r["ratio"] > 0
    assert all(math.isfinite(doc[n]["stages_ratio"]) and doc[n]["stages_ratio"] > 0 for n in laws)
    assert all(doc[f"analytic_{n}"]["mujoco_over_analytic"] > 0 for n in ("cart_pole", "two_link"))
    b = bench.batched(nsim=4, duration=0.05)
    assert set(b) >= laws and all(r["nsim"] == 4 and r["ratio"] > 0 for r in b.values())


@pytest.mark.parametrize("name", ["cart_pole", "rotary_pendulum", "pendubot", "two_link"])
def test_batched_closed_loop_is_bit_identical_to_single_rollouts(name):
    """Every law on a batch: each run is the same bits as ``simulate`` of it alone (the
    law elementwise on arrays and on floats gives the same numbers: numpy's and math's
    sin and cos agree here to the bit on these states, measured), with the same
    verdict."""
    system = systems.get(name)
    law = controllers.make(None, system, "full")
    start = np.asarray(system.closed_loop_state)
    q0 = start + np.array([[0.0, 0.0], [0.05, -0.03], [-0.02, 0.04]])
    run = batch.closed_loop(system, law, q0, np.zeros_like(q0), 0.5)
    for i in range(3):
        one = simulate(system, controller=law, q0=q0[i], duration=0.5)
        np.testing.assert_array_equal(one.q, run.q[:, i, :])
        assert run.status[i] == one.status


def test_analytic_engine_agrees_with_a_hand_written_solve_ivp():
    """The engine's ODE is scipy's on the same field: the cart-pole's closed loop from the
    benchmark start ends at the same state over 10 s. The engine evaluates the field on
    floats (math, and M solved by Cramer's rule) where the hand-written one uses numpy
    and LAPACK, so the two differ by rounding only: 1.1e-16 measured (x 0.62 m, theta
    1.5e-3 rad); 1e-13 leaves a thousand-fold margin and still
    fails on any difference of field or step."""
    system = systems.get("cart_pole")
    law = controllers.make(None, system, "full")
    q0 = np.array(system.closed_loop_state)
    ours = simulate(system, engine="analytic", controller=law, q0=q0, duration=10.0)
    theirs = bench._scipy_rollout(system, law, q0, 10.0)
    np.testing.assert_allclose(ours.q[-1], theirs.y[:2, -1], rtol=0, atol=1e-13)
    np.testing.assert_array_equal(ours.t, theirs.t)


def test_a_timed_run_that_stopped_early_gives_no_ratio():
    """A diverged run is shorter work: its timing must not become a (flattering) ratio."""
    bench._complete("ok runs", ["ok", "ok"])
    with pytest.raises(bench.TruncatedRun, match="diverged"):
        bench._complete("a batch", np.array(["ok", "diverged"]))


def test_startup_times_the_whole_crosscheck_against_bare_python(monkeypatch):
    monkeypatch.setattr(bench, "REPEATS", 1)
    doc = bench.startup(states=2)
    assert doc["systems"] == 7 and doc["states"] == 2       # the thesis's seven
    assert 0 < doc["floor_seconds"] and 0 < doc["seconds"] and doc["ratio"] > 0
    assert math.isclose(doc["ratio"], doc["floor_seconds"] / doc["seconds"])
    assert 0 < doc["bare_seconds"] and 0 < doc["version_seconds"]  # --version's start-up
    assert math.isclose(doc["version_ratio"], doc["bare_seconds"] / doc["version_seconds"])


def test_startup_of_a_crosscheck_that_fails_is_an_error_not_a_time(monkeypatch):
    monkeypatch.setattr(bench, "REPEATS", 1)
    monkeypatch.setattr(bench, "startup_systems", lambda: ("no_such_system",))
    with pytest.raises(RuntimeError, match="exited 2"):
        bench.startup(states=2)


def test_the_bench_covers_the_systems_that_declare_themselves_the_thesiss():
    """No list of names: the start-up cross-check is every system with ``thesis`` set, the
    timed study the first of them that morphs and has a law."""
    from morphval.systems import SYSTEMS

    assert bench.startup_systems() == ("ball_beam", "ball_arc", "cart_pole", "rotary_pendulum",
                                       "pendubot", "two_link", "cart_pole_fa")
    assert not any(SYSTEMS[n].thesis for n in ("acrobot", "three_link", "cart_double_pole"))
    assert bench.study_system() == "rotary_pendulum"


@pytest.mark.slow
def test_derive_of_a_chain_is_timed_against_kanes_method(monkeypatch):
    """``derive.<n>``: KanesMethod's whole process over morphval derive's, both of which
    must succeed (a failing derive or Kane script is the bench's error, not a time).
    Slow: four processes deriving a cart with two links (20-50 s on two shared cores)."""
    monkeypatch.setattr(bench, "REPEATS", 1)
    doc = bench.derive_chains(links=(2,))
    r = doc["2"]
    assert 0 < r["kane_seconds"] and 0 < r["seconds"] and 0 < r["grow_seconds"]
    assert math.isclose(r["ratio"], r["kane_seconds"] / r["seconds"])
    assert math.isclose(r["grow_ratio"], bench.DERIVE_GROW_BAR / r["grow_seconds"])
    monkeypatch.setattr(bench, "CHAIN_FILE", "raise SystemExit('no chain')\n")
    with pytest.raises(RuntimeError, match="exited"):
        bench.derive_chains(links=(2,))


def test_timed_processes_run_with_the_cache_off(monkeypatch):
    """A repeat of ``morphval derive`` would otherwise time reading what the first stored."""
    import subprocess

    seen = []
    monkeypatch.setattr(subprocess, "run", lambda *a, env=None, **k: seen.append(env) or
                        subprocess.CompletedProcess(a, 0, "", ""))
    bench._process("-c", "pass")
    assert seen[0]["MORPHVAL_CACHE"] == "off"
