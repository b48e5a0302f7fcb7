"""A system in a user's own file runs through every command (``--system-file``).

The boom crane of ``examples/boom_crane.py`` (outside the package: a mechanism
described from scratch, with its target) is loaded by each command, run as
``morphval.cli.main`` in this process (the registry restored after each test:
``loaded_files``); a process's own behaviour with the file (exit codes as a shell sees
them) is ``tests/test_cli_process.py``'s.
"""
import json
import os
import pathlib
import subprocess
import sys

import pytest

from morphval.cli import main

ROOT = pathlib.Path(__file__).parents[1]
EXAMPLE = str(ROOT / "examples" / "boom_crane.py")


@pytest.fixture
def run(capsys, loaded_files):
    """``morphval ARGS --system-file examples/boom_crane.py``: (exit code, stdout, stderr)."""
    def call(*args):
        code = main([*args, "--system-file", EXAMPLE])
        out, err = capsys.readouterr()
        return code, out, err
    return call


def morphval(*args, cwd=None):
    """``morphval ARGS --system-file examples/boom_crane.py`` in a fresh process."""
    code = "import sys; from morphval.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *args, "--system-file", EXAMPLE],
                          capture_output=True, text=True, cwd=cwd or ROOT, timeout=300,
                          env={**os.environ, "MUJOCO_GL": "egl"})


def test_model_writes_the_user_system_mjcf(run, tmp_path):
    out = tmp_path / "boom_crane.xml"
    code, _, err = run("model", "boom_crane", "--set", "L=30", "-o", str(out))
    assert code == 0, err
    xml = out.read_text()
    assert 'name="q2"' in xml and 'name="u"' in xml and 'fromto="0 0 0 30 0 0"' in xml


def test_derive_finds_the_gantry_crane(run):
    """The limit the file states is the one derived: order 1, a trolley of a third of
    the boom's mass (lim (I + m_b (L/2)^2)/L^2 = m_b/3), all three conditions hold."""
    code, out, err = run("derive", "boom_crane", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["order"] == 1 and doc["target"]["name"] == "gantry_crane"
    assert [c["mass"] for c in doc["cart_masses"]] == ["m_b/3"]
    assert all(c["holds"] for c in doc["sufficient_conditions"].values())
    assert {g["expression"] for g in doc["pi_groups"]} == {"m_b/m_l", "L/l"}


def test_derive_reports_a_boom_that_does_not_morph(run):
    """A boom whose mass grows with L leaves a trolley of growing mass: M does not morph,
    which is a result (exit 1), said in one line."""
    code, out, err = run("derive", "boom_crane", "--grow", "L", "--rule", "m_b=m_b*L/l", "--json")
    assert code == 1, err
    doc = json.loads(out)
    assert doc["morphs"] is False and doc["order"] is None
    assert not doc["sufficient_conditions"]["mass_matrix"]["holds"]
    assert "grows like" in doc["sufficient_conditions"]["mass_matrix"]["reason"]


def test_crosscheck_passes_with_the_morph_order(run):
    code, out, err = run("crosscheck", "boom_crane", "--states", "20", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["passed"] and [s["name"] for s in doc["systems"]] == ["boom_crane"]
    assert {(m["family"], m["engine"]) for m in doc["morphs"]} == {
        ("held_mass", e) for e in ("analytic", "mujoco")}
    assert all(m["target"] == "gantry_crane" and abs(m["order"] - 1) <= 0.1
               for m in doc["morphs"])


def test_simulate_the_morphed_form_is_the_target(run):
    code, out, err = run("simulate", "boom_crane", "--form", "morphed", "--ic", "q2=0.1",
                         "--duration", "0.5", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["system"] == "boom_crane" and doc["settings"]["model"] == "gantry_crane"
    assert doc["coordinates"] == ["rho", "q2"] and doc["status"] == "ok"
    assert doc["q"][-1][1] < 0.1  # the hanging load swings back toward the vertical


def test_study_measures_order_one(run, tmp_path):
    code, out, err = run("study", "boom_crane", "--values", "20,200,2000", "--workers", "1",
                         "--out", str(tmp_path), "--json")
    assert code == 0, err
    doc = json.loads(out)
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


def test_a_file_without_systems_is_bad_input(capsys, loaded_files, tmp_path):
    empty = tmp_path / "empty.py"
    empty.write_text("x = 1\n")
    code = main(["model", "boom_crane", "--system-file", str(empty)])
    err = capsys.readouterr().err
    assert code == 2 and "defines no System" in err
    assert "Traceback" not in err
