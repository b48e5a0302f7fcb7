"""The thesis's simulations in MuJoCo: each verdict against the thesis's claim."""
import numpy as np
import pytest

from morphval.studies import scenarios as SC
from morphval.studies.verdict import SETTLE_BAND

SCENARIOS = SC.all_scenarios()


@pytest.mark.parametrize("scenario", SCENARIOS, ids=[s.name for s in SCENARIOS])
def test_verdict_matches_the_thesis_or_the_explained_finding(scenario):
    verdict, traj = SC.run(scenario)
    assert verdict["agrees_with_thesis"] != bool(scenario.disagreement), verdict
    assert verdict["passed"]
    assert verdict["peak_input"] > 0 and np.isfinite(verdict["final_error"])
    if verdict["stabilized"]:
        assert verdict["final_error"] <= SETTLE_BAND and verdict["settling_time"] is not None


def test_forms_of_one_scenario_agree():
    """Full and dimensionless cart-pole runs are one trajectory, to MuJoCo's step."""
    table = SC.by_name()
    full, _ = SC.run(table["cart_pole_full"])
    dimless, _ = SC.run(table["cart_pole_dimensionless"])
    assert dimless["settling_time"] == pytest.approx(full["settling_time"], abs=0.01)
    assert dimless["peak_input"] == pytest.approx(full["peak_input"], rel=1e-6)


def test_mujoco_and_analytic_verdicts_agree():
    scenario = SC.by_name()["rotary_pendulum_full"]
    mj, _ = SC.run(scenario, engine="mujoco")
    ode, _ = SC.run(scenario, engine="analytic")
    assert mj["stabilized"] == ode["stabilized"]
    assert mj["settling_time"] == pytest.approx(ode["settling_time"], rel=0.05)
