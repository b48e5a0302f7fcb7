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

The open-loop errors' log-log slope is the study's fitted order, checked
against the vector-field order (``morph``); "large enough" is the smallest P
whose open-loop error is below the user's tolerance (the thesis's open
question in section 7.2).

Every finished point is written at once, atomically (a temporary file renamed
over), to ``<out>/points/``; a study restarted with the same settings skips
the points already on disk, so an interrupted study loses nothing. A point
whose run diverges is recorded as such and the study goes on. The same seed
gives the same numbers. Points run on ``workers`` processes (default: both
cores).
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import tempfile
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..checks import morph
from ..systems import lookup, morphing
from . import pair
from . import verdict as V

OPEN_HORIZON = 2.0
DEFAULT_TOLERANCE = 1e-2
#: the study's fitted order passes within this of the vector-field order:
#: trajectories inherit the vector field's order over a fixed horizon; the
#: measured fits sit within 0.05 (the first, smallest P carries the next-order
#: term), so 0.15 is a three-fold margin and still tells 1 from 2.
ORDER_TOLERANCE = 0.15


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

    def key(self) -> str:
        text = json.dumps(self.__dict__, sort_keys=True, default=list)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def default_state(original: str) -> tuple[tuple, tuple]:
    """A dimensionless start in the target's coordinates: off the goal, small angles."""
    coords = lookup(original).target.dimensionless_coordinates
    q0 = tuple(0.1 if c.startswith("theta") else 1.0 for c in coords)
    return q0, (0.0,) * len(coords)


@functools.lru_cache(maxsize=4)
def _target_runs(spec: StudySpec):
    """The target's open-loop and closed-loop runs: the same at every growth value,
    so each process computes them once per study."""
    base = lookup(spec.original)()
    closed = spec.closed_loop and base.default_controller is not None
    laws = pair.held_laws(None, base, base, spec.family) if closed else (None, None)
    open_loop = pair.run_target(base, spec.family, spec.q0, spec.qd0, spec.open_horizon)
    closed_loop = (pair.run_target(base, spec.family, spec.q0, spec.qd0, spec.closed_horizon,
                                   laws[1]) if closed else None)
    return open_loop, closed_loop


def _difference(a, b):
    """Per sample, max over coordinates of |a - b| in the target's coordinates."""
    qa, qb = a.in_target().q, b.q
    n = min(len(qa), len(qb))
    return np.max(np.abs(qa[:n] - qb[:n]), axis=1)


def run_point(spec: StudySpec, value: float) -> dict:
    """One growth value: open-loop and closed-loop errors (see module docstring)."""
    base = lookup(spec.original)()
    original = base.grow(value, spec.family)
    point = {"value": float(value), "open_loop_error": None, "final_state_error": None,
             "closed_loop_error": None, "stabilized": None, "status": "ok", "cause": None}
    a = pair.run_original(original, spec.q0, spec.qd0, spec.open_horizon)
    b, d = _target_runs(spec)
    if a.diverged or b.diverged:
        point.update(status="diverged", cause=a.cause or b.cause)
        return point
    err = _difference(a, b)
    point.update(open_loop_error=float(np.max(err)), final_state_error=float(err[-1]))
    if d is not None:
        law = pair.held_laws(None, base, original, spec.family)[0]
        c = pair.run_original(original, spec.q0, spec.qd0, spec.closed_horizon, law)
        point["closed_loop_error"] = float(np.max(_difference(c, d)))
        point["stabilized"] = V.stabilized(c.t, c.in_target().q, np.zeros(len(spec.q0)),
                                           diverged=c.diverged)
        if c.diverged:
            point.update(status="diverged", cause=c.cause)
    return point


def _write_atomic(path: str, doc: dict) -> None:
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(doc, f, indent=1)
    os.replace(tmp, path)


def _point_path(out: str, spec: StudySpec, value: float) -> str:
    return os.path.join(out, "points", f"{spec.key()}_{value:.12g}.json")


def _run_and_save(args):
    spec, value, out = args
    point = run_point(spec, value)
    _write_atomic(_point_path(out, spec, value), point)
    return point


def study(original: str, *, family: str | None = None, values=None, out: str = "study",
          q0=None, qd0=None, tolerance: float = DEFAULT_TOLERANCE, workers: int = 2,
          closed_loop: bool = True, closed_horizon: float | None = None,
          progress=None) -> dict:
    """Run (or resume) the growth study of ``original``; the JSON document of ``morphval study``."""
    cls = lookup(original)
    if cls.target is None:
        raise ValueError(f"{original} does not morph; morphing systems: {', '.join(morphing())}")
    base = cls()
    family = base.family(family)
    values = sorted(float(v) for v in (values if values is not None else morph.default_values(base)))
    if len(values) < 2 or values[0] <= 0:
        raise ValueError("a study needs at least two positive growth values")
    dq0, dqd0 = default_state(original)
    spec = StudySpec(original, family, tuple(values), tuple(q0 or dq0), tuple(qd0 or dqd0),
                     closed_horizon=closed_horizon or cls.closed_loop_horizon,
                     closed_loop=closed_loop)
    os.makedirs(os.path.join(out, "points"), exist_ok=True)
    points = {}
    for v in values:
        path = _point_path(out, spec, v)
        if os.path.exists(path):
            with open(path) as f:
                points[v] = json.load(f)
            if progress:
                progress(f"  {cls.growth_parameter} = {v:.4g}: on disk, skipped")
    todo = [(spec, v, out) for v in values if v not in points]
    if workers > 1 and len(todo) > 1:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            for (_, v, _), point in zip(todo, pool.map(_run_and_save, todo)):
                points[v] = point
                if progress:
                    progress(f"  {cls.growth_parameter} = {v:.4g}: open-loop error "
                             f"{point['open_loop_error']}")
    else:
        for job in todo:
            points[job[1]] = _run_and_save(job)
            if progress:
                progress(f"  {cls.growth_parameter} = {job[1]:.4g}: open-loop error "
                         f"{points[job[1]]['open_loop_error']}")
    doc = summarize(spec, [points[v] for v in values], tolerance)
    _write_atomic(os.path.join(out, f"{original}_{family}.json"), doc)
    write_csv(doc, os.path.join(out, f"{original}_{family}.csv"))
    return doc


def summarize(spec: StudySpec, points: list[dict], tolerance: float) -> dict:
    cls = lookup(spec.original)
    good = [p for p in points if p["open_loop_error"]]
    order = (morph.fit_order([p["value"] for p in good], [p["open_loop_error"] for p in good])
             if len(good) >= 2 else float("nan"))
    expected = cls().growth_family(spec.family).expected_order
    below = [p["value"] for p in points
             if p["open_loop_error"] is not None and p["open_loop_error"] < tolerance]
    return {"original": spec.original, "target": cls.target.name, "parameter": cls.growth_parameter,
            "family": spec.family, "q0": list(spec.q0), "qd0": list(spec.qd0),
            "open_horizon": spec.open_horizon, "closed_horizon": spec.closed_horizon,
            "points": points, "fitted_order": order, "expected_order": expected,
            "order_passed": bool(abs(order - expected) <= ORDER_TOLERANCE),
            "large_enough": {"tolerance": tolerance, "value": min(below) if below else None}}


def write_csv(doc: dict, path: str) -> None:
    keys = ["value", "open_loop_error", "final_state_error", "closed_loop_error", "stabilized",
            "status"]
    lines = [",".join(keys)] + [",".join("" if p[k] is None else str(p[k]) for k in keys)
                                for p in doc["points"]]
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path) or ".", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, path)


def plot(doc: dict, path: str) -> None:
    """Log-log plot of the study's errors against the growth parameter."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4))
    pts = doc["points"]
    for key, style in (("open_loop_error", "o-"), ("final_state_error", "s--"),
                       ("closed_loop_error", "x:")):
        xs = [p["value"] for p in pts if p[key]]
        if xs:
            ax.loglog(xs, [p[key] for p in pts if p[key]], style, label=key.replace("_", " "))
    tol = doc["large_enough"]
    ax.axhline(tol["tolerance"], color="gray", lw=0.8)
    if tol["value"]:
        ax.axvline(tol["value"], color="gray", lw=0.8, ls="--")
    ax.set_xlabel(f"{doc['parameter']} [m]")
    ax.set_ylabel("max |dimensionless trajectory difference|")
    ax.set_title(f"{doc['original']} -> {doc['target']} ({doc['family']}): fitted order "
                 f"{doc['fitted_order']:.2f} (vector field {doc['expected_order']})", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def table(doc: dict) -> str:
    """One study's points as a plain-text table, with its order and large-enough value."""
    lines = [f"{doc['original']} -> {doc['target']} as {doc['parameter']} grows ({doc['family']})",
             f"{doc['parameter']:>12}{'open loop':>12}{'final':>12}{'closed loop':>13}  stabilized"]
    fmt = lambda v: "-" if v is None else f"{v:.2e}"  # noqa: E731
    for p in doc["points"]:
        lines.append(f"{p['value']:>12.4g}{fmt(p['open_loop_error']):>12}"
                     f"{fmt(p['final_state_error']):>12}{fmt(p['closed_loop_error']):>13}  "
                     f"{'-' if p['stabilized'] is None else p['stabilized']}"
                     + (f"  ({p['status']}: {p['cause']})" if p["status"] != "ok" else ""))
    le = doc["large_enough"]
    lines += [f"fitted order {doc['fitted_order']:.3f} (vector field: {doc['expected_order']})",
              f"large enough for error < {le['tolerance']:g}: {doc['parameter']} = "
              + ("not reached" if le["value"] is None else f"{le['value']:.4g}")]
    return "\n".join(lines)


def summary_table(docs: list[dict]) -> str:
    lines = [f"{'study':<34}{'order':>7}{'v.f.':>6}{'large enough (err<1e-2)':>25}"
             f"{'closed loop stabilized':>24}"]
    for d in docs:
        le = d["large_enough"]["value"]
        stab = [p["stabilized"] for p in d["points"]]
        stab_text = "-" if stab[0] is None else f"{sum(stab)}/{len(stab)} values"
        lines.append(f"{d['original'] + ' -> ' + d['target']:<34}{d['fitted_order']:>7.3f}"
                     f"{d['expected_order']:>6}"
                     f"{(d['parameter'] + ' = ' + format(le, '.3g') + ' m') if le else 'not reached':>25}"
                     f"{stab_text:>24}")
    return "\n".join(lines)
