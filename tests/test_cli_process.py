"""The command line as a process among others: a reader that closes the pipe, a Ctrl-C,
a user's system file on every command that takes a system.

Each test of a process's behaviour (a pipe, a signal, an option refused as a shell
sees it) runs ``morphval`` in a fresh process, as a shell would. A Ctrl-C is sent as a
terminal sends it, to the whole process group (ffmpeg and the study's workers get it
too). A command's result with a user's file is the same in this process
(``in_process``: ``cli.main``, the registry restored after the test).
"""
import contextlib
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from morphval.cli import main

ROOT = pathlib.Path(__file__).parents[1]
CRANE = str(ROOT / "examples" / "boom_crane.py")
#: prints a line once the command line is imported and main is about to run (main then
#: imports what the command needs: a Ctrl-C during those imports is an interrupt too)
CODE = ("import sys; from morphval.cli import main; print('ready', file=sys.stderr, "
        "flush=True); sys.exit(main(sys.argv[1:]))")
#: as CODE, and prints a line at MuJoCo's first step (a Ctrl-C sent then lands mid-run,
#: however fast the run)
STEPPING = """
import sys, mujoco
from morphval.cli import main
step = mujoco.mj_step
def first(*args):
    mujoco.mj_step = step
    print('stepping', file=sys.stderr, flush=True)
    return step(*args)
mujoco.mj_step = first
print('ready', file=sys.stderr, flush=True)
sys.exit(main(sys.argv[1:]))
"""
ENV = {**os.environ, "MUJOCO_GL": "egl"}


def start(*args, code=CODE, **kwargs):
    return subprocess.Popen([sys.executable, "-c", code, *args], cwd=ROOT, env=ENV,
                            start_new_session=True, **kwargs)


def morphval(*args):
    r = subprocess.run([sys.executable, "-c", CODE, *args], cwd=ROOT, env=ENV,
                       capture_output=True, text=True, timeout=600)
    return r.returncode, r.stdout, r.stderr.replace("ready\n", "", 1)


@pytest.fixture
def in_process(capsys, loaded_files):
    """``morphval ARGS`` as ``cli.main`` here: (exit code, stdout, stderr)."""
    def call(*args):
        code = main(list(args))
        out, err = capsys.readouterr()
        return code, out, err
    return call


# ---- a closed pipe ------------------------------------------------------------
def test_simulate_into_a_reader_that_stops_early_exits_quietly():
    """``simulate ... --json | head -c 100``: the JSON (~3 MB) is cut after 100 bytes;
    morphval says nothing and exits 141, as a Unix tool stopped by SIGPIPE."""
    p = start("simulate", "cart_pole", "--controller", "lqr", "--ic", "theta=0.3",
              "--duration", "10", "--json", stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    head = p.stdout.read(100)
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait(timeout=300) == 141, err
    assert head.startswith(b"{") and err == "ready\n"


def test_derive_into_a_closed_pipe_exits_quietly():
    """``derive --mjcf FILE | head -0``: the reader is gone before anything is written."""
    mjcf = ROOT / "models" / "cart_pole.xml"
    p = start("derive", "--mjcf", str(mjcf), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    p.stdout.close()
    err = p.stderr.read().decode()
    assert p.wait(timeout=300) == 141, err
    assert err == "ready\n"


# ---- Ctrl-C -------------------------------------------------------------------
def interrupt(p, after: float, cue: bytes | None = None) -> str:
    """Wait for the ready line (and then the line ``cue``, if given) and ``after`` s more,
    send a Ctrl-C; stderr less those lines."""
    assert p.stderr.readline() == b"ready\n"
    if cue is not None:
        assert p.stderr.readline() == cue
    time.sleep(after)
    os.killpg(p.pid, signal.SIGINT)
    _, err = p.communicate(timeout=120)
    return err.decode()


def test_ctrl_c_during_a_simulation_is_interrupted(tmp_path):
    out = tmp_path / "run.csv"
    p = start("simulate", "cart_pole", "--controller", "lqr", "--ic", "theta=0.3",
              "--duration", "600", "--out", str(out), code=STEPPING, stderr=subprocess.PIPE)
    # sent at the first of 600,000 steps (on a fast core the run takes ~3 s, and a fixed
    # 3 s wait let one finish before the Ctrl-C)
    err = interrupt(p, 0.0, cue=b"stepping\n")
    assert p.returncode == 130 and err == "morphval: interrupted\n"
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_while_a_trajectory_is_written_leaves_no_partial_file(tmp_path):
    """60 s at MuJoCo's 1 ms step is a 6 MB CSV of 60,001 rows (~1 s to write): sent as
    soon as the file appears, the Ctrl-C lands mid-write, and the file goes with it."""
    out = tmp_path / "run.csv"
    p = start("simulate", "cart_pole", "--ic", "theta=0.1", "--duration", "60", "--out",
              str(out), stderr=subprocess.PIPE)
    assert p.stderr.readline() == b"ready\n"
    deadline = time.time() + 300
    while not out.exists() and time.time() < deadline:
        time.sleep(0.005)
    assert out.exists(), "the trajectory was never written"
    os.killpg(p.pid, signal.SIGINT)
    err = p.communicate(timeout=120)[1].decode()
    if p.returncode == 0:
        pytest.skip("the write finished before the Ctrl-C landed")
    assert p.returncode == 130 and err == "morphval: interrupted\n"
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("library", ["wraps", "swallows"])
def test_ctrl_c_that_a_library_wraps_or_swallows_is_still_an_interrupt(monkeypatch, capsys,
                                                                        library):
    """A Ctrl-C landing in a C extension's import came out of ``simulate`` as "internal
    error: ImportError: initialization failed" (exit 1), and one in an import that a
    library tries and lets fail ran the command to its end (exit 0): seen in the merged
    suite when the Ctrl-C test's fixed wait ended during MuJoCo's import on a loaded host.
    Here a command is hit by SIGINT that a library wraps in an ImportError, or wraps and
    swallows; either way the command is interrupted, exit 130."""
    import morphval.cli as cli

    def wrapped(args):
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt as exc:
            raise ImportError("initialization failed") from exc
        return 0

    def swallowed(args):
        with contextlib.suppress(ImportError):
            wrapped(args)
        return 0
    monkeypatch.setattr(cli, "cmd_errata", wrapped if library == "wraps" else swallowed)
    handler = signal.getsignal(signal.SIGINT)
    assert main(["errata"]) == 130
    assert capsys.readouterr().err == "morphval: interrupted\n"
    assert signal.getsignal(signal.SIGINT) is handler  # main put the handler back


def test_ctrl_c_during_a_study_is_interrupted(tmp_path):
    """Sent once the first of 24 points is saved (~1 s each on two workers): exit 130, one
    line, no worker's traceback, no study document, the finished points kept."""
    out = tmp_path / "study"
    values = ",".join(f"{0.2 * 1.4 ** k:.6g}" for k in range(24))
    p = start("study", "ball_arc", "--values", values, "--workers", "2", "--out", str(out),
              stderr=subprocess.PIPE)
    assert p.stderr.readline() == b"ready\n"
    deadline = time.time() + 240
    while not list(out.glob("points/*.json")) and time.time() < deadline:
        time.sleep(0.05)
    os.killpg(p.pid, signal.SIGINT)
    err = p.communicate(timeout=120)[1].decode()
    assert p.returncode == 130 and err == "morphval: interrupted\n"
    assert not (out / "ball_arc_fixed.json").exists()
    assert 1 <= len(list(out.glob("points/*.json"))) < 24


def encoding(folder) -> bool:
    """Whether ffmpeg encodes into a partial video in ``folder``: it has written the
    file's header (48 bytes), which it does once its encoder has the first frames."""
    for path in folder.glob("cp.partial-*.mp4"):
        with contextlib.suppress(FileNotFoundError):
            if path.stat().st_size > 0:
                return True
    return False


def test_ctrl_c_while_the_video_is_encoded_removes_the_partial_file(tmp_path):
    """Today's bug: ffmpeg, interrupted too, failed to close ("Invalid buffer size"), and
    that error, not the interrupt, reached the user as an internal error."""
    from morphval.output import camera

    if not camera.gl_available():
        pytest.skip("no OpenGL context on this machine")
    video = tmp_path / "cp.mp4"
    p = start("render", "cart_pole", "--ic", "theta=0.3", "--duration", "60", "-o", str(video),
              stderr=subprocess.PIPE)
    assert p.stderr.readline() == b"ready\n"
    deadline = time.time() + 240
    while not encoding(tmp_path) and time.time() < deadline:
        time.sleep(0.01)
    assert encoding(tmp_path), "the encoding never started"
    os.killpg(p.pid, signal.SIGINT)  # frames are being written: 60 s of video is 1800
    err = p.communicate(timeout=120)[1].decode()
    assert p.returncode == 130 and err == "morphval: interrupted\n"
    assert list(tmp_path.iterdir()) == []


# ---- a user's system file -----------------------------------------------------
def test_lqr_takes_a_system_file(in_process):
    """The boom crane's LQR gains tend to its gantry crane's (refused as an unknown
    option before): the gain distance falls tenfold per decade of L (order 1)."""
    code, out, err = in_process("lqr", "boom_crane", "--system-file", CRANE,
                                "--values", "20,2000", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["system"] == "boom_crane" and doc["target"] == "gantry_crane"
    near, far = (p["gain_distance"] for p in doc["points"])
    assert 50 < near / far < 200  # order 1 over two decades: 100 (measured 109)


@pytest.mark.slow  # ~30 s, and basin took the file before: a guard, not a new capability
def test_basin_takes_a_system_file(tmp_path):
    code, out, err = morphval("basin", "boom_crane", "--system-file", CRANE, "--controller",
                              "lqr", "--values", "20", "--grid", "2", "--horizon", "2",
                              "--out", str(tmp_path), "--json")
    assert code in (0, 1), err  # a 2 t/gamma horizon may settle nothing: a result
    doc = json.loads(out)
    assert doc["system"] == "boom_crane" and doc["target"] == "gantry_crane"
    assert (tmp_path / "boom_crane_held_mass_basin.json").exists()


@pytest.mark.parametrize("command", ["scenario", "errata", "report"])
def test_commands_that_take_no_system_refuse_a_system_file(command):
    """The scenarios, the errata and the report are the thesis's own (a user's file
    defines systems, not thesis claims): the option is unknown there, exit 2."""
    code, out, err = morphval(command, "--system-file", CRANE)
    assert code == 2 and out == "" and "unrecognized arguments: --system-file" in err


def test_simulate_judges_a_user_systems_law(in_process):
    """A valid run (ok) is not a law that worked: 0.5 s is a fraction of the 2 m cable's
    2.8 s swing, too short for the load to settle from 0.3 rad, so "did not stabilize",
    exit 1, with the distance to the goal in the JSON."""
    code, out, err = in_process("simulate", "boom_crane", "--system-file", CRANE,
                                "--controller", "lqr", "--ic", "q2=0.3", "--duration", "0.5",
                                "--json")
    doc = json.loads(out)
    assert code == 1 and doc["status"] == "ok" and doc["stabilized"] is False
    assert doc["goal_distance"] > 0.02 and len(doc["goal"]) == 2
    assert "boom_crane under lqr did not stabilize" in err
