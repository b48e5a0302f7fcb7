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
            f"out={out!r}, workers=1)")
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
    resumed = ST.study("rotary_pendulum", values=values, out=out, workers=1, progress=messages.append)
    assert sum("skipped" in m for m in messages) == len(done)
    assert all(os.path.getmtime(os.path.join(points, f)) == t for f, t in stamps.items())
    fresh = ST.study("rotary_pendulum", values=values, out=str(tmp_path / "fresh"), workers=1)
    assert resumed["points"] == fresh["points"]
    with open(os.path.join(out, "rotary_pendulum_fixed.json")) as f:
        assert json.load(f)["points"] == fresh["points"]
