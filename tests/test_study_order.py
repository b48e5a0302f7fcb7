"""Orders that cannot be trusted are not results: ``morph.fit_order`` refuses values that
span less than a decade or fewer than three distinct ones, with the reason, everywhere an
order is fitted from chosen values; a study without an order fails, and its text says the
order check's verdict, pass or fail, and the large-enough value as a sentence."""
import json

import numpy as np
import pytest

from morphval.checks import morph
from morphval.cli import main
from morphval.studies import lqr as L
from morphval.studies import study as ST


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("values,why", [
    ([1.0, 1.0000000000001], "2 distinct values (1, 1.0000000000001)"),  # the issue's case
    ([1.0, 1e4], "2 distinct values"),                         # decades apart, but two
    ([1.0, 1.0, 1.0, 100.0], "2 distinct values"),             # repeats count once
    ([1.0, 3.0, 9.99], "a factor of 9.99"),                    # three, just short of a decade
])
def test_no_order_from_values_that_cannot_carry_one(values, why):
    fit = morph.fit_order(values, [2.0 / v for v in values])
    assert fit.order is None and why in fit.reason


def test_an_order_over_a_decade_of_three_values_is_fitted():
    values = np.array([1.0, 3.0, 10.0])
    fit = morph.fit_order(values, 5.0 * values ** -2)
    assert fit.reason is None and fit.order == pytest.approx(2.0, abs=1e-12)


@pytest.mark.parametrize("bad", [0.0, float("nan"), float("inf"), -1.0])
def test_no_order_where_an_error_has_no_logarithm(bad):
    fit = morph.fit_order([1.0, 10.0, 100.0], [1.0, bad, 0.01])
    assert fit.order is None and "not positive and finite" in fit.reason


def test_the_issues_study_has_no_order_and_fails_saying_why(capsys, tmp_path):
    """``study ball_arc --values 1,1.0000000000001`` printed "fitted order 64.291", exit 0."""
    code, out, _ = run(capsys, "study", "ball_arc", "--values", "1,1.0000000000001",
                       "--open-loop-only", "--workers", "1", "--out", str(tmp_path), "--json")
    doc = json.loads(out)
    assert code == 1 and doc["fitted_order"] is None and not doc["order_passed"]
    assert "needs at least 3" in doc["order_reason"]
    code, out, _ = run(capsys, "study", "ball_arc", "--values", "1,1.0000000000001",
                       "--open-loop-only", "--workers", "1", "--out", str(tmp_path))
    assert code == 1 and "order check: FAIL: no fitted order: 2 distinct values" in out
    assert "64.291" not in out


def test_the_text_says_the_order_verdict_every_time(tmp_path):
    doc = ST.study("ball_arc", values=[2.0, 20.0, 200.0], out=str(tmp_path),
                   closed_loop=False, workers=1)
    assert doc["order_passed"] and doc["order_reason"] is None
    text = ST.table(doc)
    assert (f"order check: pass: fitted order {doc['fitted_order']:.3f}, vector field 1, "
            f"within {ST.ORDER_TOLERANCE:g}") in text
    # the same document with the order off by more than the tolerance: the check fails
    wrong = {**doc, "fitted_order": 1 + 2 * ST.ORDER_TOLERANCE, "order_passed": False}
    assert "order check: FAIL: fitted order 1.300, vector field 1, within 0.15" in ST.table(wrong)


def _doc(errors, tolerance=1e-2):
    points = [{"value": v, "open_loop_error": e} for v, e in zip([1.0, 10.0, 100.0], errors)]
    return {"parameter": "R", "parameter_unit": "m", "points": points,
            "large_enough": ST.large_enough(points, tolerance)}


@pytest.mark.parametrize("errors,sentence", [
    ([0.1, 5e-3, 5e-5], "large enough: R = 10 m keeps the open-loop error below 0.01 (it and "
                        "every larger value tested do; 1 m, the value before, does not)"),
    ([5e-3, 5e-4, 5e-5], "large enough: R \u2264 1 m keeps the open-loop error below 0.01 "
                         "(1 m, the smallest value tested, and every larger one do)"),
    ([5e-3, 5e-4, None], "no value tested is large enough for tolerance 0.01: the largest, "
                         "R = 100 m, does not keep the open-loop error below 0.01"),
])
def test_large_enough_is_a_sentence_not_a_dict(errors, sentence):
    assert ST.large_enough_sentence(_doc(errors)) == sentence
    assert "{" not in sentence


def test_a_vector_field_order_over_too_narrow_values_fails():
    r = morph.convergence("ball_arc", values=[10.0, 12.0, 14.0])
    assert r.order is None and not r.passed and "a factor of 1.4" in r.order_reason


def test_an_lqr_gain_order_over_too_narrow_values_is_null_with_its_reason():
    doc = L.lqr("ball_arc", values=[20.0, 25.0, 30.0])
    assert not doc["exact"] and doc["fitted_order"] is None
    assert "a factor of 1.5" in doc["order_reason"] and "above rounding" in doc["order_reason"]
    assert doc["order_reason"] in L.table(doc)
