"""A system in a user's own file runs through every command (``--system-file``).

The boom crane of ``examples/boom_crane.py`` (outside the package: a mechanism
described from scratch, with its target) is loaded by each command in a fresh
process, as a user would run it, so the registry of the test process stays the
package's own.
"""
import json
import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).parents[1]
EXAMPLE = str(ROOT / "examples" / "boom_crane.py")


def morphval(*args, cwd=None):
    """``morphval ARGS --system-file examples/boom_crane.py`` in a fresh process."""
    code = "import sys; from morphval.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *args, "--system-file", EXAMPLE],
                          capture_output=True, text=True, cwd=cwd or ROOT, timeout=300,
                          env={**os.environ, "MUJOCO_GL": "egl"})


def test_model_writes_the_user_system_mjcf(tmp_path):
    out = tmp_path / "boom_crane.xml"
    r = morphval("model", "boom_crane", "--set", "L=30", "-o", str(out))
    assert r.returncode == 0, r.stderr
    xml = out.read_text()
    assert 'name="q2"' in xml and 'name="u"' in xml and 'fromto="0 0 0 30 0 0"' in xml


def test_derive_finds_the_gantry_crane():
    """The limit the file states is the one derived: order 1, a trolley of a third of
    the boom's mass (lim (I + m_b (L/2)^2)/L^2 = m_b/3), all three conditions hold."""
    r = morphval("derive", "boom_crane", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["order"] == 1 and doc["target"]["name"] == "gantry_crane"
    assert [c["mass"] for c in doc["cart_masses"]] == ["m_b/3"]
    assert all(c["holds"] for c in doc["sufficient_conditions"].values())
    assert {g["expression"] for g in doc["pi_groups"]} == {"m_b/m_l", "L/l"}


def test_derive_reports_a_boom_that_does_not_morph():
    """A boom whose mass grows with L leaves a trolley of growing mass: M does not morph,
    which is a result (exit 1), said in one line."""
    r = morphval("derive", "boom_crane", "--grow", "L", "--rule", "m_b=m_b*L/l", "--json")
    assert r.returncode == 1, r.stderr
    doc = json.loads(r.stdout)
    assert doc["morphs"] is False and doc["order"] is None
    assert not doc["sufficient_conditions"]["mass_matrix"]["holds"]
    assert "grows like" in doc["sufficient_conditions"]["mass_matrix"]["reason"]


def test_crosscheck_passes_with_the_morph_order():
    r = morphval("crosscheck", "boom_crane", "--states", "20", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["passed"] and [s["name"] for s in doc["systems"]] == ["boom_crane"]
    assert {(m["family"], m["engine"]) for m in doc["morphs"]} == {
        ("held_mass", e) for e in ("analytic", "mujoco")}
    assert all(m["target"] == "gantry_crane" and abs(m["order"] - 1) <= 0.1
               for m in doc["morphs"])


def test_simulate_the_morphed_form_is_the_target():
    r = morphval("simulate", "boom_crane", "--form", "morphed", "--ic", "q2=0.1",
                 "--duration", "0.5", "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["system"] == "boom_crane" and doc["settings"]["model"] == "gantry_crane"
    assert doc["coordinates"] == ["rho", "q2"] and doc["status"] == "ok"
    assert doc["q"][-1][1] < 0.1  # the hanging load swings back toward the vertical


def test_study_measures_order_one(tmp_path):
    r = morphval("study", "boom_crane", "--values", "20,200,2000", "--workers", "1",
                 "--out", str(tmp_path), "--json")
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    assert doc["target"] == "gantry_crane" and doc["order_passed"]
    assert abs(doc["fitted_order"] - 1) <= 0.15
    assert all(p["closed_loop_error"] is None for p in doc["points"])  # no law: open loop
    assert (tmp_path / "boom_crane_held_mass.png").exists()


def test_render_side_by_side(tmp_path):
    from morphval.output import camera

    if not camera.gl_available():
        pytest.skip("no OpenGL context on this machine")
    out = tmp_path / "boom_crane.mp4"
    r = morphval("render", "boom_crane", "--side-by-side", "--set", "L=100", "--ic", "q2=0.3",
                 "--duration", "1", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 1000 and "wrote" in r.stderr


def test_a_file_without_systems_is_bad_input(tmp_path):
    empty = tmp_path / "empty.py"
    empty.write_text("x = 1\n")
    code = "import sys; from morphval.cli import main; sys.exit(main(sys.argv[1:]))"
    r = subprocess.run([sys.executable, "-c", code, "model", "boom_crane", "--system-file",
                        str(empty)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "defines no System" in r.stderr
    assert "Traceback" not in r.stderr
