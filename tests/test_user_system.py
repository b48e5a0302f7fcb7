"""A system in a user's own file runs through every command (``--system-file``).

The acrobot of ``examples/acrobot.py`` (outside the package) with its target
is loaded by each command in a fresh process, as a user would run it, so the
registry of the test process stays the package's own.
"""
import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).parents[1]
EXAMPLE = str(ROOT / "examples" / "acrobot.py")


def morphval(*args, cwd=None):
    """``morphval ARGS --system-file examples/acrobot.py`` in a fresh process."""
    code = "import sys; from morphval.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *args, "--system-file", EXAMPLE],
                          capture_output=True, text=True, cwd=cwd or ROOT, timeout=300,
                          env={**os.environ, "MUJOCO_GL": "egl"})


def test_model_writes_the_user_system_mjcf(tmp_path):
    out = tmp_path / "acrobot.xml"
    r = morphval("model", "acrobot", "--set", "L1=3", "-o", str(out))
    assert r.returncode == 0, r.stderr
    xml = out.read_text()
    assert 'name="q2"' in xml and 'name="u"' in xml


def test_crosscheck_passes_with_the_morph_order():
    r = morphval("crosscheck", "acrobot", "--states", "20", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["passed"] and [s["name"] for s in doc["systems"]] == ["acrobot"]
    assert {(m["family"], m["engine"]) for m in doc["morphs"]} == {
        (f, e) for f in ("tip", "uniform_rod") for e in ("analytic", "mujoco")}
    assert all(m["target"] == "cart_pole_torque" and abs(m["order"] - 1) <= 0.1
               for m in doc["morphs"])


def test_simulate_the_morphed_form_is_the_target():
    r = morphval("simulate", "acrobot", "--form", "morphed", "--ic", "theta=0.1",
                 "--duration", "0.5", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["system"] == "acrobot" and doc["settings"]["model"] == "cart_pole_torque"
    assert doc["coordinates"] == ["rho", "theta"] and doc["status"] == "ok"
    assert doc["q"][-1][1] > 0.1  # unforced, the pole falls further


def test_study_measures_order_one(tmp_path):
    r = morphval("study", "acrobot", "--values", "5,50,500", "--workers", "1",
                 "--out", str(tmp_path), "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["target"] == "cart_pole_torque" and doc["order_passed"]
    assert abs(doc["fitted_order"] - 1) <= 0.15
    assert all(p["closed_loop_error"] is None for p in doc["points"])  # no law: open loop
    assert (tmp_path / "acrobot_tip.png").exists()


def test_render_side_by_side(tmp_path):
    from morphval.output import camera

    if not camera.gl_available():
        pytest.skip("no OpenGL context on this machine")
    out = tmp_path / "acrobot.mp4"
    r = morphval("render", "acrobot", "--side-by-side", "--set", "L1=50", "--ic", "theta=0.3",
                 "--duration", "1", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 1000 and "wrote" in r.stderr


def test_a_file_without_systems_is_bad_input(tmp_path):
    empty = tmp_path / "empty.py"
    empty.write_text("x = 1\n")
    code = "import sys; from morphval.cli import main; sys.exit(main(sys.argv[1:]))"
    r = subprocess.run([sys.executable, "-c", code, "model", "acrobot", "--system-file",
                        str(empty)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "defines no System" in r.stderr
    assert "Traceback" not in r.stderr
