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
against the vector-field order within ``ORDER_TOLERANCE`` (``order_passed``). It is
``morph.fit_order``'s: null, with ``order_reason``, where fewer than three distinct
values have an open-loop error or they span less than a decade, and a null order
fails the check. "Large enough" (the thesis's open
question in section 7.2) is the smallest sampled P such that P *and every
larger sampled value* have an open-loop error below the tolerance (a value
that passes followed by one that fails is not large enough); ``bound`` says
what that sample tells: ``"at_most_first"`` when already the first value
passes (the answer is <= it), ``"between_values"`` when the value before it
fails (the answer lies between the two), ``"not_reached"`` (value None) when
the largest value fails or diverges.

Robustness (``studies.store``): every finished point is written at once, atomically, to
``<out>/points/``, under a name holding the hash of the study's settings and the hash of
the value's exact ``float.hex``; a study restarted with the same settings skips the
points on disk, so an interrupted study loses nothing, and removes the temporary files
a kill left in ``points/``. A point file that cannot be read or does not hold a point of
this value (``check_point``; a kill mid-write, a hand edit) is recomputed with a
``DamagedPointWarning`` naming it. The output folder is locked (``flock`` on
``<out>/.lock``) for the whole study: a second study on the same folder waits for the
first and then reuses its points (it shares no work while the first runs). Points run
on ``workers`` processes (default: two, at most the machine's cores) that die with the
study's process (``studies.pool``), so a study killed with SIGKILL leaves no orphans.
The same settings give the same numbers, bit for bit, whatever was interrupted. The
document's tables and plot are ``output.study_view``'s (``table``, ``summary_table``,
``plot``, named here too).

Past one machine: with ``scheduler`` (a Dask scheduler's address, ``"tcp://host:8786"``,
or ``"local"``, a ``LocalCluster`` of this machine's cores; ``pip install -e '.[dask]'``)
the points still to compute run as Dask tasks (``morphval.distributed.map_jobs``): a
worker computes a point and returns it, and the study's process writes it as above (a
worker need not share its file system) and holds the folder's lock throughout. A worker
lost mid-study costs only its points, which Dask runs again elsewhere; the numbers are
those of a study without a scheduler, bit for bit. A system loaded from a file
(``--system-file``) runs there too: its file's source travels with the tasks
(``distributed.map_jobs``'s ``systems``). Without ``scheduler`` Dask is not imported.
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
from dataclasses import dataclass

import numpy as np

import controllers

from .. import distributed
from .. import progress as progress_bars
from ..checks import morph
from ..errors import InputError, choice, integer, output_dir, real, vector
from ..output.study_view import (csv_text, describe_point, large_enough_sentence,
                                 large_enough_text, order_sentence, plot, run_status,
                                 summary_table, table)
from ..sim.simulate import INTEGRATORS, STATE_LIMIT
from ..systems import SYSTEMS, lookup, morphing
from . import pair, pool, store
from . import verdict as V
from .store import DamagedPointWarning

#: the study's public names: its own, and those of its storage and its document's view
__all__ = ["OPEN_HORIZON", "DEFAULT_TOLERANCE", "ORDER_TOLERANCE", "DEFAULT_WORKERS",
           "POINT_KEYS", "RUN_STATUSES", "BOUNDS", "DamagedPointWarning", "StudySpec",
           "default_state", "run_point", "check_point", "check_values", "check_sweep",
           "study", "large_enough", "summarize", "large_enough_sentence", "large_enough_text",
           "order_sentence", "plot", "run_status", "summary_table", "table"]

OPEN_HORIZON = 2.0
DEFAULT_TOLERANCE = 1e-2
#: the study's fitted order passes within this of the vector-field order:
#: trajectories inherit the vector field's order over a fixed horizon; the
#: measured fits sit within 0.05 (the first, smallest P carries the next-order
#: term), so 0.15 is a three-fold margin and still tells 1 from 2.
ORDER_TOLERANCE = 0.15
#: default number of worker processes (capped at the machine's cores)
DEFAULT_WORKERS = 2
#: the keys of one point, in the order written (the first seven are the contract
#: of the first studies; the per-run status keys came with "verdicts that never lie")
POINT_KEYS = ("value", "open_loop_error", "final_state_error", "closed_loop_error",
              "stabilized", "status", "cause",
              "open_loop_status", "open_loop_diverged_at", "open_loop_cause",
              "closed_loop_status", "closed_loop_diverged_at", "closed_loop_cause")
#: how a run ends (``sim.simulate``)
RUN_STATUSES = ("ok", "diverged", "invalid")
BOUNDS = ("at_most_first", "between_values", "not_reached")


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
    #: MuJoCo's integrator and timestep [s] (None: the model's own, RK4 and 1 ms)
    integrator: str | None = None
    timestep: float | None = None

    def key(self) -> str:
        """The settings' hash (a default law, integrator or timestep leaves it as it was
        before they could be chosen)."""
        settings = {k: v for k, v in self.__dict__.items()
                    if not (k in ("controller", "integrator", "timestep") and v is None)}
        text = json.dumps(settings, sort_keys=True, default=list)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def mujoco(self) -> dict:
        """The MuJoCo options of every run (``simulate``'s integrator and timestep)."""
        return {"integrator": self.integrator, "timestep": self.timestep}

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
    open_loop = pair.run_target(base, spec.family, spec.q0, spec.qd0, spec.open_horizon,
                                **spec.mujoco())
    closed_loop = (pair.run_target(base, spec.family, spec.q0, spec.qd0, spec.closed_horizon,
                                   laws[1], **spec.mujoco()) if closed else None)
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
    a = pair.run_original(original, spec.q0, spec.qd0, spec.open_horizon, **spec.mujoco())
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
        c = pair.run_original(original, spec.q0, spec.qd0, spec.closed_horizon, law,
                              **spec.mujoco())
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


def _run_and_save(job):
    """A pool's job ``(spec, value, out)``: the point, written where the study keeps it."""
    spec, value, out = job
    point = run_point(spec, value)
    store.write_json_atomic(store.point_path(out, spec.key(), value), point)
    return point


def _compute(job):
    """``_run_and_save`` on a Dask worker: the job's point, returned unwritten (the worker
    may not share the study's file system; the study's process writes it)."""
    spec, value, _ = job
    return run_point(spec, value)


# ---- arguments --------------------------------------------------------------
def check_values(name: str, values, base, family: str, least: int = 2) -> list[float]:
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
    values = check_values("values", morph.default_values(base) if values is None else values,
                           base, family)
    return base, family, values


def _check_state(name: str, value, default: tuple) -> tuple:
    if value is None:
        return default
    return tuple(float(x) for x in vector(name, value, len(default), limit=STATE_LIMIT))


def study(original: str, *, family: str | None = None, values=None, out: str = "study",
          q0=None, qd0=None, tolerance: float = DEFAULT_TOLERANCE, workers: int | None = None,
          closed_loop: bool = True, closed_horizon: float | None = None,
          progress=None, scheduler: str | None = None, controller: str | None = None,
          integrator: str | None = None, timestep: float | None = None) -> dict:
    """Run (or resume) the growth study of ``original``; the JSON document of ``morphval study``.

    ``values``: the growth values [m] (default: ``morph.default_values``), at least two,
    distinct, positive and finite; ``tolerance`` in (0, inf); ``q0``, ``qd0``: the start in
    the target's dimensionless coordinates; ``workers``: processes, 1 to the machine's
    cores (default: two, or one on a one-core machine); ``closed_horizon``: t/gamma, > 0
    (default: the system's); ``progress``: called with one line of text per point;
    ``controller``: the closed loop's law (None: the system's default; ``lqr`` for any);
    ``integrator`` and ``timestep`` [s]: MuJoCo's for every run (None: the model's own);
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
        distributed.check(scheduler)
    if integrator is not None:
        choice("integrator", integrator, INTEGRATORS)
    if timestep is not None:
        timestep = real("timestep", timestep, lo=1e-7, hi=0.1)
    spec = StudySpec(original, family, tuple(values), q0, qd0,
                     closed_horizon=closed_horizon, closed_loop=bool(closed_loop),
                     controller=controller, integrator=integrator, timestep=timestep)
    closed = spec.closes(base)
    say = progress or progress_bars.note
    os.makedirs(os.path.join(out, "points"), exist_ok=True)
    with store.locked(out, say) as lock_fd, \
            progress_bars.bar(total=len(values), desc=f"{original} study", unit="point") as bar:
        store.remove_litter(out)

        def done(v, point, how):
            points[v] = point
            bar.update(1)
            if progress:
                progress(f"  {cls.growth_parameter} = {v:.4g}: {how}")

        points = {}
        for v in values:
            point = store.read_point(store.point_path(out, spec.key(), v),
                                     functools.partial(check_point, value=v, closed=closed))
            if point is not None:
                done(v, point, "on disk, skipped")
        todo = [(spec, v, out) for v in values if v not in points]
        _compute_points(cls, todo, scheduler, workers, lock_fd,
                        lambda job, point: done(job[1], point, describe_point(point)))
        doc = summarize(spec, [points[v] for v in values], tolerance)
        store.write_json_atomic(os.path.join(out, f"{original}_{family}.json"), doc)
        store.write_text_atomic(os.path.join(out, f"{original}_{family}.csv"), csv_text(doc))
    return doc


def _compute_points(system, todo, scheduler, workers: int, lock_fd: int, done) -> None:
    """Each job ``(spec, value, out)`` of ``todo`` (a study of the System class ``system``)
    computed, its point written to ``points/`` and handed to ``done(job, point)``: on the
    Dask cluster at ``scheduler`` (the study's process writes it: a worker may not share
    our files; a system's file goes with the tasks) or on ``workers`` local processes
    that die with this one (a worker writes it)."""
    if scheduler is None:
        pool.map_jobs(_run_and_save, todo, workers, done, lock_fd)
        return

    def saved(job, point):
        spec, value, out = job
        store.write_json_atomic(store.point_path(out, spec.key(), value), point)
        done(job, point)

    distributed.map_jobs(_compute, todo, scheduler, saved, systems=[system])


# ---- the document -----------------------------------------------------------
def large_enough(points: list[dict], tolerance: float, passes=None) -> dict:
    """The smallest sampled value that passes (``passes``, one bool per point; default:
    open-loop error below ``tolerance``) with every larger sampled value; ``bound`` as in
    the module docstring."""
    if passes is None:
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
    """The study's document: its settings, ``points``, the order fitted over the values
    with an open-loop error (``morph.fit_order``: ``fitted_order`` null with its
    ``order_reason`` where none can be trusted), whether it passes, and ``large_enough``."""
    cls = lookup(spec.original)
    good = [p for p in points if p["open_loop_error"]]
    fit = morph.fit_order([p["value"] for p in good], [p["open_loop_error"] for p in good])
    expected = cls().growth_family(spec.family).expected_order
    unit = cls.Params.describe().get(cls.growth_parameter, {}).get("unit", "m")
    reason = fit.reason and (f"{fit.reason} (over the {len(good)} of {len(points)} values "
                             f"with an open-loop error)")
    return {"original": spec.original, "target": cls.target.name, "parameter": cls.growth_parameter,
            "parameter_unit": unit,
            "family": spec.family, "q0": list(spec.q0), "qd0": list(spec.qd0),
            "open_horizon": spec.open_horizon, "closed_horizon": spec.closed_horizon,
            "controller": (spec.controller or cls.default_controller) if spec.closes(cls())
            else None, "integrator": spec.integrator, "timestep": spec.timestep,
            "points": points, "fitted_order": fit.order, "order_reason": reason,
            "expected_order": expected, "order_tolerance": ORDER_TOLERANCE,
            "order_passed": morph.order_passed(fit.order, expected, ORDER_TOLERANCE),
            "large_enough": large_enough(points, tolerance)}
