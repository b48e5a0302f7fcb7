"""Crash-safe storage of a sweep's results, and the lock on its folder.

Every result is written at once, atomically (a temporary file beside it, fsynced,
renamed over, the folder fsynced): a reader sees the old file or the new, never a part.
A sweep's value is keyed by the hash of its exact ``float.hex`` (``value_key``), so 1 and
1.0000000000001 are two values. A stored result that cannot be read, or is not what the
caller expects (a kill mid-write, a hand edit), is reported by a ``DamagedPointWarning``
naming the file and counts as missing. The temporary files a kill leaves are removed by
``remove_litter``. The folder is locked (``flock`` on ``<out>/.lock``) while a sweep runs
on it (``locked``): a second sweep on the same folder waits for the first; the kernel
drops the lock when its holder dies, however it dies.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
import warnings

try:
    import fcntl
except ImportError:  # not on POSIX: no lock
    fcntl = None

from ..errors import jsonable

#: the prefix of this module's temporary files
TMP_PREFIX = ".morphval-"


class DamagedPointWarning(UserWarning):
    """A point file on disk that could not be used; the point is recomputed."""


def _fsync_dir(folder: str) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_text_atomic(path: str, text: str) -> None:
    """``text`` into ``path``: a temporary file beside it, fsynced, renamed over it, the
    folder fsynced; a reader sees the old file or the new, never a part."""
    folder = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=TMP_PREFIX, suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(folder)


def write_json_atomic(path: str, doc: dict) -> None:
    """JSON (null for a non-finite number) written atomically."""
    write_text_atomic(path, json.dumps(jsonable(doc), indent=1, allow_nan=False))


def value_key(value: float) -> str:
    """The exact key of a growth value: a hash of its ``float.hex`` (1 and
    1.0000000000001 differ)."""
    return hashlib.sha256(float(value).hex().encode()).hexdigest()[:16]


def point_path(out: str, settings_key: str, value: float) -> str:
    """Where the point of ``value`` of a sweep whose settings hash to ``settings_key`` lives."""
    return os.path.join(out, "points", f"{settings_key}_{value:.6g}_{value_key(value)}.json")


def read_point(path: str, problem) -> dict | None:
    """The point stored at ``path``; None when it must be computed: no file, or (with a
    ``DamagedPointWarning``) a file that is unreadable or of which ``problem(doc)`` says
    what is wrong (``problem`` returns None for a good point)."""
    if not os.path.exists(path):
        return None
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, ValueError) as exc:
        wrong = f"unreadable ({type(exc).__name__}: {exc})"
    else:
        wrong = problem(doc)
        if wrong is None:
            return doc
    warnings.warn(f"damaged study point {path}: {wrong}; recomputing it",
                  DamagedPointWarning, stacklevel=3)
    return None


def remove_litter(out: str) -> list[str]:
    """Remove what a killed sweep leaves: temporary files in ``points/`` and this
    module's temporary files in ``out``. Call only while holding the lock."""
    points = os.path.join(out, "points")
    found = ([os.path.join(points, f) for f in os.listdir(points) if f.endswith(".tmp")]
             + [os.path.join(out, f) for f in os.listdir(out)
                if f.startswith(TMP_PREFIX) and f.endswith(".tmp")])
    removed = []
    for path in found:
        with contextlib.suppress(FileNotFoundError, IsADirectoryError):
            os.remove(path)
            removed.append(path)
    return removed


@contextlib.contextmanager
def locked(out: str, say):
    """Hold ``<out>/.lock`` (an exclusive flock) for the block, yielding its descriptor;
    wait for another holder, saying so. The kernel drops the lock when its holder dies,
    however it dies."""
    path = os.path.join(out, ".lock")
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        held = fcntl is not None
        if held:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                say(f"  waiting for the study running on {out} (pid {holder}) to finish ...")
                fcntl.flock(fd, fcntl.LOCK_EX)
            except OSError as exc:  # a file system without locks (some network mounts)
                held = False
                warnings.warn(f"cannot lock {path} ({exc}): running unlocked; do not run "
                              f"two studies on {out} at once", stacklevel=3)
        if held:  # who holds it, for the message of a study that waits
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield fd
    finally:
        os.close(fd)
