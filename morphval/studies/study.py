"""Parameter-growth studies: as R or L1 grows, how fast does a system's MuJoCo
trajectory become its target's, and how large is large enough?

At each growth value P the MuJoCo model of the original (``System.grow``) and
the MuJoCo model of the target (at ``System.target_params``) start from the
same dimensionless state (the target's coordinates, mapped to the original's
by ``target_signs``) and run

* open loop (zero input) over ``OPEN_HORIZON`` units of dimensionless time,
  short enough that the pendulums have not fallen far; the error is the
  largest difference of the dimensionless coordinates over the run, and the
  final-state error that at its end;
* closed loop (where the thesis has a controller) with the original's law in
  its dimensionless form at P and the morphed law on the target, over
  ``CLOSED_HORIZONS``; reported are the trajectory error and whether the
  original stabilized (every coordinate within ``STABLE_BAND`` of the goal
  over the last fifth of the run).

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
from ..sim.simulate import simulate
from ..systems import SYSTEMS, System

OPEN_HORIZON = 2.0
STABLE_BAND = 0.05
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
    coords = SYSTEMS[SYSTEMS[original].target].dimensionless_coordinates
    q0 = tuple(0.1 if c.startswith("theta") else 1.0 for c in coords)
    return q0, (0.0,) * len(coords)


def closed_loop_laws(base: System, original: System, family: str):
    """(the original's dimensionless law at P, the morphed law on the target), or None.

    The dimensionless gains are held at the base system's as P grows (the
    thesis's morphing keeps the dimensionless law's constants; holding the
    dimensional gains instead would send e.g. the two-link's K_1n ~ 1/L1^2 to 0).
    """
    from controllers import controlled_lagrangian as cl
    from controllers import pendubot_ida_pbc as ida
    from controllers import two_link_robust as robust

    if base.name == "rotary_pendulum":
        return (cl.RotaryPendulumCL(original, "dimensionless", cl.ROTARY_GAINS),
                cl.RotaryPendulumCL(base, "morphed", cl.ROTARY_GAINS))
    if base.name == "pendubot":
        gains = ida.dimensionless_gains(base.params)
        return (ida.IdaPbcDimensionless(original.dimensionless_groups(), gains),
                ida.IdaPbcMorphed(base.cart_mass_ratio(family), gains))
    if base.name == "two_link":
        gains = robust.RobustGainsN.from_full(base.params, robust.RobustGains())
        return (robust.RobustDimensionless(original, gains),
                robust.RobustMorphed(base, gains, family=family))
    return None


#: closed-loop horizons in dimensionless time, long enough for the thesis's laws
#: to settle (rotary pendulum ~40 s = 270 t/gamma; two-link morphed ~70 s = 220)
CLOSED_HORIZONS = {"rotary_pendulum": 300.0, "pendubot": 60.0, "two_link": 250.0}


def _stabilized(traj, goal) -> bool:
    if traj.diverged:
        return False
    err = np.max(np.abs(traj.q - goal), axis=1)
    tail = traj.t >= traj.t[-1] * 0.8
    return bool(np.all(err[tail] <= STABLE_BAND))


@functools.lru_cache(maxsize=4)
def _target_runs(spec: StudySpec):
    """The target's open-loop and closed-loop runs: the same at every growth value,
    so each process computes them once per study."""
    base = SYSTEMS[spec.original]()
    target_system = SYSTEMS[base.target](base.target_params(spec.family))
    q0, qd0 = np.array(spec.q0), np.array(spec.qd0)
    open_loop = simulate(target_system, form="dimensionless", q0=q0, qd0=qd0,
                         duration=spec.open_horizon)
    laws = closed_loop_laws(base, base, spec.family) if spec.closed_loop else None
    closed = (simulate(base, form="morphed", controller=laws[1], q0=q0, qd0=qd0,
                       duration=spec.closed_horizon, family=spec.family) if laws else None)
    return open_loop, closed


def run_point(spec: StudySpec, value: float) -> dict:
    """One growth value: open-loop and closed-loop errors (see module docstring)."""
    base = SYSTEMS[spec.original]()
    original = base.grow(value, spec.family)
    D = np.array(base.target_signs, float)
    q0, qd0 = np.array(spec.q0), np.array(spec.qd0)
    point = {"value": float(value), "open_loop_error": None, "final_state_error": None,
             "closed_loop_error": None, "stabilized": None, "status": "ok", "cause": None}
    a = simulate(original, form="dimensionless", q0=D * q0, qd0=D * qd0, duration=spec.open_horizon)
    b, d = _target_runs(spec)
    if a.diverged or b.diverged:
        point.update(status="diverged", cause=a.cause or b.cause)
        return point
    n = min(len(a.t), len(b.t))
    err = np.max(np.abs(a.q[:n] * D - b.q[:n]), axis=1)
    point.update(open_loop_error=float(np.max(err)), final_state_error=float(err[-1]))
    laws = closed_loop_laws(base, original, spec.family) if spec.closed_loop else None
    if laws:
        c = simulate(original, form="dimensionless", controller=laws[0], q0=D * q0, qd0=D * qd0,
                     duration=spec.closed_horizon)
        n = min(len(c.t), len(d.t))
        point["closed_loop_error"] = float(np.max(np.abs(c.q[:n] * D - d.q[:n])))
        point["stabilized"] = _stabilized(c, np.zeros(len(q0)))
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
    cls = SYSTEMS[original]
    if cls.target is None:
        raise ValueError(f"{original} does not morph; morphing systems: "
                         f"{', '.join(n for n, c in SYSTEMS.items() if c.target)}")
    base = cls()
    family = base.family(family)
    values = sorted(float(v) for v in (values if values is not None else morph.default_values(base)))
    if len(values) < 2 or values[0] <= 0:
        raise ValueError("a study needs at least two positive growth values")
    dq0, dqd0 = default_state(original)
    spec = StudySpec(original, family, tuple(values), tuple(q0 or dq0), tuple(qd0 or dqd0),
                     closed_horizon=closed_horizon or CLOSED_HORIZONS.get(original, 60.0),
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
    cls = SYSTEMS[spec.original]
    good = [p for p in points if p["open_loop_error"]]
    order = (morph.fit_order([p["value"] for p in good], [p["open_loop_error"] for p in good])
             if len(good) >= 2 else float("nan"))
    expected = cls.expected_order[spec.family]
    below = [p["value"] for p in points
             if p["open_loop_error"] is not None and p["open_loop_error"] < tolerance]
    return {"original": spec.original, "target": cls.target, "parameter": cls.growth_parameter,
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
