"""The on-disk cache of symbolic results (``morphval.cache``): a hit is the result
recomputed, anything that changes the result changes the address, a damaged entry is
recomputed, concurrent writers and a killed one leave a whole entry, and
``MORPHVAL_CACHE=off`` bypasses it."""
import contextlib
import os
import pathlib
import pickle
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import sympy as sp

from morphval import cache
from morphval.mechanism import as_system, examples
from morphval.mechanism import system as described_system

ROOT = pathlib.Path(__file__).parents[1]


@pytest.fixture
def where(tmp_path, monkeypatch):
    """A fresh cache directory of this test's own."""
    monkeypatch.setenv(cache.ENVIRONMENT, str(tmp_path / "cache"))
    return tmp_path / "cache"


class Counted:
    """A computation that counts its runs."""

    def __init__(self, value):
        self.value, self.runs = value, 0

    def __call__(self):
        self.runs += 1
        return self.value


def entries(where: pathlib.Path) -> list:
    return sorted(where.glob("*.pickle"))


def _matrix():
    q = sp.Symbol("q", real=True)
    return sp.Matrix([[sp.cos(q) ** 2 + sp.Rational(1, 3), sp.Float("0.1", 30) * q]])


def test_a_hit_is_the_stored_result_without_computing(where):
    compute = Counted(_matrix())
    first = cache.stored("test.hit", ("key", 1.5), compute)
    again = cache.stored("test.hit", ("key", 1.5), compute)
    assert compute.runs == 1 and len(entries(where)) == 1
    assert again is not first and sp.srepr(again) == sp.srepr(first)
    cache.stored("test.hit", ("key", 2.5), compute)  # another key, another entry
    assert compute.runs == 2 and len(entries(where)) == 2


def test_an_expression_is_read_back_as_it_was_built_not_evaluated_again(where):
    """-(a + b) as the Christoffel symbols' factor_terms writes it: sympy's own pickle
    reads it back as -a - b (a different sum of floats), the cache as it was."""
    a, b = sp.symbols("a b", positive=True)
    built = sp.Matrix([[sp.Mul(-1, sp.Add(a, b), evaluate=False)]])
    assert sp.srepr(pickle.loads(pickle.dumps(built))) != sp.srepr(built)  # sympy's pickle
    cache.stored("test.unevaluated", "key", lambda: built)
    read = cache.stored("test.unevaluated", "key", lambda: pytest.fail("recomputed"))
    assert sp.srepr(read) == sp.srepr(built)


def test_a_value_read_back_unlike_the_stored_one_is_recomputed(where, monkeypatch):
    compute = Counted(_matrix())
    cache.stored("test.fingerprint", "key", compute)
    monkeypatch.setattr(cache, "fingerprint", lambda value: "0" * 64)  # unlike what was stored
    cache.stored("test.fingerprint", "key", compute)
    assert compute.runs == 2


def test_a_described_systems_analysis_from_the_cache_is_bitwise_the_derived_one(where, monkeypatch):
    """The dimensionless form read back is the derived one, expression for expression, and
    so are its numbers, to the bit."""
    cls = as_system(examples.CART_POLE)
    derived = described_system.analysis.__wrapped__(cls)  # computed and stored
    monkeypatch.setattr(described_system, "_analysis", lambda cls: pytest.fail("recomputed"))
    read = described_system.analysis.__wrapped__(cls)
    for part in ("M", "C", "G", "B", "groups", "coordinates", "factors"):
        assert sp.srepr(getattr(read, part)) == sp.srepr(getattr(derived, part)), part
    symbols = sorted(set().union(*(getattr(derived, p).free_symbols for p in "MCG")), key=str)
    at = np.random.default_rng(0).uniform(0.2, 3.0, len(symbols))
    for part in ("M", "C", "G"):
        a, b = (sp.lambdify(symbols, getattr(x, part), "numpy")(*at) for x in (derived, read))
        assert np.asarray(a, float).tobytes() == np.asarray(b, float).tobytes(), part


def test_the_key_is_the_same_in_every_process():
    """Two processes with different string hashing (this one and a fresh one with a seed
    of its own) write a described system's key alike."""
    from morphval import systems

    seed = "2" if os.environ.get("PYTHONHASHSEED") == "1" else "1"
    code = ("from morphval import cache, systems, mechanism; print(hash('k')); "
            "print(cache.address('k', (systems.lookup('acrobot'), 'tip')))")
    their_hash, theirs = subprocess.run([sys.executable, "-c", code], capture_output=True,
                                        text=True, env={**os.environ, "PYTHONHASHSEED": seed},
                                        check=True).stdout.split()
    assert their_hash != str(hash("k"))  # the two processes hash strings differently
    assert theirs == cache.address("k", (systems.lookup("acrobot"), "tip"))


def test_a_change_of_the_packages_source_changes_the_address(tmp_path, monkeypatch, where):
    package = tmp_path / "package"
    package.mkdir()
    (package / "module.py").write_text("X = 1\n")
    monkeypatch.setattr(cache, "PACKAGE", package)
    compute = Counted(1)
    before = cache.address("test.source", "key")
    cache.stored("test.source", "key", compute)
    (package / "module.py").write_text("X = 2\n")
    cache.source_digest.cache_clear()
    assert cache.address("test.source", "key") != before
    cache.stored("test.source", "key", compute)
    assert compute.runs == 2


def test_a_change_of_a_users_file_changes_the_address(tmp_path):
    """A key naming a function of a file outside the package depends on the file's text."""
    import importlib.util

    def load(text):
        path = tmp_path / "user_law.py"
        path.write_text(text)
        cache.file_digest.cache_clear()
        spec = importlib.util.spec_from_file_location("user_law", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules["user_law"] = module
        spec.loader.exec_module(module)
        return module.law

    try:
        one = cache.address("test.user", load("def law(x):\n    return x\n"))
        two = cache.address("test.user", load("def law(x):\n    return x  # edited\n"))
    finally:
        sys.modules.pop("user_law", None)
    assert one != two


def test_an_input_with_only_its_identity_is_computed_and_not_stored(where):
    compute = Counted(3)
    assert cache.stored("test.unkeyable", object(), compute) == 3
    assert cache.stored("test.unkeyable", object(), compute) == 3
    assert compute.runs == 2 and not entries(where)


@pytest.mark.parametrize("damage", ["truncated", "flipped", "garbage", "empty"])
def test_a_damaged_entry_is_recomputed_and_overwritten(where, damage):
    compute = Counted(_matrix())
    cache.stored("test.damage", "key", compute)
    (path,) = entries(where)
    data = path.read_bytes()
    path.write_bytes({"truncated": data[:len(data) // 2],
                      "flipped": data[:-3] + bytes([data[-3] ^ 1]) + data[-2:],
                      "garbage": b"not a cache entry at all",
                      "empty": b""}[damage])
    again = cache.stored("test.damage", "key", compute)
    assert compute.runs == 2 and sp.srepr(again) == sp.srepr(compute.value)
    cache.stored("test.damage", "key", compute)  # the entry was overwritten whole
    assert compute.runs == 2


#: each process writes a 200 kB entry at one address 100 times, as fast as it can (a
#: string: its fingerprint is one repr, where a list's is one per item and took the
#: writers and the reader most of their time between the writes that race)
WRITER = """
import pathlib, sys
from morphval import cache
path = pathlib.Path(sys.argv[1])
for i in range(100):
    cache._write(path, sys.argv[2] * 200000)
"""


def test_concurrent_writers_leave_a_whole_entry(where):
    where.mkdir(parents=True)
    path = where / "test.race.pickle"
    writers = [subprocess.Popen([sys.executable, "-c", WRITER, str(path), tag]) for tag in "ab"]
    seen = set()
    while any(w.poll() is None for w in writers):
        value = cache._read(path)
        if value is not cache._MISSING:  # a reader sees a whole entry of one writer, or none
            assert value in ("a" * 200000, "b" * 200000)
            seen.add(value[0])
    assert [w.returncode for w in writers] == [0, 0]
    assert cache._read(path) in ("a" * 200000, "b" * 200000)
    assert not list(where.glob(".*.tmp"))  # no temporary file left behind


#: computes an entry until the file argv[2] exists (60 s at most), noting each run in the
#: file argv[1]
SLOW = """
import os, sys, time
from morphval import cache

def compute():
    with open(sys.argv[1], "a") as f:
        f.write("run\\n")
    deadline = time.monotonic() + 60
    while not os.path.exists(sys.argv[2]) and time.monotonic() < deadline:
        time.sleep(0.01)
    return "done"

print(cache.stored("test.slow", "key", compute))
"""


def _until(condition, seconds=60.0):
    """Wait (polling) until ``condition()`` holds, ``seconds`` at most."""
    deadline = time.monotonic() + seconds
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.01)


def _holds_a_lock_file(pid: int) -> bool:
    """Whether the process ``pid`` has an entry's lock file open (it waits in ``_locked``)."""
    fds = f"/proc/{pid}/fd"
    with contextlib.suppress(OSError):
        return any(os.readlink(f"{fds}/{fd}").endswith(".pickle.lock") for fd in os.listdir(fds))
    return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_second_process_waits_for_the_first_to_compute(where, tmp_path):
    """The second starts while the first computes, and the first finishes only once the
    second waits on the entry's lock."""
    log, go = tmp_path / "runs", tmp_path / "go"
    env = {**os.environ, cache.ENVIRONMENT: str(where)}

    def start():
        return subprocess.Popen([sys.executable, "-c", SLOW, str(log), str(go)], env=env,
                                stdout=subprocess.PIPE, text=True)

    first = start()
    _until(lambda: log.exists() and log.read_text())
    second = start()
    _until(lambda: _holds_a_lock_file(second.pid))
    assert _holds_a_lock_file(second.pid), "the second never reached the lock"
    go.touch()
    outs = [p.communicate(timeout=120)[0] for p in (first, second)]
    assert outs == ["done\n", "done\n"]
    assert log.read_text() == "run\n"  # computed once: the other read the entry


def test_a_killed_writer_leaves_no_entry_and_no_lock(where, tmp_path):
    """kill -9 while computing: the lock goes with the process; the next caller computes."""
    log, go = tmp_path / "runs", tmp_path / "go"
    env = {**os.environ, cache.ENVIRONMENT: str(where)}
    victim = subprocess.Popen([sys.executable, "-c", SLOW, str(log), str(go)], env=env)
    _until(lambda: log.exists() and log.read_text())
    victim.send_signal(signal.SIGKILL)
    victim.wait()
    assert not entries(where)
    go.touch()
    start = time.monotonic()
    after = subprocess.run([sys.executable, "-c", SLOW, str(log), str(go)], env=env,
                           capture_output=True, text=True, timeout=120)
    assert after.stdout == "done\n" and time.monotonic() - start < 60
    assert log.read_text() == "run\nrun\n"


def test_off_bypasses_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.ENVIRONMENT, "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    compute = Counted(4)
    assert cache.directory() is None
    assert [cache.stored("test.off", "key", compute) for _ in range(2)] == [4, 4]
    assert compute.runs == 2 and not list(tmp_path.rglob("*.pickle"))


def test_the_default_directory_is_the_users_cache(monkeypatch, tmp_path):
    monkeypatch.delenv(cache.ENVIRONMENT, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert cache.directory() == tmp_path / "morphval"


def test_the_session_shares_one_fresh_directory():
    """conftest points this process (and every one it starts) at the session's directory."""
    where = os.environ.get(cache.ENVIRONMENT)
    if where == "off":
        pytest.skip("the suite runs with the cache off")
    assert pathlib.Path(where).is_dir() and pathlib.Path(where).name.startswith("morphval-cache-")
