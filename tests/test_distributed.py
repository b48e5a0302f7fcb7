"""Sweeps on a Dask cluster (``morphval.distributed``, ``study(scheduler=...)``).

A study through a LocalCluster is the study without one, bit for bit; a worker killed
mid-sweep costs only its jobs, every result arriving once; equal jobs run each; a bad
address is bad input within the connect timeout; the path without a scheduler imports
no ``distributed``, and a missing one says how to install it; a system loaded from a
file runs on the workers from its shipped source, bit for bit.
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time

import pytest

pytest.importorskip("distributed")

from distributed import LocalCluster  # noqa: E402

from dask_jobs import runs as _runs, square_or_die as _square_or_die  # noqa: E402
from morphval import distributed as MD  # noqa: E402
from morphval.errors import InputError  # noqa: E402
from morphval.studies import study as ST  # noqa: E402

ROOT = pathlib.Path(__file__).parents[1]


@pytest.fixture(scope="module")
def cluster():
    """Two single-threaded worker processes, reached by address as a remote one is."""
    with LocalCluster(n_workers=2, processes=True, threads_per_worker=1,
                      dashboard_address=":0") as c:
        yield c.scheduler_address


def test_a_study_on_a_local_cluster_is_the_study_without_one(tmp_path):
    """Measured here (2 cores, shared): 0.3-0.5 s without a scheduler, 4.4-8.7 s on
    "local": 0.7-1.1 s to start the cluster, 0.4 s to close it, and each worker process
    imports the package (1.6-2.3 s) before its first point."""
    kw = dict(values=[1.0, 3.0, 10.0], closed_horizon=5.0)
    plain = ST.study("rotary_pendulum", out=str(tmp_path / "plain"), workers=1, **kw)
    on_dask = ST.study("rotary_pendulum", out=str(tmp_path / "dask"), scheduler="local", **kw)
    assert json.dumps(on_dask, sort_keys=True) == json.dumps(plain, sort_keys=True)
    for folder in ("points", "."):
        names = sorted(f for f in os.listdir(tmp_path / "plain" / folder)
                       if f.endswith((".json", ".csv")))
        assert names and names == sorted(f for f in os.listdir(tmp_path / "dask" / folder)
                                         if f.endswith((".json", ".csv")))
        for name in names:
            assert ((tmp_path / "dask" / folder / name).read_bytes()
                    == (tmp_path / "plain" / folder / name).read_bytes()), name


def test_a_lost_worker_costs_only_its_jobs_and_each_result_arrives_once(cluster, tmp_path):
    jobs = [(str(tmp_path), "killer", 7)] + [(str(tmp_path), f"job{i}", i) for i in range(7)]
    got = []
    MD.map_jobs(_square_or_die, jobs, cluster, lambda job, result: got.append((job, result)))
    assert sorted(got) == sorted((job, job[2] ** 2) for job in jobs)  # each once, exact
    assert _runs(tmp_path, "killer") == 2  # killed once, run again on a worker alive
    reruns = sum(_runs(tmp_path, job[1]) for job in jobs[1:]) - len(jobs[1:])
    assert reruns <= 1  # at most one other job was on the lost worker


def test_equal_jobs_run_each(cluster, tmp_path):
    job = (str(tmp_path), "same", 3)
    got = []
    MD.map_jobs(_square_or_die, [job, job], cluster, lambda j, r: got.append((j, r)))
    assert got == [(job, 9), (job, 9)] and _runs(tmp_path, "same") == 2


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:1", "nohost", "http://127.0.0.1:8786"])
def test_a_bad_scheduler_is_bad_input_within_the_connect_timeout(address, monkeypatch):
    """(A timeout of 0.5 s, not the 3 s a user's network gets: a refused port is retried
    until the timeout, which the test would otherwise wait out.)"""
    monkeypatch.setattr(MD, "CONNECT_TIMEOUT", 0.5)
    start = time.perf_counter()
    with pytest.raises(InputError, match="^scheduler: no Dask scheduler answers"):
        MD.map_jobs(abs, [1], address, print)
    assert time.perf_counter() - start < MD.CONNECT_TIMEOUT + 1.5


@pytest.mark.parametrize("scheduler", ["", "  ", 8786, b"local"])
def test_a_scheduler_that_is_not_an_address_is_bad_input(scheduler, tmp_path):
    with pytest.raises(InputError, match="^scheduler: must be"):
        ST.study("rotary_pendulum", values=[1.0, 3.0], out=str(tmp_path), scheduler=scheduler)


def _python(code: str) -> str:
    """Run ``code`` in a fresh interpreter at the repository's root; its stdout."""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       cwd=ROOT, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.fixture(scope="module")
def fresh_studies(tmp_path_factory) -> list[str]:
    """One fresh interpreter's lines: the modules of ``distributed`` loaded once a study
    without a scheduler has run, then the error of a study with one where Dask cannot be
    imported (blocked only after the first study: it loaded none, the first line tells,
    so the second study meets Dask as a process without it would)."""
    out = tmp_path_factory.mktemp("fresh")
    return _python("import sys\n"
                   "from morphval.studies import study as ST\n"
                   f"ST.study('rotary_pendulum', values=[1.0, 3.0], out={str(out / 'plain')!r}, "
                   "closed_loop=False, workers=1)\n"
                   "print(sorted(m for m in sys.modules if m.split('.')[0] == 'distributed' "
                   "or m.startswith('dask.distributed')))\n"
                   "sys.modules['distributed'] = sys.modules['dask.distributed'] = None\n"
                   f"try: ST.study('rotary_pendulum', values=[1.0, 3.0], out={str(out / 'dask')!r}, "
                   "scheduler='local')\n"
                   "except ValueError as exc: print(exc)").splitlines()


def test_a_study_without_a_scheduler_imports_no_distributed(fresh_studies):
    """(``dask`` itself is imported, by pint's ``compat`` wherever dask is installed.)"""
    assert fresh_studies[0] == "[]"


def test_without_dask_a_scheduler_says_how_to_install_it(fresh_studies):
    (message,) = fresh_studies[1:]
    assert message.startswith("scheduler:") and "pip install -e '.[dask]'" in message


@pytest.fixture
def user_file(tmp_path, loaded_files):
    """The example's file copied under a name of its own, as a user's file."""
    path = tmp_path / "my_crane.py"
    shutil.copy(ROOT / "examples" / "boom_crane.py", path)
    return str(path)


def _without_wall_times(doc: dict) -> dict:
    """A basin's document less its wall times (not results)."""
    doc = dict(doc, points=[{k: v for k, v in p.items() if k != "seconds"}
                            for p in doc["points"]])
    for key in ("seconds", "target_seconds"):
        doc.pop(key)
    return doc


def test_a_system_from_a_file_runs_on_a_cluster_bit_for_bit(cluster, user_file, tmp_path):
    """The file's source goes with the tasks: workers that never saw the file (the
    module's two, which run only this module's jobs) load it under its own name and
    give the study and the basin of a run without a scheduler, bit for bit (and the
    same files on disk)."""
    from distributed import Client

    from morphval import systems
    from morphval.studies import basin as B

    systems.load_file(user_file)
    study = dict(values=[20.0, 200.0, 2000.0], closed_loop=False)
    basin = dict(values=[200.0], grid=2, controller="lqr", horizon=5.0)
    plain = ST.study("boom_crane", out=str(tmp_path / "plain"), workers=1, **study)
    plain_basin = B.basin("boom_crane", **basin)
    with Client(cluster) as client:  # the worker that replaced the killed one may still start
        client.wait_for_workers(2, timeout=300)
    on_dask = ST.study("boom_crane", out=str(tmp_path / "dask"), scheduler=cluster, **study)
    dask_basin = B.basin("boom_crane", scheduler=cluster, **basin)
    with Client(cluster) as client:
        files = sorted(client.run(lambda: sys.modules["morphval_user_my_crane"].__file__)
                       .values())
    assert plain["original"] == "boom_crane" and plain["order_passed"]
    assert json.dumps(on_dask, sort_keys=True) == json.dumps(plain, sort_keys=True)
    assert (json.dumps(_without_wall_times(dask_basin), sort_keys=True)
            == json.dumps(_without_wall_times(plain_basin), sort_keys=True))
    for name in os.listdir(tmp_path / "plain" / "points"):
        assert ((tmp_path / "dask" / "points" / name).read_bytes()
                == (tmp_path / "plain" / "points" / name).read_bytes()), name
    assert len(files) == 2 and all("morphval-shipped-" in f and f.endswith("/my_crane.py")
                                   for f in files)  # loaded from the shipped source


def test_the_package_systems_ship_nothing():
    """Workers have the package: only a file's systems travel."""
    from morphval.systems import lookup

    assert MD.shipped_sources([lookup("rotary_pendulum"), lookup("pendubot")]) == ()


def test_a_system_of_a_script_cannot_reach_the_workers_and_says_so():
    """A class defined in ``__main__`` has no file a worker could load: bad input."""
    from morphval.systems import lookup

    mine = type("Mine", (lookup("cart_pole"),), {"name": "mine", "__module__": "__main__"})
    with pytest.raises(InputError, match="^scheduler: Dask workers cannot load 'mine'"):
        MD.shipped_sources([mine])


def test_a_shipped_file_is_never_read_half_written(tmp_path):
    """Two workers of one machine write the same shipped file at once: a reader sees the
    whole source or no file, never a truncated one (in-place writes gave a worker an empty
    file now and then, "defines no System subclass")."""
    import threading

    from morphval.distributed import _write_atomically

    path, text = str(tmp_path / "my_crane.py"), "# a user's system\n" * 50_000
    seen, stop = set(), threading.Event()

    def write():
        for _ in range(30):
            _write_atomically(path, text)

    def read():
        while not stop.is_set():
            try:
                with open(path, encoding="utf-8") as f:
                    seen.add(len(f.read()))
            except FileNotFoundError:
                pass

    reader = threading.Thread(target=read)
    reader.start()
    writers = [threading.Thread(target=write) for _ in range(2)]
    for w in writers:
        w.start()
    for w in writers:
        w.join()
    stop.set()
    reader.join()
    assert seen == {len(text)}
    assert os.listdir(tmp_path) == ["my_crane.py"]  # no partial file left behind
