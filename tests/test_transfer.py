"""``morphval transfer``: a target's law carried to the original, and the corrected law.

The closed loops are short (a horizon of 20-25 t/gamma, where the default is 10 of the
target's slowest time constants, 60-1069 t/gamma): the distance to the target's closed
loop is largest in the first few time constants, so the orders are those of the full
runs, and the cost stays a few seconds per document.
"""
import contextlib
import io
import json

import numpy as np
import pytest

import controllers
import morphval.mechanism  # noqa: F401 - the described systems
from morphval.checks import morph
from morphval.cli import main
from morphval.studies import corrected as C
from morphval.studies import transfer as T
from morphval.studies.study import ORDER_TOLERANCE
from morphval.systems import lookup

ROOT = __import__("pathlib").Path(__file__).resolve().parent.parent


def run_cli(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def rotary(tmp_path_factory):
    """The cart-pole's LQR on the rotary pendulum at R = 10, 100, 1000 m, through the CLI."""
    out = tmp_path_factory.mktemp("transfer")
    code, text, err = run_cli(["transfer", "rotary_pendulum", "--controller", "lqr",
                               "--values", "10,100,1000", "--horizon", "25", "--out", str(out),
                               "--json", "--quiet"])
    return code, json.loads(text), out


def test_the_fitted_order_is_the_morphs(rotary):
    """The rotary pendulum morphs with order 2; the carried law's closed-loop distance
    falls with it (measured 2.000; the study's order tolerance, 0.15, applies: the
    distance is a trajectory error over a fixed horizon as the study's are)."""
    code, doc, _ = rotary
    assert code == 0
    assert doc["expected_order"] == 2
    assert abs(doc["fitted_order"] - 2) <= ORDER_TOLERANCE
    assert all(p["stabilized"] for p in doc["points"])
    assert doc["large_enough"]["value"] == 10.0 and doc["large_enough"]["bound"] == "at_most_first"


def test_si_units_follow_the_scaling(rotary):
    """The settling time is the target's (the same dimensionless run, the same gamma: R
    leaves gamma = sqrt(l/g) alone) and the peak arm torque grows like R (tau = F R): the
    dimensionless inputs are the target's at every R."""
    _, doc, _ = rotary
    settle = [p["settling_time"] for p in doc["points"]]
    assert np.allclose(settle, doc["target_run"]["settling_time"], rtol=1e-3)
    peak = np.array([p["peak_input"][0] for p in doc["points"]])
    values = np.array([p["value"] for p in doc["points"]])
    assert np.allclose(peak / values, peak[0] / values[0], rtol=1e-3)
    assert doc["input_units"] == ["N m"]


def test_the_json_keys_are_the_contract(rotary):
    """DESIGN's keys (docs/contracts.md section 4.3), with the files written."""
    _, doc, out = rotary
    assert {"system", "target", "controller", "points", "fitted_order", "large_enough",
            "corrected"} <= set(doc)
    for p in doc["points"]:
        assert {"value", "stabilized", "distance", "settling_time", "peak_input"} <= set(p)
    assert set(doc["large_enough"]) >= {"tolerance", "value"}
    assert doc["corrected"] is None
    assert (doc["system"], doc["target"], doc["controller"]) == ("rotary_pendulum",
                                                                 "cart_pole", "lqr")
    stem = out / "transfer_rotary_pendulum_fixed"
    assert json.loads(stem.with_suffix(".json").read_text())["points"] == doc["points"]
    assert stem.with_suffix(".png").stat().st_size > 0
    assert "fitted order 2.000" in stem.with_suffix(".txt").read_text()


def test_nothing_stabilized_is_no_size_large_enough():
    """A law of zero input (a callable, the Python API's way for any law or a dm_env
    policy) stabilizes nothing: large_enough is null and says why; two values have no
    order, and say why too."""
    def idle(t, q, qd):
        return np.zeros(1)

    doc = T.transfer("rotary_pendulum", controller=idle, values=[10.0, 100.0], horizon=5.0)
    assert not any(p["stabilized"] for p in doc["points"])
    assert doc["large_enough"] is None
    assert "stabilizes the original at no value" in doc["large_enough_reason"]
    assert doc["fitted_order"] is None and "3" in doc["order_reason"]
    assert doc["controller"] == "idle"


def test_a_dm_env_policy_is_a_law():
    """``from_policy`` hands a policy envs.load's observation and takes its action."""
    seen = []

    def policy(observation):
        seen.append(observation)
        return -observation["position"][:1]

    law = T.from_policy(policy)
    assert np.allclose(law(0.0, [0.5, 0.1], [0.0, 0.2]), [-0.5])
    assert list(seen[0]) == ["position", "velocity"] and np.allclose(seen[0]["velocity"],
                                                                   [0.0, 0.2])


@pytest.mark.parametrize("argv, message", [
    (["transfer", "rotary_pendulum", "--controller", "nope"], "controller"),
    (["transfer", "cart_pole"], "must be a system that morphs"),
    (["transfer", "acrobot"], "has no control law to carry"),
    (["transfer", "pendubot", "--values", "10,abc"], "--values"),
    (["transfer", "pendubot", "--controller", "ida_pbc"], "a law of the target cart_pole"),
])
def test_bad_input_is_one_line_and_exit_2(argv, message, tmp_path):
    code, out, err = run_cli(argv + ["--out", str(tmp_path)])
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and message in err


# ---- the corrected law ------------------------------------------------------------
def vector_field_errors(name: str, family=None, exponents=(1, 2, 3, 4)):
    """(values, the carried law's, the corrected law's) max |q''(P) - q''_t| at a seeded
    state, in the target's dimensionless coordinates, P = 10^k reference lengths."""
    base = lookup(name)()
    family = base.family(family)
    law_t = controllers.make("lqr", base.target_system(family), "dimensionless")
    target = base.equations("morphed", family=family)
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-0.5, 0.5, (2, len(base.coordinates)))
    D = np.array(base.target_signs, float)
    u_t = law_t(0.0, D * q, D * qd)
    goal = target.accelerations(D * q, D * qd, u_t)
    values, plain, fixed = [], [], []
    for k in exponents:
        original = base.grow(10.0 ** k * base.reference(), family)
        equations = original.equations("dimensionless")
        law = C.CorrectedLaw(base, family, original, law_t)
        values.append(10.0 ** k)
        plain.append(np.max(np.abs(D * equations.accelerations(q, qd, u_t) - goal)))
        fixed.append(np.max(np.abs(D * equations.accelerations(q, qd, law(0.0, q, qd)) - goal)))
    return values, plain, fixed


def test_the_correction_is_exact_to_first_order_where_fully_actuated():
    """two_link -> cart_pole_fa: the carried law's closed-loop vector field is O(epsilon)
    from the target's, the corrected one O(epsilon^2) (measured 1.019 and 2.022 over
    10-10^4 reference lengths; 0.1 is the vector-field check's tolerance, checks.morph),
    and the projection leaves nothing (W = M0^-1 B0 is invertible)."""
    values, plain, fixed = vector_field_errors("two_link")
    assert abs(morph.fit_order(values, plain).order - 1) <= 0.1
    assert abs(morph.fit_order(values, fixed).order - 2) <= 0.1


def test_the_underactuated_correction_leaves_the_unactuated_part():
    """pendubot -> cart_pole: the force reaches the cart's row only, so the pendulum's
    first-order difference remains and the order stays 1 (measured 1.15 over 10-10^4:
    the next-order part is still visible at 10), while the error falls (measured 4-10
    times: the cart's share of f1 is gone)."""
    values, plain, fixed = vector_field_errors("pendubot")
    assert abs(morph.fit_order(values, fixed).order - 1) <= 0.25
    assert all(f < p / 2 for f, p in zip(fixed, plain))


def test_the_rotary_pendulum_has_nothing_to_correct():
    """Its morph starts at epsilon^2: the first-order parts are zero, the corrected law
    is the carried one (bit for bit) and the diagnosis says so."""
    base = lookup("rotary_pendulum")()
    family = base.family(None)
    law_t = controllers.make("lqr", base.target_system(family), "dimensionless")
    law = C.CorrectedLaw(base, family, base.grow(100.0, family), law_t)
    q, qd = np.array([0.3, 0.1]), np.array([0.2, -0.1])
    assert np.array_equal(law(0.0, q, qd), law_t(0.0, q, qd))
    d = C.diagnose(law, [q], [qd], [law_t(0.0, q, qd)])
    assert d["remaining"] is None and "no first-order difference" in d["remaining_reason"]
    assert d["failure"] is None


@pytest.mark.slow
def test_the_corrected_closed_loop_agrees_to_second_order():
    """The MuJoCo closed loops of two_link -> cart_pole_fa at L1 = 10, 31.6, 100 m: the
    carried LQR's distance falls with order 1 (measured 1.055), the corrected law's with
    ~2 (measured 1.851: the first value carries the epsilon^3 term; 1.7 is the lower
    bound, 0.15 below it, the study's tolerance), and large enough drops from none of
    these values to the first."""
    doc = T.transfer("two_link", controller="lqr", values=[10.0, 31.6, 100.0], corrected=True,
                     horizon=20.0)
    fix = doc["corrected"]
    assert abs(doc["fitted_order"] - 1) <= ORDER_TOLERANCE
    assert fix["fitted_order"] >= 1.7
    assert fix["remaining"] < 1e-12 and fix["failure"] is None
    assert doc["large_enough"] is None and fix["large_enough"]["value"] == 10.0
    assert all(c["distance"] < p["distance"] / 100 for c, p in zip(fix["points"],
                                                                    doc["points"]))


def test_the_readme_documents_the_command():
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Transfer"):]
    assert "`morphval transfer ORIGINAL" in section and "--corrected" in section
    for pair in ("rotary_pendulum", "pendubot", "two_link", "ball_arc", "three_link",
                 "rotary_double_pendulum"):
        assert pair in section


@pytest.mark.slow
def test_a_transfer_on_a_local_cluster_is_the_transfer_without_one():
    """``scheduler="local"``: the points run as Dask tasks, the numbers bit for bit."""
    pytest.importorskip("distributed")
    kw = dict(controller="lqr", values=[10.0, 100.0], horizon=5.0)
    here = T.transfer("rotary_pendulum", **kw)
    there = T.transfer("rotary_pendulum", scheduler="local", **kw)
    assert json.dumps(there["points"]) == json.dumps(here["points"])
