"""The morph at the level of the vector field: measured convergence orders."""
import functools

import numpy as np
import pytest

from morphval.checks import morph

from conftest import MORPH_CASES


@pytest.fixture(scope="module")
def convergence():
    """``morph.convergence`` of (name, family, engine), each computed once for the module:
    the order test and the engines' agreement read the same sweeps."""
    return functools.lru_cache(maxsize=None)(
        lambda name, family, engine: morph.convergence(name, family=family, engine=engine))


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
@pytest.mark.parametrize("name,family", MORPH_CASES)
def test_fitted_order_matches_derived_order(convergence, name, family, engine):
    r = convergence(name, family, engine)
    assert r.values[-1] / r.values[0] >= 1e3  # at least three decades
    assert np.all(np.diff(r.errors) < 0)  # the error falls at every step
    assert abs(r.order - r.expected_order) <= morph.ORDER_TOLERANCE, r


@pytest.mark.parametrize("name,family", MORPH_CASES)
def test_mujoco_and_analytic_vector_fields_agree(convergence, name, family):
    """Both engines see the same morph error (to far below the error itself)."""
    a = convergence(name, family, "analytic")
    m = convergence(name, family, "mujoco")
    np.testing.assert_allclose(m.errors, a.errors, rtol=1e-5)


def test_fit_order_recovers_a_known_power():
    values = np.logspace(1, 4, 7)
    assert morph.fit_order(values, 3.0 * values ** -1.5).order == pytest.approx(1.5, abs=1e-12)
