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


# ---- no module lists systems; a new system has every hook by definition ------------------
#: the modules that kept tables keyed by system name (issue 17, item 5) and those that
#: read the hooks in their place
HOOKED_MODULES = ("morphval/studies/basin.py", "morphval/studies/sufficient.py",
                  "morphval/studies/lqr.py", "morphval/studies/pair.py",
                  "morphval/studies/verdict.py", "morphval/sim/batch.py",
                  "morphval/sim/monitors.py", "morphval/report.py", "morphval/bench.py",
                  "controllers/base.py", "controllers/lqr.py", "controllers/__init__.py")


@pytest.mark.parametrize("path", HOOKED_MODULES)
def test_no_module_names_a_system(path):
    """No string literal in these modules is a registered system's name."""
    import ast
    import pathlib

    from morphval.systems import SYSTEMS

    root = pathlib.Path(__file__).resolve().parents[1]
    tree = ast.parse((root / path).read_text())
    names = set(SYSTEMS)
    found = [(node.lineno, node.value) for node in ast.walk(tree)
             if isinstance(node, ast.Constant) and node.value in names]
    assert found == []


@pytest.fixture
def newcomer():
    """A System subclass of one's own (a cart on a rail that morphs to nothing), registered
    for one test."""
    from morphval import systems
    from morphval.systems.base import System

    class Newcomer(System):
        name = "newcomer_for_hooks"
        coordinates = ("x",)

    systems.register(Newcomer)
    yield Newcomer
    dict.pop(systems.SYSTEMS, Newcomer.name)


def test_a_newly_registered_system_gets_every_hooks_default(newcomer):
    from morphval import bench, report
    from morphval.studies import basin, sufficient
    from morphval.systems import BasinSettings

    assert newcomer.basin == BasinSettings()
    assert basin.defaults(newcomer.name).horizon == newcomer.closed_loop_horizon
    assert newcomer.stabilizable and not newcomer.thesis and not newcomer.rolls
    assert "lqr" in controllers.available(newcomer.name)          # stabilizable by default
    assert newcomer.name not in bench.startup_systems()
    assert newcomer.name not in report.lqr_systems()
    assert newcomer.name not in sufficient.systems()


def test_the_hooks_give_the_sets_the_tables_listed():
    """What the tables held, now read from the declarations (the systems' and the laws')."""
    from morphval import report
    from morphval.studies import sufficient

    assert report.lqr_systems() == ["ball_arc", "rotary_pendulum", "pendubot", "two_link"]
    assert sufficient.systems() == ["rotary_pendulum", "pendubot"]
    assert "lqr" not in controllers.available("acrobot")
    assert "lqr" not in controllers.available("acrobot_target")
    assert "lqr" in controllers.available("three_link")
    assert lookup("rotary_pendulum").basin.timestep == 0.03


# ---- the report's JSON through the one writer ----------------------------------------------
def _strict(path):
    """The JSON at ``path``, refusing NaN and infinities as Python's default reader does not."""
    import json

    def refuse(constant):
        raise ValueError(f"{path.name}: bare {constant} is not JSON")
    return json.loads(path.read_text(), parse_constant=refuse)


def test_a_nan_in_a_report_document_is_written_as_null(tmp_path, monkeypatch):
    """A section whose document holds a non-finite number (here the sufficient conditions',
    faked) writes it as null, as every command's JSON does, never as a bare NaN."""
    from morphval import report
    from morphval.studies import sufficient

    doc = {"family": "fixed", "points": [{"value": 1.0, "spectral_abscissa": float("nan")}],
           "limit": float("inf")}
    monkeypatch.setattr(sufficient, "systems", lambda: ["rotary_pendulum"], raising=False)
    monkeypatch.setattr(sufficient, "conditions", lambda name, family=None: doc)
    monkeypatch.setattr(sufficient, "plot", lambda doc, path: None)
    monkeypatch.setattr(sufficient, "table", lambda doc: "table")
    report.sufficient_markdown(str(tmp_path))
    written = _strict(tmp_path / "sufficient_rotary_pendulum_fixed.json")
    assert written["points"][0]["spectral_abscissa"] is None and written["limit"] is None


def test_the_report_writes_no_json_but_through_the_writer():
    import inspect

    from morphval import report

    source = inspect.getsource(report)
    assert "json.dump" not in source and source.count("write_json_atomic(") == 1
