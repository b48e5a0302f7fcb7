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
