"""Growth studies: fitted orders, large-enough values, atomic points, kill and resume."""
import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest

from morphval.studies import study as ST
from morphval.studies.controller_morphing import desired_mass_track

from conftest import MORPH_CASES


@pytest.mark.parametrize("name,family", MORPH_CASES)
def test_open_loop_trajectories_converge_with_the_vector_field_order(name, family, tmp_path):
    doc = ST.study(name, family=family, out=str(tmp_path), closed_loop=False, workers=1,
                   values=None)
    values = [p["value"] for p in doc["points"]]
    assert values[-1] / values[0] >= 1e3
    assert abs(doc["fitted_order"] - doc["expected_order"]) <= ST.ORDER_TOLERANCE
    errors = [p["open_loop_error"] for p in doc["points"]]
    assert np.all(np.diff(errors) < 0)
    le = doc["large_enough"]
    assert le["value"] == min(p["value"] for p in doc["points"] if p["open_loop_error"] < le["tolerance"])
    assert os.path.exists(tmp_path / f"{name}_{family}.csv")


def test_rotary_controller_morphs_and_stabilizes_at_every_radius(tmp_path):
    doc = ST.study("rotary_pendulum", values=[1.0, 10.0, 100.0], out=str(tmp_path), workers=2)
    assert all(p["stabilized"] for p in doc["points"])
    cl = [p["closed_loop_error"] for p in doc["points"]]
    assert cl[1] < cl[0] / 50 and cl[2] < cl[1] / 50  # order 2: 100 per decade


def test_pendubot_desired_mass_matrix_loses_definiteness_as_L1_grows():
    track = desired_mass_track([2.0, 8.0, 9.0, 100.0, 1e4])
    pd = [r["positive_definite_upright"] for r in track["points"]]
    assert pd == [True, True, False, False, False]
    assert track["limit"]["determinant"] < 0  # eq 5.3.2: -k^2 (k1+1)^2
    assert track["points"][-1]["determinant_upright"] == pytest.approx(track["limit"]["determinant"], rel=0.01)


def test_a_diverging_point_is_recorded_and_the_study_goes_on(tmp_path):
    doc = ST.study("pendubot", values=[1.58e3, 5e3], out=str(tmp_path), workers=1)
    assert [p["status"] for p in doc["points"]] == ["diverged", "diverged"]
    assert all(p["cause"] and p["open_loop_error"] for p in doc["points"])
    assert not any(p["stabilized"] for p in doc["points"])


def test_same_settings_give_the_same_numbers(tmp_path):
    a = ST.study("two_link", values=[10.0, 100.0], out=str(tmp_path / "a"), closed_loop=False)
    b = ST.study("two_link", values=[10.0, 100.0], out=str(tmp_path / "b"), closed_loop=False)
    assert a["points"] == b["points"]


def test_killed_study_resumes_and_loses_nothing(tmp_path):
    """Kill a study after its first point is on disk; the restart computes only the rest."""
    out, values = str(tmp_path / "s"), [1.0, 3.0, 10.0, 30.0]
    code = (f"from morphval.studies import study; study.study('rotary_pendulum', values={values}, "
            f"out={out!r}, workers=1, closed_horizon=20)")
    proc = subprocess.Popen([sys.executable, "-c", code])
    points = os.path.join(out, "points")
    deadline = time.time() + 120
    while time.time() < deadline and not (os.path.isdir(points) and
                                          [f for f in os.listdir(points) if f.endswith(".json")]):
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    done = sorted(f for f in os.listdir(points) if f.endswith(".json"))
    assert 1 <= len(done) < len(values)  # killed part-way
    stamps = {f: os.path.getmtime(os.path.join(points, f)) for f in done}
    messages = []
    resumed = ST.study("rotary_pendulum", values=values, out=out, workers=1, closed_horizon=20,
                       progress=messages.append)
    assert sum("skipped" in m for m in messages) == len(done)
    assert all(os.path.getmtime(os.path.join(points, f)) == t for f, t in stamps.items())
    fresh = ST.study("rotary_pendulum", values=values, out=str(tmp_path / "fresh"), workers=1,
                     closed_horizon=20)
    assert resumed["points"] == fresh["points"]
    with open(os.path.join(out, "rotary_pendulum_fixed.json")) as f:
        assert json.load(f)["points"] == fresh["points"]


# ---- verdicts that never lie --------------------------------------------------
def test_numbers_are_those_of_before_the_per_run_status(tmp_path):
    """The robustness and status keys changed no number (these are the study's values
    from before them, on this suite's MuJoCo)."""
    doc = ST.study("rotary_pendulum", values=[1.0, 10.0], out=str(tmp_path), closed_loop=False,
                   workers=2)
    errors = [p["open_loop_error"] for p in doc["points"]]
    assert errors == [pytest.approx(0.00011078662444330423, rel=1e-12, abs=0),
                      pytest.approx(1.1099765692135222e-06, rel=1e-12, abs=0)]
    assert [list(p) for p in doc["points"]] == [list(ST.POINT_KEYS)] * 2
    assert all(p["open_loop_status"] == "ok" and p["closed_loop_status"] is None
               for p in doc["points"])


def _points(errors):
    return [{"value": float(v), "open_loop_error": e} for v, e in zip([1, 3, 10, 30, 100], errors)]


@pytest.mark.parametrize("errors,value,bound", [
    ([1e-3, 1e-4, 1e-5, 1e-6, 1e-7], 1.0, "at_most_first"),
    ([0.5, 0.1, 1e-3, 1e-4, 1e-5], 10.0, "between_values"),
    ([0.5, 1e-3, 0.2, 1e-4, 1e-5], 30.0, "between_values"),  # 3 passes, 10 fails: not 3
    ([0.5, 1e-3, 1e-4, 1e-5, None], None, "not_reached"),  # the largest diverged
    ([0.5, 1e-3, 1e-4, 1e-5, 0.2], None, "not_reached"),
    ([1e-3, None, 1e-4, 1e-5, 1e-6], 10.0, "between_values"),
])
def test_large_enough_is_the_smallest_value_past_which_every_value_passes(errors, value, bound):
    assert ST.large_enough(_points(errors), 1e-2) == {"tolerance": 1e-2, "value": value,
                                                       "bound": bound}


def test_large_enough_says_at_most_the_first_value_when_it_already_passes(tmp_path):
    doc = ST.study("ball_arc", values=[20.0, 200.0], out=str(tmp_path), closed_loop=False,
                   workers=1)
    assert doc["large_enough"] == {"tolerance": 1e-2, "value": 20.0, "bound": "at_most_first"}
    assert doc["parameter_unit"] == "m"
    assert "R \u2264 20 m" in ST.table(doc) and "R \u2264 20 m" in ST.summary_table([doc])
    doc = ST.study("ball_arc", values=[2.0, 20.0], out=str(tmp_path), closed_loop=False, workers=1)
    assert doc["large_enough"]["bound"] == "between_values" and "R = 20 m" in ST.table(doc)


@pytest.mark.parametrize("kwargs,name", [
    (dict(original="nope"), "original"),
    (dict(original="cart_pole"), "original"),
    (dict(family="nope"), "family"),
    (dict(values=[1.0]), "values"),
    (dict(values=[1.0, 1]), "values"),
    (dict(values="1,2"), "values"),
    (dict(values=[0.0, 1.0]), "values[0]"),
    (dict(values=[1.0, -2.0]), "values[1]"),
    (dict(values=[1.0, float("nan")]), "values[1]"),
    (dict(values=[1.0, float("inf")]), "values[1]"),
    (dict(values=[1.0, "2"]), "values[1]"),
    (dict(values=[True, 2.0]), "values[0]"),
    (dict(values=[1e-12, 1.0]), "values[0]"),
    (dict(tolerance=0.0), "tolerance"),
    (dict(tolerance=float("inf")), "tolerance"),
    (dict(tolerance="0.1"), "tolerance"),
    (dict(out=""), "out"),
    (dict(out="/proc/nope/study"), "out"),
    (dict(q0=[0.1]), "q0"),
    (dict(qd0=[0.0, float("nan")]), "qd0"),
    (dict(workers=0), "workers"),
    (dict(workers=(os.cpu_count() or 1) + 1), "workers"),
    (dict(workers=1.5), "workers"),
    (dict(workers=True), "workers"),
    (dict(closed_horizon=0.0), "closed_horizon"),
    (dict(closed_horizon=float("inf")), "closed_horizon"),
    (dict(closed_loop="yes"), "closed_loop"),
    (dict(progress=5), "progress"),
])
def test_every_argument_is_checked_before_any_work(kwargs, name, tmp_path):
    from morphval.errors import InputError

    out = tmp_path / "never"
    args = {"original": "rotary_pendulum", "values": [1.0, 10.0], "out": str(out), **kwargs}
    with pytest.raises(InputError) as info:
        ST.study(args.pop("original"), **args)
    assert info.value.name == name
    assert not out.exists()


def test_a_bar_counts_the_points_on_disk_and_computed(tmp_path, monkeypatch):
    bars = []

    class Bar:
        def __init__(self, total=None, desc="", unit="it", **kwargs):
            self.total, self.unit, self.n = total, unit, 0
            bars.append(self)

        def update(self, n=1):
            self.n += n

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def close(self):
            pass

    monkeypatch.setattr(ST.progress_bars, "bar", Bar)
    values = [1.0, 3.0, 10.0]
    ST.study("rotary_pendulum", values=values[:2], out=str(tmp_path), closed_loop=False, workers=1)
    ST.study("rotary_pendulum", values=values, out=str(tmp_path), closed_loop=False, workers=2)
    points = [(b.total, b.n, b.unit) for b in bars if b.unit == "point"]  # not the rollouts'
    assert points == [(2, 2, "point"), (3, 3, "point")]
