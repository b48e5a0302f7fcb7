"""The thesis's simulations in MuJoCo: each verdict against the thesis's claim."""
import numpy as np
import pytest

from morphval.studies import scenarios as SC
from morphval.studies.verdict import SETTLE_BAND

SCENARIOS = SC.all_scenarios()


@pytest.fixture(scope="module")
def runs():
    """name -> (verdict, trajectory) of each MuJoCo run, run once in this module: the
    agreement tests judge the very runs the verdict test ran (a run is deterministic)."""
    done = {}

    def run(name):
        if name not in done:
            done[name] = SC.run(SC.by_name()[name])
        return done[name]
    return run


@pytest.mark.parametrize("scenario", SCENARIOS, ids=[s.name for s in SCENARIOS])
def test_verdict_matches_the_thesis_or_the_explained_finding(scenario, runs):
    verdict, traj = runs(scenario.name)
    assert verdict["agrees_with_thesis"] != bool(scenario.disagreement), verdict
    assert verdict["passed"]
    assert verdict["peak_input"] > 0 and np.isfinite(verdict["final_error"])
    if verdict["stabilized"]:
        assert verdict["final_error"] <= SETTLE_BAND and verdict["settling_time"] is not None


def test_forms_of_one_scenario_agree(runs):
    """Full and dimensionless cart-pole runs are one trajectory, to MuJoCo's step."""
    full, _ = runs("cart_pole_full")
    dimless, _ = runs("cart_pole_dimensionless")
    assert dimless["settling_time"] == pytest.approx(full["settling_time"], abs=0.01)
    assert dimless["peak_input"] == pytest.approx(full["peak_input"], rel=1e-6)


def test_mujoco_and_analytic_verdicts_agree(runs):
    mj, _ = runs("rotary_pendulum_full")
    ode, _ = SC.run(SC.by_name()["rotary_pendulum_full"], engine="analytic")
    assert mj["stabilized"] == ode["stabilized"]
    assert mj["settling_time"] == pytest.approx(ode["settling_time"], rel=0.05)
