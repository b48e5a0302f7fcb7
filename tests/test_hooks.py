"""Every fact in one place: the hooks a System and a Controller declare, with defaults."""
import numpy as np
import pytest

import controllers
from controllers.base import Controller
from morphval.sim.simulate import simulate
from morphval.studies import study as ST
from morphval.systems import lookup


class _Coast(Controller):
    """A law without gains or denominators: zero input, elementwise (0 q, an array for a
    batch). It is a user's law as the README shows one, written with no hook of its own."""

    def __init__(self, form):
        self.form = form

    def inputs(self, t, q, qd):
        return (0.0 * q[0],)


@pytest.fixture
def coast(monkeypatch):
    """``coast`` registered for the rotary pendulum (every form) for one test."""
    monkeypatch.setitem(controllers._REGISTRY, ("rotary_pendulum", "coast"),
                        lambda system, form, gains=None, **options: _Coast(form))
    return "coast"


def test_a_controller_declares_gains_and_denominators_with_defaults():
    law = _Coast("full")
    assert law.gains is None and law.denominators((0.1, 0.2), (0.0, 0.0)) == {}
    assert not law.has_denominators()
    assert controllers.make(None, lookup("pendubot")(), "full").has_denominators()


def test_a_law_without_gains_runs_in_a_study_as_in_simulate(coast):
    base = lookup("rotary_pendulum")()
    run = simulate(base, controller=controllers.make(coast, base, "full"), q0=(0.0, 0.1),
                   duration=1.0)
    assert run.status == "ok" and "singular_law" not in run.monitors
    q0, qd0 = ST.default_state("rotary_pendulum")
    spec = ST.StudySpec("rotary_pendulum", "fixed", (10.0,), q0, qd0, closed_horizon=5.0,
                        controller=coast)
    point = ST.run_point(spec, 10.0)
    # the pendulum falls from 0.1 rad under no input: a run that ended ok, not stabilized
    assert point["closed_loop_status"] == "ok" and point["stabilized"] is False
    assert point["closed_loop_error"] is not None


# ---- "stabilized" judged in one place ------------------------------------------------
def _judged_both_ways(system, law, q0, qd0, duration, goal):
    """(the batch's verdicts through ``verdict.settled``, each recorded run's through
    ``verdict.stabilized``) on the same runs."""
    from morphval.sim import batch
    from morphval.studies import verdict as V

    run = batch.closed_loop(system, law, q0, qd0, duration, goal=goal, tail=V.SETTLE_WINDOW)
    failed = run.status != "ok"
    batched = V.settled(run.t, run.goal_error, diverged=failed)
    single = [V.stabilized(run.t, run.q[:, i], goal, diverged=failed[i])
              for i in range(len(q0))]
    return batched.tolist(), single


def test_the_batch_and_a_single_run_are_judged_alike_at_the_bands_edge():
    """Carts coasting at 1 m/s (no law, pole upright: x(t) = x0 - t exactly) over 8 steps
    of 1 ms: the window is the last fifth of the time, t >= 6.4 ms, so samples 7 and 8.
    A cart that is 0.5 mm outside the band at sample 6 and inside from 7 on is
    stabilized; one that is outside at sample 7 is not; one resting exactly on the band's
    edge (error = SETTLE_BAND) is inside it. (The batch's copy of the band counted
    steps - round(0.2 steps) = 6 samples on: sample 6 too, and judged the first cart
    unsettled.)"""
    from morphval.studies.verdict import SETTLE_BAND

    system = lookup("cart_pole")()
    x0 = [SETTLE_BAND + 6.5e-3, SETTLE_BAND + 7.5e-3, SETTLE_BAND, SETTLE_BAND + 1e-9]
    v0 = [-1.0, -1.0, 0.0, 0.0]
    q0 = np.column_stack([x0, np.zeros(4)])
    qd0 = np.column_stack([v0, np.zeros(4)])
    batched, single = _judged_both_ways(system, None, q0, qd0, 0.008, np.zeros(2))
    assert batched == single == [True, False, True, False]


def test_the_batch_and_a_single_run_agree_under_a_law(rng):
    """The cart-pole's LQR from 12 random starts up to 1.2 rad, over 3 s: some settle,
    some do not (within the band or not, diverged or not)."""
    system = lookup("cart_pole")()
    q0 = np.column_stack([rng.uniform(-1, 1, 12), rng.uniform(-1.2, 1.2, 12)])
    law = controllers.make("lqr", system, "full")
    batched, single = _judged_both_ways(system, law, q0, np.zeros_like(q0), 3.0, np.zeros(2))
    assert batched == single
    assert 0 < sum(single) < len(single)   # both verdicts occur
