"""Parameter-growth studies: as R or L1 grows, how fast does a system's MuJoCo
trajectory become its target's, and how large is large enough?

At each growth value P the MuJoCo model of the original (``System.grow``) and
the MuJoCo model of the target (at ``System.target_params``) start from the
same dimensionless state (the target's coordinates, mapped to the original's
by ``System.from_target``; ``studies.pair``) and run

* open loop (zero input) over ``OPEN_HORIZON`` units of dimensionless time,
  short enough that the pendulums have not fallen far; the error is the
  largest difference of the dimensionless coordinates over the run, and the
  final-state error that at its end;
* closed loop (where the system has a default law) with the original's law
  in its dimensionless form at P and the morphed law on the target, the
  dimensionless gains held, over the system's ``closed_loop_horizon``;
  reported are the trajectory error and whether the original stabilized
  (``studies.verdict``, judged in the target's dimensionless coordinates).

A run that diverges (of the original or of the target) has no error: an
error over the few samples before the divergence would be a number that lies
(the pendubot's closed loop at L1 = 5000 m fails at its first step, and its
"error" over that one sample is 2e-12). Its error is ``None``, its
``*_status`` ``"diverged"`` (or ``"invalid"``, a run stopped where it left its
model's validity, ``sim.monitors``), with the time (``*_diverged_at``,
dimensionless time t/gamma of the last sample kept) and the cause;
``stabilized`` is False for a closed loop that did not end ``ok``. The open and the closed loop are separate runs: one
diverging does not stop the other.

The open-loop errors' log-log slope is the study's fitted order, checked
against the vector-field order (``morph``). "Large enough" (the thesis's open
question in section 7.2) is the smallest sampled P such that P *and every
larger sampled value* have an open-loop error below the tolerance (a value
that passes followed by one that fails is not large enough); ``bound`` says
what that sample tells: ``"at_most_first"`` when already the first value
passes (the answer is <= it), ``"between_values"`` when the value before it
fails (the answer lies between the two), ``"not_reached"`` (value None) when
the largest value fails or diverges.

Robustness: every finished point is written at once, atomically (a temporary
file, fsynced, renamed over, the folder fsynced), to ``<out>/points/``, under
a name holding the hash of the study's settings and the hash of the value's
exact ``float.hex``; a study restarted with the same settings skips the
points on disk, so an interrupted study loses nothing, and removes the
temporary files a kill left in ``points/``. A point file that cannot be read
or does not hold a point of this value (a kill mid-write, a hand edit) is
recomputed with a ``DamagedPointWarning`` naming it. The output folder is
locked (``flock`` on ``<out>/.lock``) for the whole study: a second study on
the same folder waits for the first and then reuses its points (it shares no
work while the first runs). Points run on ``workers`` processes (default:
two, at most the machine's cores); each worker dies with the study's process
(``PR_SET_PDEATHSIG`` on Linux, and a watch on its parent's pid elsewhere or
if that fails), so a study killed with SIGKILL leaves no orphans. The same
settings give the same numbers, bit for bit, whatever was interrupted.

Past one machine: with ``scheduler`` (a Dask scheduler's address, ``"tcp://host:8786"``,
or ``"local"``, a ``LocalCluster`` of this machine's cores; ``pip install -e '.[dask]'``)
the points still to compute run as Dask tasks (``morphval.distributed.map_jobs``): a
worker computes a point and returns it, and the study's process writes it as above (a
worker need not share its file system) and holds the folder's lock throughout. A worker
lost mid-study costs only its points, which Dask runs again elsewhere; the numbers are
those of a study without a scheduler, bit for bit. Workers know only this package's
systems (not those loaded from a file). Without ``scheduler`` Dask is not imported.
"""
from __future__ import annotations

import contextlib
import ctypes
import functools
import hashlib
import json
import os
import signal
import sys
import tempfile
import threading
import time
import warnings
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np

import controllers

try:
    import fcntl
except ImportError:  # not on POSIX: no lock
    fcntl = None

from .. import progress as progress_bars
from ..checks import morph
from ..errors import InputError, choice, integer, jsonable, output_dir, real, vector
from ..systems import SYSTEMS, lookup, morphing
from ..sim.simulate import STATE_LIMIT
from . import pair
from .. import distributed
from . import verdict as V

OPEN_HORIZON = 2.0
DEFAULT_TOLERANCE = 1e-2
#: the study's fitted order passes within this of the vector-field order:
#: trajectories inherit the vector field's order over a fixed horizon; the
#: measured fits sit within 0.05 (the first, smallest P carries the next-order
#: term), so 0.15 is a three-fold margin and still tells 1 from 2.
ORDER_TOLERANCE = 0.15
#: default number of worker processes (capped at the machine's cores)
DEFAULT_WORKERS = 2
#: how often [s] a worker checks that its parent still lives (where the
#: kernel's parent-death signal is not to be had)
PARENT_POLL = 0.5
#: the keys of one point, in the order written (the first seven are the contract
#: of the first studies; the per-run status keys came with "verdicts that never lie")
POINT_KEYS = ("value", "open_loop_error", "final_state_error", "closed_loop_error",
              "stabilized", "status", "cause",
              "open_loop_status", "open_loop_diverged_at", "open_loop_cause",
              "closed_loop_status", "closed_loop_diverged_at", "closed_loop_cause")
#: how a run ends (``sim.simulate``)
RUN_STATUSES = ("ok", "diverged", "invalid")
BOUNDS = ("at_most_first", "between_values", "not_reached")
_TMP_PREFIX = ".morphval-"


class DamagedPointWarning(UserWarning):
    """A point file on disk that could not be used; the point is recomputed."""


@dataclass(frozen=True)
class StudySpec:
    """Everything that decides a study's numbers (hashed to guard a resume)."""

    original: str
    family: str
    values: tuple
    q0: tuple
    qd0: tuple
    open_horizon: float = OPEN_HORIZON
    closed_horizon: float = 60.0
    closed_loop: bool = True
    #: the closed loop's law (None: the system's default law)
    controller: str | None = None

    def key(self) -> str:
        """The settings' hash (a default law leaves it as it was before laws were named)."""
        settings = {k: v for k, v in self.__dict__.items()
                    if not (k == "controller" and v is None)}
        text = json.dumps(settings, sort_keys=True, default=list)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def closes(self, base) -> bool:
        """Whether a closed loop runs: asked for, and there is a law to run."""
        return self.closed_loop and (self.controller or base.default_controller) is not None


def default_state(original: str) -> tuple[tuple, tuple]:
    """A dimensionless start in the target's coordinates: off the goal, small angles (0.1
    rad; a length, rho or <name>_n, starts at 1 reference length)."""
    coords = lookup(original).target.dimensionless_coordinates
    q0 = tuple(1.0 if c == "rho" or c.endswith("_n") else 0.1 for c in coords)
    return q0, (0.0,) * len(coords)


@functools.lru_cache(maxsize=4)
def _target_runs(spec: StudySpec):
    """The target's open-loop and closed-loop runs: the same at every growth value,
    so each process computes them once per study."""
    base = lookup(spec.original)()
    closed = spec.closes(base)
    laws = pair.held_laws(spec.controller, base, base, spec.family) if closed else (None, None)
    open_loop = pair.run_target(base, spec.family, spec.q0, spec.qd0, spec.open_horizon)
    closed_loop = (pair.run_target(base, spec.family, spec.q0, spec.qd0, spec.closed_horizon,
                                   laws[1]) if closed else None)
    return open_loop, closed_loop


def _difference(a, b):
    """Per sample, max over coordinates of |a - b| in the target's coordinates."""
    qa, qb = a.in_target().q, b.q
    n = min(len(qa), len(qb))
    return np.max(np.abs(qa[:n] - qb[:n]), axis=1)


def _failure(*runs) -> dict | None:
    """status (``"diverged"`` or ``"invalid"``), stop time and cause of the first run among
    ``runs`` that did not end ``ok`` (None: all did)."""
    for run in runs:
        if run.status != "ok":
            return {"status": run.status, "diverged_at": (None if run.diverged_at is None
                                                          else float(run.diverged_at)),
                    "cause": run.cause}
    return None


def run_point(spec: StudySpec, value: float) -> dict:
    """One growth value: open-loop and closed-loop errors (see module docstring).

    The point's keys are ``POINT_KEYS``: ``status`` is ``"diverged"`` when any of its
    runs (of the original or of the target) diverged, else ``"invalid"`` when one left
    its model's validity (``sim.monitors``), else ``"ok"``, with ``cause`` that of the
    open loop if it failed, else the closed loop's; ``open_loop_status`` and
    ``closed_loop_status`` (None where no closed loop runs) say which, each with its
    ``*_diverged_at`` (the stop time, t/gamma) and ``*_cause``. A run that did not end
    ``ok`` has no error and a closed loop that did not is not stabilized."""
    base = lookup(spec.original)()
    original = base.grow(value, spec.family)
    point = {"value": float(value), "open_loop_error": None, "final_state_error": None,
             "closed_loop_error": None, "stabilized": None, "status": "ok", "cause": None,
             "open_loop_status": "ok", "open_loop_diverged_at": None, "open_loop_cause": None,
             "closed_loop_status": None, "closed_loop_diverged_at": None,
             "closed_loop_cause": None}
    a = pair.run_original(original, spec.q0, spec.qd0, spec.open_horizon)
    b, d = _target_runs(spec)
    failed = _failure(a, b)
    if failed:
        point.update(open_loop_status=failed["status"], open_loop_diverged_at=failed["diverged_at"],
                     open_loop_cause=failed["cause"])
    else:
        err = _difference(a, b)
        point.update(open_loop_error=float(np.max(err)), final_state_error=float(err[-1]))
    if d is not None:
        law = pair.held_laws(spec.controller, base, original, spec.family)[0]
        c = pair.run_original(original, spec.q0, spec.qd0, spec.closed_horizon, law)
        point["stabilized"] = V.stabilized(c.t, c.in_target().q, np.zeros(len(spec.q0)),
                                           diverged=c.status != "ok")
        failed = _failure(c, d)
        if failed:
            point.update(closed_loop_status=failed["status"],
                         closed_loop_diverged_at=failed["diverged_at"],
                         closed_loop_cause=failed["cause"])
        else:
            point.update(closed_loop_status="ok",
                         closed_loop_error=float(np.max(_difference(c, d))))
    runs = (point["open_loop_status"], point["closed_loop_status"])
    if "diverged" in runs or "invalid" in runs:
        point.update(status="diverged" if "diverged" in runs else "invalid",
                     cause=point["open_loop_cause"] or point["closed_loop_cause"])
    return point


def check_point(doc, value: float, closed: bool) -> str | None:
    """Why ``doc`` is not a point of ``value`` as ``run_point`` writes it (None: it is);
    ``closed``: whether the study runs a closed loop."""
    if not isinstance(doc, dict):
        return f"not a JSON object but {type(doc).__name__}"
    if set(doc) != set(POINT_KEYS):
        missing, extra = sorted(set(POINT_KEYS) - set(doc)), sorted(set(doc) - set(POINT_KEYS))
        return f"wrong keys (missing {missing}, unexpected {extra})"
    v = doc["value"]
    if type(v) is not float or v.hex() != float(value).hex():
        return f"value {v!r}, expected {float(value)!r}"

    def number(x):
        return x is None or (type(x) is float and not x < 0)

    for key in ("open_loop_error", "final_state_error", "closed_loop_error",
                "open_loop_diverged_at", "closed_loop_diverged_at"):
        if not number(doc[key]):
            return f"{key} {doc[key]!r} is not a non-negative number or null"
    for key in ("cause", "open_loop_cause", "closed_loop_cause"):
        if not (doc[key] is None or isinstance(doc[key], str)):
            return f"{key} {doc[key]!r} is not text or null"
    if doc["open_loop_status"] not in RUN_STATUSES:
        return f"open_loop_status {doc['open_loop_status']!r}"
    if doc["closed_loop_status"] not in (RUN_STATUSES if closed else (None,)):
        return f"closed_loop_status {doc['closed_loop_status']!r}"
    if doc["stabilized"] not in ((True, False) if closed else (None,)):
        return f"stabilized {doc['stabilized']!r}"
    runs = (doc["open_loop_status"], doc["closed_loop_status"])
    if doc["status"] != ("diverged" if "diverged" in runs else "invalid" if "invalid" in runs
                         else "ok"):
        return f"status {doc['status']!r} does not match its runs"
    for run, errors in (("open_loop", ("open_loop_error", "final_state_error")),
                        ("closed_loop", ("closed_loop_error",))):
        ok = doc[f"{run}_status"] == "ok"
        if any((doc[k] is None) == ok for k in errors):
            return f"{run} errors do not match its status {doc[f'{run}_status']!r}"
    return None


# ---- files ------------------------------------------------------------------
def _fsync_dir(folder: str) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _write_text_atomic(path: str, text: str) -> None:
    """``text`` into ``path``: a temporary file beside it, fsynced, renamed over it, the
    folder fsynced; a reader sees the old file or the new, never a part."""
    folder = os.path.dirname(path) or "."
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=_TMP_PREFIX, suffix=".tmp")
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


def _write_atomic(path: str, doc: dict) -> None:
    """JSON (null for a non-finite number) written atomically."""
    _write_text_atomic(path, json.dumps(jsonable(doc), indent=1, allow_nan=False))


def value_key(value: float) -> str:
    """The exact key of a growth value: a hash of its ``float.hex`` (1 and
    1.0000000000001 differ)."""
    return hashlib.sha256(float(value).hex().encode()).hexdigest()[:16]


def _point_path(out: str, spec: StudySpec, value: float) -> str:
    return os.path.join(out, "points", f"{spec.key()}_{value:.6g}_{value_key(value)}.json")


def _read_point(path: str, value: float, closed: bool) -> dict | None:
    """The point stored at ``path``; None (with a warning if the file is there but
    damaged) when it must be computed."""
    if not os.path.exists(path):
        return None
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except (OSError, ValueError) as exc:
        problem = f"unreadable ({type(exc).__name__}: {exc})"
    else:
        problem = check_point(doc, value, closed)
        if problem is None:
            return doc
    warnings.warn(f"damaged study point {path}: {problem}; recomputing it",
                  DamagedPointWarning, stacklevel=3)
    return None


def _remove_litter(out: str) -> list[str]:
    """Remove what a killed study leaves: temporary files in ``points/`` and this
    module's temporary files in ``out``. Call only while holding the lock."""
    points = os.path.join(out, "points")
    found = ([os.path.join(points, f) for f in os.listdir(points) if f.endswith(".tmp")]
             + [os.path.join(out, f) for f in os.listdir(out)
                if f.startswith(_TMP_PREFIX) and f.endswith(".tmp")])
    removed = []
    for path in found:
        with contextlib.suppress(FileNotFoundError, IsADirectoryError):
            os.remove(path)
            removed.append(path)
    return removed


@contextlib.contextmanager
def _locked(out: str, say):
    """Hold ``<out>/.lock`` (an exclusive flock) for the block; wait for another holder,
    saying so. The kernel drops the lock when its holder dies, however it dies."""
    path = os.path.join(out, ".lock")
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        locked = fcntl is not None
        if locked:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                say(f"  waiting for the study running on {out} (pid {holder}) to finish ...")
                fcntl.flock(fd, fcntl.LOCK_EX)
            except OSError as exc:  # a file system without locks (some network mounts)
                locked = False
                warnings.warn(f"cannot lock {path} ({exc}): running unlocked; do not run "
                              f"two studies on {out} at once", stacklevel=3)
        if locked:  # who holds it, for the message of a study that waits
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield fd
    finally:
        os.close(fd)


# ---- workers ----------------------------------------------------------------
PR_SET_PDEATHSIG = 1


def _watch_parent(parent: int) -> None:
    while True:
        time.sleep(PARENT_POLL)
        if os.getppid() != parent:
            os._exit(1)


def _worker_init(parent: int, lock_fd: int | None, lock_id: tuple | None) -> None:
    """A worker's start: die with the study's process (the kernel's parent-death signal
    on Linux, and a thread watching the parent's pid), leave a Ctrl-C to it (the
    terminal sends SIGINT to every worker too: the study cancels the points not begun,
    the running ones finish and are saved, and no worker prints a traceback), and drop
    the inherited descriptor of the folder's lock, so that only the study itself holds it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent:  # the parent died before the signal was armed
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True,
                     name="morphval-watch-parent").start()
    if lock_fd is not None:
        with contextlib.suppress(OSError):
            st = os.fstat(lock_fd)
            if (st.st_dev, st.st_ino) == lock_id:
                os.close(lock_fd)


def _run_and_save(args):
    spec, value, out = args
    point = run_point(spec, value)
    _write_atomic(_point_path(out, spec, value), point)
    return point


def _compute(args):
    """``_run_and_save`` on a Dask worker: the job's point, returned unwritten (the worker
    may not share the study's file system; the study's process writes it)."""
    spec, value, _ = args
    return run_point(spec, value)


# ---- arguments --------------------------------------------------------------
def _check_values(name: str, values, base, family: str, least: int = 2) -> list[float]:
    """``values``, at least ``least`` distinct positive growth values ``base`` grows to
    under ``family``, sorted."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise InputError(name, f"must be a list of growth values, got {values!r}")
    values = list(values)
    xs = [real(f"{name}[{i}]", v, lo=0.0, lo_open=True) for i, v in enumerate(values)]
    if len(xs) < least:
        raise InputError(name, f"must hold at least {least} growth value"
                               f"{'s' if least > 1 else ''}, got {len(xs)}")
    seen = {}
    for i, x in enumerate(xs):
        if x in seen:
            raise InputError(name, f"must be distinct, got {x!r} at {seen[x]} and {i}")
        seen[x] = i
    for i, x in enumerate(xs):
        try:
            base.grow(x, family)
        except ValueError as exc:
            raise InputError(f"{name}[{i}]", f"{base.growth_parameter} = {x:g} cannot be "
                                             f"grown to: {exc}") from None
    return sorted(xs)


def check_sweep(what: str, system, family, values):
    """(base system, family, sorted values) of a sweep of the morphing system called
    ``system`` over its growth parameter (default values: ``morph.default_values``), each
    checked (``errors.InputError`` naming ``what``, ``family`` or ``values``)."""
    if not isinstance(system, str) or system not in SYSTEMS:
        choice(what, system, list(SYSTEMS))
    cls = lookup(system)
    if cls.target is None:
        raise InputError(what, f"must be a system that morphs ({', '.join(morphing())}), "
                               f"got {system!r}")
    base = cls()
    family = base.family(None if family is None else choice("family", family, cls.family_names()))
    values = _check_values("values", morph.default_values(base) if values is None else values,
                           base, family)
    return base, family, values


def _check_state(name: str, value, default: tuple) -> tuple:
    if value is None:
        return default
    return tuple(float(x) for x in vector(name, value, len(default), limit=STATE_LIMIT))


def study(original: str, *, family: str | None = None, values=None, out: str = "study",
          q0=None, qd0=None, tolerance: float = DEFAULT_TOLERANCE, workers: int | None = None,
          closed_loop: bool = True, closed_horizon: float | None = None,
          progress=None, scheduler: str | None = None, controller: str | None = None) -> dict:
    """Run (or resume) the growth study of ``original``; the JSON document of ``morphval study``.

    ``values``: the growth values [m] (default: ``morph.default_values``), at least two,
    distinct, positive and finite; ``tolerance`` in (0, inf); ``q0``, ``qd0``: the start in
    the target's dimensionless coordinates; ``workers``: processes, 1 to the machine's
    cores (default: two, or one on a one-core machine); ``closed_horizon``: t/gamma, > 0
    (default: the system's); ``progress``: called with one line of text per point;
    ``controller``: the closed loop's law (None: the system's default; ``lqr`` for any);
    ``scheduler``: None (the points run on ``workers`` local processes) or where Dask
    runs them, a scheduler's address (``"tcp://host:8786"``) or ``"local"`` (a
    ``LocalCluster`` of the machine's cores; ``workers`` does not apply). Every
    argument is checked before any work (``errors.InputError``). A tqdm bar
    (``morphval.progress``) counts the points. See the module docstring for what is
    robust and how."""
    base, family, values = check_sweep("original", original, family, values)
    cls = type(base)
    tolerance = real("tolerance", tolerance, lo=0.0, lo_open=True)
    out = output_dir("out", out)
    dq0, dqd0 = default_state(original)
    q0, qd0 = _check_state("q0", q0, dq0), _check_state("qd0", qd0, dqd0)
    cores = os.cpu_count() or 1
    workers = (min(DEFAULT_WORKERS, cores) if workers is None
               else integer("workers", workers, lo=1, hi=cores))
    if not isinstance(closed_loop, (bool, np.bool_)):
        raise InputError("closed_loop", f"must be True or False, got {closed_loop!r}")
    closed_horizon = (cls.closed_loop_horizon if closed_horizon is None
                      else real("closed_horizon", closed_horizon, lo=0.0, lo_open=True))
    if progress is not None and not callable(progress):
        raise InputError("progress", f"must be a function of one line of text or None, "
                                     f"got {progress!r}")
    if controller is not None:
        choice("controller", controller, controllers.available(original))
    if scheduler is not None:
        distributed.check(scheduler, cls)
    spec = StudySpec(original, family, tuple(values), q0, qd0,
                     closed_horizon=closed_horizon, closed_loop=bool(closed_loop),
                     controller=controller)
    closed = spec.closes(base)
    say = progress or progress_bars.note
    name = cls.growth_parameter
    os.makedirs(os.path.join(out, "points"), exist_ok=True)
    with _locked(out, say) as lock_fd, \
            progress_bars.bar(total=len(values), desc=f"{original} study", unit="point") as bar:
        _remove_litter(out)
        points = {}
        for v in values:
            point = _read_point(_point_path(out, spec, v), v, closed)
            if point is not None:
                points[v] = point
                bar.update(1)
                if progress:
                    progress(f"  {name} = {v:.4g}: on disk, skipped")
        todo = [(spec, v, out) for v in values if v not in points]

        def done(v, point):
            points[v] = point
            bar.update(1)
            if progress:
                progress(f"  {name} = {v:.4g}: {_describe(point)}")

        if scheduler is not None:
            def saved(job, point):  # here, not on the worker: it may not share our files
                _write_atomic(_point_path(out, spec, job[1]), point)
                done(job[1], point)

            distributed.map_jobs(_compute, todo, scheduler, saved)
        elif workers > 1 and len(todo) > 1:
            st = os.fstat(lock_fd)
            pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)),
                                       initializer=_worker_init,
                                       initargs=(os.getpid(), lock_fd, (st.st_dev, st.st_ino)))
            try:
                futures = {pool.submit(_run_and_save, job): job[1] for job in todo}
                for future in as_completed(futures):
                    done(futures[future], future.result())
            except BaseException:
                pool.shutdown(wait=True, cancel_futures=True)
                raise
            pool.shutdown(wait=True)
        else:
            for job in todo:
                done(job[1], _run_and_save(job))
        doc = summarize(spec, [points[v] for v in values], tolerance)
        _write_atomic(os.path.join(out, f"{original}_{family}.json"), doc)
        write_csv(doc, os.path.join(out, f"{original}_{family}.csv"))
    return doc


def _describe(point: dict) -> str:
    """One progress line's account of a point."""
    text = f"open-loop error {_cell(point, 'open_loop', 'open_loop_error')}"
    if point.get("closed_loop_status") is not None:
        text += f", closed-loop error {_cell(point, 'closed_loop', 'closed_loop_error')}"
    return text


# ---- the document -----------------------------------------------------------
def large_enough(points: list[dict], tolerance: float) -> dict:
    """The smallest sampled value that passes (open-loop error below ``tolerance``) with
    every larger sampled value; ``bound`` as in the module docstring."""
    passes = [p["open_loop_error"] is not None and p["open_loop_error"] < tolerance
              for p in points]
    i = len(points)
    while i > 0 and passes[i - 1]:
        i -= 1
    if i == len(points):
        return {"tolerance": tolerance, "value": None, "bound": "not_reached"}
    return {"tolerance": tolerance, "value": points[i]["value"],
            "bound": "at_most_first" if i == 0 else "between_values"}


def summarize(spec: StudySpec, points: list[dict], tolerance: float) -> dict:
    cls = lookup(spec.original)
    good = [p for p in points if p["open_loop_error"]]
    order = (morph.fit_order([p["value"] for p in good], [p["open_loop_error"] for p in good])
             if len(good) >= 2 else float("nan"))
    expected = cls().growth_family(spec.family).expected_order
    unit = cls.Params.describe().get(cls.growth_parameter, {}).get("unit", "m")
    return {"original": spec.original, "target": cls.target.name, "parameter": cls.growth_parameter,
            "parameter_unit": unit,
            "family": spec.family, "q0": list(spec.q0), "qd0": list(spec.qd0),
            "open_horizon": spec.open_horizon, "closed_horizon": spec.closed_horizon,
            "controller": (spec.controller or cls.default_controller) if spec.closes(cls())
            else None,
            "points": points, "fitted_order": order, "expected_order": expected,
            "order_passed": bool(abs(order - expected) <= ORDER_TOLERANCE),
            "large_enough": large_enough(points, tolerance)}


def write_csv(doc: dict, path: str) -> None:
    keys = ["value", "open_loop_error", "final_state_error", "closed_loop_error", "stabilized",
            "status", "open_loop_status", "open_loop_diverged_at", "closed_loop_status",
            "closed_loop_diverged_at"]
    lines = [",".join(keys)] + [",".join("" if p.get(k) is None else str(p[k]) for k in keys)
                                for p in doc["points"]]
    _write_text_atomic(path, "\n".join(lines) + "\n")


# ---- reading a study ----------------------------------------------------------
def run_status(point: dict, run: str) -> str | None:
    """How ``run`` ("open_loop" or "closed_loop") of ``point`` ended: "ok", "diverged",
    "invalid", or None where it did not run. A document of before the per-run status
    counts a point ``"diverged"`` without the run's error as that run diverged."""
    if f"{run}_status" in point:
        return point[f"{run}_status"]
    if point.get(f"{run}_error") is not None:
        return "ok"
    if point.get("status", "ok") != "ok" and (run == "open_loop"
                                              or point.get("stabilized") is not None):
        return point["status"]
    return None


def _failed(point: dict, run: str) -> bool:
    return run_status(point, run) not in ("ok", None)


def _cell(point: dict, run: str, key: str) -> str:
    """A table's cell: the number, "-" where the run did not happen, or
    "diverged at t=..." ("invalid at t=...") for a run that did not end ok."""
    status = run_status(point, run)
    if status not in ("ok", None):
        at = point.get(f"{run}_diverged_at")
        return status if at is None else f"{status} at t={at:.3g}"
    return "-" if point.get(key) is None else f"{point[key]:.2e}"


def _unit(doc: dict) -> str:
    return doc.get("parameter_unit", "m")


def large_enough_text(doc: dict) -> str:
    """"R <= 0.2 m" (the first value passes), "R = 20 m", or "not reached"."""
    le = doc["large_enough"]
    if le["value"] is None:
        return "not reached"
    bound = le.get("bound", "between_values")
    sign = "\u2264" if bound == "at_most_first" else "="
    return f"{doc['parameter']} {sign} {le['value']:.4g} {_unit(doc)}"


def plot(doc: dict, path: str) -> None:
    """Log-log plot of the study's errors against the growth parameter; a point whose
    run diverged has no error and is marked by a red x at the top edge ("diverged"; an
    orange one: "invalid", a run that left its model's validity)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..output.figures import save

    fig, ax = plt.subplots(figsize=(5.5, 4.6), layout="constrained")
    ax.set_xscale("log")
    ax.set_yscale("log")
    pts = doc["points"]
    # the open loop's filled dots over the final state's larger hollow squares: where the
    # two errors agree (a run whose worst error is its last) both stay visible
    for key, style, marker in (("open_loop_error", "-", dict(marker="o", ms=5, zorder=4)),
                               ("final_state_error", "--", dict(marker="s", ms=10, mfc="none",
                                                                mew=1.5, zorder=3)),
                               ("closed_loop_error", ":", dict(marker="D", ms=6, zorder=4))):
        xs = [p["value"] for p in pts if p[key]]
        if xs:
            ax.plot(xs, [p[key] for p in pts if p[key]], style, label=key.replace("_", " "),
                    **marker)
    runs = ("open_loop", "closed_loop")
    for status, color in (("diverged", "red"), ("invalid", "darkorange")):
        # a point marked once, "diverged" over "invalid"; the legend names the runs
        marked = [p for p in pts if status in {run_status(p, r) for r in runs}
                  and (status == "diverged" or "diverged" not in {run_status(p, r) for r in runs})]
        if marked:  # at the top edge: x in data, y in axes coordinates
            which = [r.replace("_", " ") for r in runs
                     if any(run_status(p, r) == status for p in marked)]
            ax.plot([p["value"] for p in marked], [1.0] * len(marked), "x", color=color, ms=9,
                    mew=2, clip_on=False, transform=ax.get_xaxis_transform(), zorder=5,
                    label=f"{status} ({' and '.join(which)})")
    tol = doc["large_enough"]
    ax.axhline(tol["tolerance"], color="gray", lw=0.8, label=f"tolerance {tol['tolerance']:g}")
    if tol["value"]:
        ax.axvline(tol["value"], color="gray", lw=0.8, ls="--",
                   label=f"large enough: {large_enough_text(doc)}")
    ax.set_xlabel(f"growth parameter {doc['parameter']} [{_unit(doc)}]")
    ax.set_ylabel("trajectory error max |q - q_target| [dimensionless]")
    ax.set_title(f"{doc['original']} -> {doc['target']} ({doc['family']}): fitted order "
                 f"{doc['fitted_order']:.2f} (vector field {doc['expected_order']})", fontsize=9,
                 pad=10)
    ax.grid(True, which="both", alpha=0.3)
    fig.legend(fontsize=8, loc="outside lower center", ncol=2, frameon=False)  # off the data
    save(fig, path)


def table(doc: dict) -> str:
    """One study's points as a plain-text table, with its order and large-enough value;
    a diverged run reads "diverged at t=..." (t/gamma), never a number."""
    head = f"{doc['parameter']} [{_unit(doc)}]"
    lines = [f"{doc['original']} -> {doc['target']} as {doc['parameter']} grows ({doc['family']})",
             f"{head:>12}{'open loop':>21}{'final':>12}{'closed loop':>21}  stabilized"]
    for p in doc["points"]:
        final = "-" if _failed(p, "open_loop") else _cell(p, "open_loop", "final_state_error")
        lines.append(f"{p['value']:>12.4g}{_cell(p, 'open_loop', 'open_loop_error'):>21}"
                     f"{final:>12}{_cell(p, 'closed_loop', 'closed_loop_error'):>21}  "
                     f"{'-' if p['stabilized'] is None else p['stabilized']}"
                     + (f"  ({p['status']}: {p['cause']})" if p["status"] != "ok" else ""))
    le = doc["large_enough"]
    if any(_failed(p, r) for p in doc["points"] for r in ("open_loop", "closed_loop")):
        lines.append("(t: dimensionless time t/gamma of the last sample before the run stopped)")
    lines += [f"fitted order {doc['fitted_order']:.3f} (vector field: {doc['expected_order']})",
              f"large enough for error < {le['tolerance']:g} (with every larger value): "
              + large_enough_text(doc)
              + (" (the first value already passes)"
                 if le.get("bound") == "at_most_first" else "")]
    return "\n".join(lines)


def summary_table(docs: list[dict]) -> str:
    tolerances = {d["large_enough"]["tolerance"] for d in docs}
    shared = len(tolerances) == 1
    head = f"large enough (err<{next(iter(tolerances)):g})" if shared else "large enough"
    lines = [f"{'study':<34}{'order':>7}{'v.f.':>6}{head:>25}  closed loop stabilized"]
    for d in docs:
        le = large_enough_text(d) + ("" if shared else f" (err<{d['large_enough']['tolerance']:g})")
        stab = [p["stabilized"] for p in d["points"]]
        stab_text = ("-" if all(s is None for s in stab)
                     else f"{sum(s is True for s in stab)}/{len(stab)} values")
        for status in ("diverged", "invalid"):
            times = [p.get("closed_loop_diverged_at") for p in d["points"]
                     if run_status(p, "closed_loop") == status]
            if times:
                known = [t for t in times if t is not None]
                span = ("" if not known else f" at t={min(known):.3g}" if min(known) == max(known)
                        else f" at t={min(known):.3g}..{max(known):.3g}")
                stab_text += f", {len(times)} {status}{span}"
        lines.append(f"{d['original'] + ' -> ' + d['target']:<34}{d['fitted_order']:>7.3f}"
                     f"{d['expected_order']:>6}{le:>25}  {stab_text}")
    return "\n".join(lines)
