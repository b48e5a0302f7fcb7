"""Sections 3.1.2 and 3.2.2: the literature's models drift from a real rolling ball."""
import pytest

from morphval.checks.literature import drift_table


@pytest.fixture(scope="module")
def table():
    return {(r["system"], r["model"]): max(r["max_error"]) for r in drift_table(1.0)}


def test_thesis_models_follow_mujoco(table):
    assert table[("ball_beam", "thesis")] < 1e-4
    assert table[("ball_arc", "thesis")] < 1e-3


@pytest.mark.parametrize("system,model", [("ball_beam", "[12] point mass"),
                                          ("ball_beam", "[13] eq 3.1.33"),
                                          ("ball_beam", "[4] angle r/R_o"),
                                          ("ball_arc", "[26] point mass")])
def test_literature_models_drift_far_more_than_the_thesis(table, system, model):
    """The thesis's claim: each is wrong for a real ball (measured 100x to 10^4x the thesis)."""
    assert table[(system, model)] > 50 * table[(system, "thesis")]
