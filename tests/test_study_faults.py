"""Growth studies that survive anything: a SIGKILL of the study mid-sweep (no orphan
workers, a resume bitwise-equal to an uninterrupted run), a kill mid-write (a damaged
point and temporary litter), exact keys of values, two studies on one folder, and a
diverged point shown as diverged. Every subprocess and wait is bounded in time."""
import contextlib
import fcntl
import json
import os
import re
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest

from morphval.studies import study as ST

#: the tree of the package under test, for the subprocesses (not an installed copy)
ROOT = str(Path(ST.__file__).resolve().parents[2])
ORPHAN_DEADLINE = 5.0  # s: workers must die with the study within this


def env(**extra):
    path = os.pathsep.join(p for p in (ROOT, os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": path, "MORPHVAL_QUIET": "1", **extra}


def litter(out):
    """Every temporary file under ``out``, hidden ones included."""
    return sorted(os.path.join(d, f) for d, _, files in os.walk(out) for f in files
                  if f.endswith(".tmp"))


def point_files(out):
    folder = Path(out) / "points"
    return sorted(p.name for p in folder.glob("*.json")) if folder.is_dir() else []


def marked_processes(marker: str) -> list[int]:
    """Live (not zombie) processes whose environment carries ``marker``."""
    found = []
    needle = f"MORPHVAL_TEST_MARKER={marker}".encode()
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as f:
                if needle not in f.read().split(b"\0"):
                    continue
            with open(f"/proc/{entry}/stat") as f:
                state = f.read().rsplit(")", 1)[1].split()[0]
        except OSError:
            continue
        if state not in ("Z", "X"):
            found.append(int(entry))
    return found


# A study slow enough to be killed mid-sweep (about 0.3 s a point), cheap in all.
KILL_ARGS = dict(values=[1.0, 2.0, 4.0, 8.0], closed_horizon=20.0)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_sigkill_mid_sweep_leaves_no_orphans_and_resumes_bitwise(tmp_path):
    out, marker = str(tmp_path / "killed"), uuid.uuid4().hex
    code = (f"from morphval.studies import study; study.study('rotary_pendulum', out={out!r}, "
            f"workers=2, **{KILL_ARGS!r})")
    proc = subprocess.Popen([sys.executable, "-c", code], env=env(MORPHVAL_TEST_MARKER=marker),
                            cwd=ROOT)
    try:
        deadline = time.time() + 60
        while time.time() < deadline and not point_files(out) and proc.poll() is None:
            time.sleep(0.01)
        workers = [p for p in marked_processes(marker) if p != proc.pid]
        t_kill = time.time()
        proc.kill()  # SIGKILL: no handler, no cleanup in the study's process
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    done = point_files(out)
    assert 1 <= len(done) < len(KILL_ARGS["values"]), done  # killed part-way
    assert len(workers) == 2, workers  # the pool was running
    while marked_processes(marker) and time.time() - t_kill < ORPHAN_DEADLINE + 5:
        time.sleep(0.02)
    died_in = time.time() - t_kill
    left = marked_processes(marker)
    for pid in left:  # this test's own orphans: do not leave them running
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
    print(f"workers {workers} gone {died_in:.3f} s after the SIGKILL")
    assert not left and died_in <= ORPHAN_DEADLINE, f"orphans {left} after {died_in:.1f} s"

    stamps = {f: os.stat(Path(out) / "points" / f).st_mtime_ns for f in done}
    resumed = ST.study("rotary_pendulum", out=out, workers=2, **KILL_ARGS)
    assert all(os.stat(Path(out) / "points" / f).st_mtime_ns == t for f, t in stamps.items())
    fresh = ST.study("rotary_pendulum", out=str(tmp_path / "fresh"), workers=2, **KILL_ARGS)
    assert json.dumps(resumed, sort_keys=True) == json.dumps(fresh, sort_keys=True)
    with open(Path(out) / "rotary_pendulum_fixed.json") as f:
        assert json.load(f) == fresh
    assert litter(out) == []


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_without_the_kernel_signal_a_worker_still_dies_with_its_parent():
    """The fallback: a worker's thread watching its parent's pid (no PR_SET_PDEATHSIG)."""
    code = ("import os, threading, time\n"
            "from morphval.studies import pool as s\n"
            "parent = os.getpid()\n"
            "pid = os.fork()\n"
            "if pid == 0:\n"
            "    threading.Thread(target=s.watch_parent, args=(parent,), daemon=True).start()\n"
            "    time.sleep(30)\n"
            "    os._exit(3)\n"
            "print(pid, flush=True)\n"
            "os._exit(0)\n")
    run = subprocess.run([sys.executable, "-c", code], env=env(), cwd=ROOT, timeout=60,
                         capture_output=True, text=True)
    child, t0 = int(run.stdout.split()[0]), time.time()

    def alive():
        try:
            with open(f"/proc/{child}/stat") as f:
                return f.read().rsplit(")", 1)[1].split()[0] not in ("Z", "X")
        except OSError:
            return False

    while alive() and time.time() - t0 < ORPHAN_DEADLINE + 5:
        time.sleep(0.02)
    assert not alive() and time.time() - t0 <= ORPHAN_DEADLINE


def test_kill_during_a_write_warns_names_the_file_and_recomputes(tmp_path):
    out, values = str(tmp_path), [0.2, 2.0, 20.0, 200.0]
    first = ST.study("ball_arc", values=values, out=out, closed_loop=False, workers=1)
    damaged = Path(out) / "points" / point_files(out)[1]
    text = damaged.read_text()
    damaged.write_text(text[: len(text) // 2])  # a kill between write and fsync
    (Path(out) / "points" / "tmpk1ll3d.tmp").write_text(text[:10])  # a kill before the rename
    (Path(out) / "points" / ".morphval-k1ll3d.tmp").write_text(text[:10])
    (Path(out) / ".morphval-x1.tmp").write_text("{")
    with pytest.warns(ST.DamagedPointWarning, match=re.escape(str(damaged))):
        again = ST.study("ball_arc", values=values, out=out, closed_loop=False, workers=1)
    assert json.dumps(again, sort_keys=True) == json.dumps(first, sort_keys=True)
    assert damaged.read_text() == text
    assert litter(out) == []


@pytest.mark.parametrize("damage", [
    lambda d: "not json at all",
    lambda d: json.dumps({k: v for k, v in d.items() if k != "status"}),  # wrong keys
    lambda d: json.dumps({**d, "value": d["value"] * 2}),  # another value's point
    lambda d: json.dumps({**d, "open_loop_error": "0.1"}),  # wrong type
    lambda d: json.dumps([d]),
])
def test_a_damaged_point_file_is_recomputed_with_a_warning(tmp_path, damage):
    values = [1.0, 10.0]
    first = ST.study("rotary_pendulum", values=values, out=str(tmp_path), closed_loop=False,
                     workers=1)
    path = Path(tmp_path) / "points" / point_files(tmp_path)[0]
    path.write_text(damage(json.loads(path.read_text())))
    with pytest.warns(ST.DamagedPointWarning, match=re.escape(path.name)):
        again = ST.study("rotary_pendulum", values=values, out=str(tmp_path), closed_loop=False,
                         workers=1)
    assert again == first


def test_values_are_keyed_exactly(tmp_path):
    values = [1.0, 1.0000000000001]
    messages = []
    doc = ST.study("rotary_pendulum", values=values, out=str(tmp_path), closed_loop=False,
                   workers=1, progress=messages.append)
    assert len(point_files(tmp_path)) == 2
    assert [p["value"] for p in doc["points"]] == values
    assert doc["points"][0]["open_loop_error"] != doc["points"][1]["open_loop_error"]
    assert not any("skipped" in m for m in messages)
    messages.clear()
    again = ST.study("rotary_pendulum", values=values, out=str(tmp_path), closed_loop=False,
                     workers=1, progress=messages.append)
    assert sum("skipped" in m for m in messages) == 2 and again == doc


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="flock and /proc")
def test_two_studies_on_one_folder_compute_each_point_once_and_agree(tmp_path):
    out, values = str(tmp_path / "shared"), [1.0, 3.0, 10.0, 30.0]
    os.makedirs(out)
    # hold the folder's lock, so that both studies are started and waiting before either runs
    held = os.open(os.path.join(out, ".lock"), os.O_RDWR | os.O_CREAT)
    fcntl.flock(held, fcntl.LOCK_EX)
    procs, logs = [], []
    try:
        for i in range(2):
            log = tmp_path / f"log{i}.txt"
            code = (f"import json; from morphval.studies import study; "
                    f"doc = study.study('rotary_pendulum', values={values}, out={out!r}, "
                    f"closed_loop=False, workers=1, progress=print); "
                    f"open({str(tmp_path / f'doc{i}.json')!r}, 'w').write(json.dumps(doc))")
            with open(log, "w") as f:
                procs.append(subprocess.Popen([sys.executable, "-u", "-c", code], stdout=f,
                                              stderr=subprocess.STDOUT, env=env(), cwd=ROOT))
            logs.append(log)
        deadline = time.time() + 60
        while time.time() < deadline and not all("waiting" in log.read_text() for log in logs):
            assert all(p.poll() is None for p in procs), [log.read_text() for log in logs]
            time.sleep(0.05)
        assert all("waiting" in log.read_text() for log in logs)
        assert point_files(out) == []
    finally:
        os.close(held)
        for p in procs:
            try:
                p.wait(timeout=60)
            except subprocess.TimeoutExpired:
                p.kill()
    assert [p.returncode for p in procs] == [0, 0], [log.read_text() for log in logs]
    texts = [log.read_text() for log in logs]
    computed = [t.count("open-loop error") for t in texts]
    skipped = [t.count("on disk, skipped") for t in texts]
    assert sorted(computed) == [0, len(values)] and sorted(skipped) == [0, len(values)], texts
    assert len(point_files(out)) == len(values)
    docs = [json.loads((tmp_path / f"doc{i}.json").read_text()) for i in range(2)]
    assert docs[0] == docs[1]
    assert litter(out) == []


def test_a_diverged_closed_loop_is_shown_as_diverged_never_as_an_error(tmp_path):
    # the pendubot's held-gain law fails at its first step at these L1 (its "error" over
    # that one sample used to read 2e-12)
    doc = ST.study("pendubot", values=[5e3, 1e4], out=str(tmp_path), closed_horizon=1.0,
                   workers=1)
    for p in doc["points"]:
        assert p["closed_loop_error"] is None
        assert p["closed_loop_status"] == "diverged" and p["status"] == "diverged"
        assert p["stabilized"] is False
        assert 0 <= p["closed_loop_diverged_at"] < 0.01 and "BADCTRL" in p["closed_loop_cause"]
        assert p["cause"] == p["closed_loop_cause"]
        assert p["open_loop_status"] == "ok" and p["open_loop_error"] > 0
        assert p["open_loop_diverged_at"] is None and p["open_loop_cause"] is None
    text = ST.table(doc)
    assert text.count("diverged at t=0") == 2 and "e-12" not in text
    assert "2 diverged at t=0" in ST.summary_table([doc])
    csv = (tmp_path / "pendubot_tip.csv").read_text().splitlines()
    assert csv[1].split(",")[3] == "" and "diverged" in csv[1]
    ST.plot(doc, str(tmp_path / "p.png"))
    assert (tmp_path / "p.png").stat().st_size > 0
