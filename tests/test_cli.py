"""The command line: JSON contract keys, exit codes 0/1/2, one-line errors."""
import json
import re
import subprocess
import sys

import mujoco
import pytest

from morphval.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_crosscheck_json_contract(capsys):
    code, out, _ = run(capsys, "crosscheck", "cart_pole", "rotary_pendulum", "--states", "5", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["passed"] is True
    for s in doc["systems"]:
        assert {"name", "variant", "states", "mass_matrix_rel_err", "bias_rel_err", "passed"} <= set(s)
    assert doc["morphs"] and all({"original", "target", "parameter", "family", "order",
                                  "expected_order", "passed"} <= set(m) for m in doc["morphs"])


def test_errata_json_contract(capsys):
    code, out, _ = run(capsys, "errata", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["errata"]
    for e in doc["errata"]:
        assert {"equation", "printed", "correct", "kind"} <= set(e)
        assert e["kind"] in {"typo", "sign", "error", "truncation"}


def test_model_writes_a_loadable_file(capsys, tmp_path):
    path = tmp_path / "arc.xml"
    code, _, _ = run(capsys, "model", "ball_arc", "--set", "R=25", "--set", "H=0.02", "-o", str(path))
    assert code == 0
    model = mujoco.MjModel.from_xml_path(str(path))
    assert model.joint(0).name == "theta" and model.body("ball").pos[2] == pytest.approx(-(25 - 0.02))


@pytest.mark.parametrize("argv,message", [
    (["model", "ball_cube"], "unknown system 'ball_cube'"),
    (["model", "pendubot", "--set", "L3=1"], "parameter L3: unknown"),
    (["model", "ball_arc", "--set", "R=-2"], "parameter R: must be > 0"),
    (["model", "cart_pole", "--set", "l=inf"], "must be finite"),
    (["model", "cart_pole", "--set", "l"], "NAME=VALUE"),
    (["model", "cart_pole", "--variant", "contact"], "variant of cart_pole"),
    (["crosscheck", "nope"], "unknown system 'nope'"),
    (["simulate", "cart_pole", "--engine", "analytic", "--stages"], "MuJoCo engine"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and out == ""


def test_simulate_json_contract_has_every_parameter(capsys):
    code, out, _ = run(capsys, "simulate", "rotary_pendulum", "--set", "R=3", "--ic", "theta=0.2",
                       "--ic", "phi_dot=0.5", "--controller", "controlled_lagrangian",
                       "--duration", "0.2", "--json")
    doc = json.loads(out)
    # 0.2 s is a valid run (ok) far too short for the law to settle: exit 1, said as such
    assert code == 1 and doc["status"] == "ok" and doc["diverged_at"] is None
    assert doc["stabilized"] is False and doc["goal"] == [0.0, 0.0] and doc["goal_distance"] > 0
    assert {"system", "form", "engine", "variant", "controller", "params", "t", "q", "qd", "u",
            "status", "diverged_at", "cause", "stabilized", "goal", "goal_distance"} <= set(doc)
    assert doc["params"] == {"m_a": 0.44, "m_p": 0.14, "R": 3.0, "l": 0.215, "g": 9.81}
    assert doc["q"][0] == [0.0, 0.2] and doc["qd"][0] == [0.5, 0.0]
    assert doc["settings"]["law_at"] == "steps"


def test_simulate_at_the_rk4_stages_says_so_and_is_not_the_held_run(capsys):
    argv = ("simulate", "cart_pole", "--ic", "theta=0.3", "--controller",
            "controlled_lagrangian", "--duration", "0.5", "--json")
    _, held, _ = run(capsys, *argv)
    code, out, _ = run(capsys, *argv, "--stages")
    doc, held = json.loads(out), json.loads(held)
    assert code == 1 and not doc["stabilized"]  # 0.5 s: ok, but not yet settled
    assert doc["status"] == "ok" and doc["settings"]["law_at"] == "stages"
    assert doc["q"][-1] != held["q"][-1]


def test_scenario_json_contract(capsys):
    code, out, _ = run(capsys, "scenario", "two_link_full", "--json")
    (s,) = json.loads(out)["scenarios"]
    assert code == 0
    assert {"name", "system", "form", "controller", "thesis_claim", "stabilized",
            "agrees_with_thesis", "settling_time", "final_error", "peak_input", "note"} <= set(s)


def test_study_json_contract(capsys, tmp_path):
    code, out, _ = run(capsys, "study", "ball_arc", "--values", "0.2,2,20,200", "--out",
                       str(tmp_path), "--json")
    doc = json.loads(out)
    assert code == 0
    assert {"original", "target", "parameter", "family", "points", "fitted_order",
            "expected_order", "large_enough"} <= set(doc)
    assert {"value", "open_loop_error", "closed_loop_error", "stabilized"} <= set(doc["points"][0])
    assert {"tolerance", "value"} <= set(doc["large_enough"])
    assert (tmp_path / "ball_arc_fixed.png").exists()


def test_render_writes_an_mp4(capsys, tmp_path):
    from morphval.output import camera

    if not camera.gl_available():
        pytest.skip("no GL context here")
    import imageio.v3 as iio

    path = tmp_path / "cp.mp4"
    code, _, err = run(capsys, "render", "cart_pole", "--ic", "theta=0.3", "--duration", "0.5",
                       "-o", str(path))
    assert code == 0, err
    frames = iio.imread(str(path))
    assert frames.shape[0] == 16 and frames.shape[1:] == (360, 480, 3)


def test_simulate_json_names_the_law_that_ran(capsys):
    code, out, _ = run(capsys, "simulate", "rotary_pendulum", "--controller",
                       "controlled_lagrangian_predictor", "--ic", "theta=0.2",
                       "--duration", "0.05", "--json")
    assert json.loads(out)["controller"] == "controlled_lagrangian_predictor"


def test_crosscheck_of_the_thesis_systems_loads_no_symbolic_or_drawing_library():
    """Startup: the thesis's systems need neither sympy (their equations are written
    out), pint, matplotlib nor a renderer; a described system would load sympy."""
    code = ("import sys; from morphval.cli import main; "
            "assert main(['crosscheck', 'ball_arc', 'pendubot', '--states', '2']) == 0; "
            "loaded = [m for m in ('sympy', 'pint', 'matplotlib', 'imageio') if m in sys.modules]; "
            "assert not loaded, loaded")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]


#: in one fresh process, in this order (imports only accumulate): the arguments, and the
#: top-level modules that must not be loaded after main ran on them (the package's
#: layers, numpy, and beyond: the ones each command pays for only when it runs)
FAST = ((["--version"], ("numpy", "morphval.errors", "morphval.systems")),
        (["--help"], ("numpy", "morphval.errors", "morphval.systems")),
        (["simulate", "cart_pole", "--form", "nope"], ("numpy", "morphval.errors")),
        (["simulate", "cart_pole", "--every", "0"],
         ("mujoco", "sympy", "pint", "scipy", "tqdm", "matplotlib")))


def test_version_help_and_bad_input_load_nothing_they_do_not_need():
    """Start-up: argparse alone answers ``--version``, ``--help`` and a usage error (the
    package's layers load when a command runs); a command's bad input is said before
    MuJoCo, sympy or scipy load (before: everything, 1 CPU s, loaded to parse)."""
    code = ("import json, sys\nfrom morphval.cli import main\nseen = []\n"
            f"for argv, absent in {FAST!r}:\n"
            "    code = main(argv)\n"
            "    seen.append([code, [m for m in absent if m in sys.modules]])\n"
            "print(json.dumps(seen))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    seen = json.loads(done.stdout.splitlines()[-1])
    assert seen == [[0, []], [0, []], [2, []], [2, []]], seen


def test_crosscheck_of_a_system_that_does_not_morph_checks_no_morph(capsys):
    code, out, _ = run(capsys, "crosscheck", "cart_pole", "--states", "5", "--json")
    assert code == 0 and json.loads(out)["morphs"] == []


def test_unknown_system_suggests_the_closest(capsys):
    code, _, err = run(capsys, "simulate", "cartpole")
    assert code == 2 and "did you mean 'cart_pole'" in err and "Traceback" not in err


def test_version_is_the_package_metadata(capsys):
    from importlib import metadata

    code, out, _ = run(capsys, "--version")
    assert code == 0 and out == f"morphval {metadata.version('morphval')}\n"


def test_simulate_names_each_coordinate_with_its_unit(capsys):
    """The final state is named, not a bare list: full form in m, rad, m/s, rad/s; a
    dimensionless form's lengths are pure numbers, its kept angles rad."""
    number = r"-?[0-9.]+(e[-+][0-9]+)?"
    code, out, err = run(capsys, "simulate", "cart_pole", "--ic", "theta=0.1", "--duration", "0.1")
    assert code == 0, err
    assert re.search(rf"t = 0.1 s: x = {number} m, theta = {number} rad; x' = {number} m/s, "
                     rf"theta' = {number} rad/s", out), out
    code, out, _ = run(capsys, "simulate", "pendubot", "--form", "dimensionless",
                       "--ic", "q2=0.1", "--duration", "0.1")
    assert re.search(rf"rho = {number}, q2 = {number} rad; rho' = {number}, "
                     rf"q2' = {number} rad \(rates per unit t/gamma\)", out), out
    assert "[" not in out  # no bare float list


def test_simulate_without_a_law_judges_nothing(capsys):
    code, out, _ = run(capsys, "simulate", "cart_pole", "--duration", "0.1", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["stabilized"] is None and doc["goal_distance"] is None


def test_simulate_says_whether_the_law_stabilized(capsys):
    """The cart-pole's LQR from 0.3 rad settles (the verdict of studies.verdict: within
    its band over the last fifth): exit 0, and the text says so."""
    from morphval.studies import verdict

    argv = ("simulate", "cart_pole", "--controller", "lqr", "--ic", "theta=0.3",
            "--duration", "10")
    code, out, _ = run(capsys, *argv, "--json")
    doc = json.loads(out)
    assert code == 0 and doc["stabilized"] is True
    assert doc["goal_distance"] < verdict.SETTLE_BAND
    assert doc["goal_distance"] == pytest.approx(max(abs(x) for x in doc["q"][-1]), rel=1e-12)
    code, out, _ = run(capsys, *argv)
    assert code == 0 and "lqr stabilized it" in out and "from the goal (x = 0 m, theta = 0 rad)" in out


def test_a_broken_pipe_that_is_not_stdout_is_a_bug(capsys, monkeypatch):
    """Only stdout's reader going away is normal use; any other broken pipe (a worker's)
    is an internal error, exit 1, never a silent success."""
    from morphval import cli

    def broken(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(cli, "cmd_errata", broken)
    code, _, err = run(capsys, "errata")
    assert code == 1 and "internal error" in err and "BrokenPipeError" in err
