"""Basins of attraction as the system grows: where does a morphing law still stabilize?

The thesis asks (section 7.2) under what circumstances a control law will morph *and
produce desirable results*. A basin answers with a picture and a number. At each growth
value P the original (``System.grow``) runs the thesis's law in its dimensionless form at
P with the base's dimensionless gains held (``studies.pair.held_laws``), and the target
runs the morphed law, each from the same N x N initial states: a grid in the *target's*
dimensionless coordinates over its position-like coordinate (rho) and its angle (theta),
every other coordinate and every rate zero (the original's state is
``System.from_target`` of it, a sign per coordinate). One basin is one
``sim.batch.closed_loop`` of all its states (``mujoco.batch``, both cores).

A state is *stabilized* when its run ended ``ok`` and stayed within ``SETTLE_BAND`` (0.02)
of the goal over the last fifth of the horizon: the one judgement of ``studies.verdict``,
in the target's dimensionless coordinates (the original's differ from them only in sign,
and the goal is 0). Per value: the stabilized fraction, the fraction that ended ok, and
the distance to the target's basin, **1 - IoU** = 1 - |A & B| / |A | B| of the
stabilized sets A (the original's) and B (the target's) on the common grid: 0 for the
same set, 1 for disjoint sets or one empty beside one that is not; two empty sets agree
(0). ``fitted_order`` is ``morph.fit_order`` of the distance against P over the values
whose distance is > 0 (null, with ``order_reason``, where no order can be trusted: a
basin equal to the target's has no order to fit). A basin's map is kept as text, one
string per grid row (the angle, lowest first), one character per state (the position, lowest first): ``LEGEND``.

Mirroring: a mirror-symmetric mechanism under a law odd about the upright goal has an odd
closed loop, f(-x) = -f(x), and (-q, -q') runs as the mirror image of (q, q') with the
same verdict. Where the box is symmetric about the goal and ``odd`` holds (checked at 8
random states and two times on the analytic equations, which the cross-check holds to
MuJoCo's at 1e-12; the thesis's three laws and systems are odd to 8e-15), only half the
states run: the map is bitwise the full run's (``tests/test_basin.py``), at half the cost.

The defaults are each system's own ``System.basin`` (``systems.base.BasinSettings``),
declared with their measurements in the system's module (rotary_pendulum, pendubot,
two_link); a system that declares none gets the ``BasinSettings`` defaults: +-5 reference
lengths and +-1.5 rad, its ``closed_loop_horizon``, its models' timestep and 10^0.5 to
10^2.5 reference lengths.

**Empty basins.** Where neither the original nor the target stabilized any state the
stabilized sets are both empty and 1 - IoU is 0/0: the distance is null with its reason
(``EMPTY``), never 0, for two empty basins are no agreement. A run in which no state of
any basin ended ok (every one diverged or left its model's validity) says so
(``ended_ok`` false; ``morphval basin`` exits 1).

**The timestep's bar.** The batch holds the law over each MuJoCo step of the models'
RK4, whose stability region reaches h |lambda| = 2.785 on the negative real axis (2 sqrt 2
on the imaginary): a step h (in t/gamma) beyond ``RK4_BOUND`` / omega, omega the fastest
rate of the closed loop, amplifies that mode whatever the law. omega is the largest
|eigenvalue| of the closed loop's Jacobian at the goal (``pair.closed_loop_jacobian``,
the law on the form's equations), over the target and every growth value, and at least 1:
the natural frequency sqrt(g/l) of the pendulum, which is 1 per t/gamma (gamma =
sqrt(l/g)). A timestep above the bar is refused before any run (``errors.InputError``:
``basin rotary_pendulum --timestep 1`` is 6.75 t/gamma, the bar 0.41 s). The bar is
necessary, not sufficient: the measured defaults sit well below it (the rotary
pendulum's 30 ms is 0.20 t/gamma against its 2.785; the pendubot's 5 ms is 0.022 t/gamma,
h omega = 1.3 with omega = 57 on the morphed law, and 10 ms, h omega = 2.5, passes the
bar but changes verdicts), and a step below it can still change verdicts.
"""
from __future__ import annotations

import collections
import dataclasses
import math
import os
import time
from dataclasses import dataclass

import numpy as np

from .. import progress as progress_bars
from ..checks import morph
from ..errors import InputError, choice, integer, jsonable, output_dir, real
from ..sim import batch
from ..sim.simulate import INTEGRATORS, STATE_LIMIT
from ..systems import SYSTEMS, BasinSettings, lookup, morphing
from . import pair, store
from . import verdict as V
from .study import check_values
from .. import distributed

#: one character per initial state in a basin's map (a JSON string per grid row)
STABILIZED, UNSETTLED, DIVERGED, INVALID = "s", "o", "d", "i"
LEGEND = {STABILIZED: "stabilized (ended ok, within the settle band over the last fifth)",
          UNSETTLED: "ended ok but not settled within the horizon",
          DIVERGED: "diverged", INVALID: "invalid (left its model's validity)"}
#: the most states per axis (10^6 states per value)
MAX_GRID = 1000
#: default number of growth values
DEFAULT_VALUES = 10
#: the keys of one point (the first three are the contract)
POINT_KEYS = ("value", "stabilized_fraction", "distance_to_target", "distance_reason",
              "ok_fraction", "causes", "mirrored", "runs", "seconds", "basin")
DISTANCE = ("1 - IoU: 1 - |A & B| / |A | B| of the sets A, B of stabilized initial states "
            "on the common grid (null when both are empty: no basin to compare)")
#: the reason of a null distance
EMPTY = ("no state stabilized on either side (the original's basin and the target's are "
         "both empty): 1 - IoU is 0/0, no agreement")
#: RK4's stability bound h |lambda| on the negative real axis (module docstring)
RK4_BOUND = 2.785
#: a closed loop counts as odd (the mirrored state's verdict is the state's) when
#: |f(-x) + f(x)| <= ODD_TOLERANCE max(1, |f(x)|) at ODD_STATES random states and two
#: times: the thesis's systems and laws are odd to 8e-15 (measured)
ODD_TOLERANCE, ODD_STATES = 1e-9, 8


@dataclass(frozen=True)
class BasinSpec:
    """Everything that decides one basin's numbers (picklable: a Dask job carries it)."""

    system: str
    family: str
    controller: str
    axes: tuple          # indices of the two gridded coordinates (position-like, angle)
    ranges: tuple        # ((lo, hi), (lo, hi)) of those coordinates
    grid: int
    horizon: float
    timestep: float | None
    mirror: bool = True  # run half the grid where the closed loop is odd (``odd``)
    integrator: str | None = None  # MuJoCo's (None: the models' own, RK4)


def _axes(coords) -> tuple[int, int]:
    """The target's position-like coordinate (``rho`` or ``*_n``) and its first angle."""
    lengths = [i for i, c in enumerate(coords) if c == "rho" or c.endswith("_n")]
    angles = [i for i in range(len(coords)) if i not in lengths]
    if not lengths or not angles:
        raise InputError("system", f"a basin needs a position-like and an angle coordinate, "
                                   f"the target has {coords}")
    return lengths[0], angles[0]


def initial_states(spec: BasinSpec) -> tuple[np.ndarray, np.ndarray]:
    """The grid's (q0, qd0) rows in the target's dimensionless coordinates, rates zero:
    row k = i * grid + j is the angle's i-th value and the position's j-th (the maps'
    rows are the angle, lowest first; their characters the position, lowest first)."""
    coords = lookup(spec.system).target.dimensionless_coordinates
    (a, b), ((a_lo, a_hi), (b_lo, b_hi)) = spec.axes, spec.ranges
    pos, ang = np.meshgrid(np.linspace(a_lo, a_hi, spec.grid), np.linspace(b_lo, b_hi, spec.grid))
    q = np.zeros((spec.grid ** 2, len(coords)))
    q[:, a], q[:, b] = pos.ravel(), ang.ravel()
    return q, np.zeros_like(q)


def _closed_loops(spec: BasinSpec, value: float | None):
    """(system, form, law) of the original grown to ``value`` (None: the target)."""
    base = lookup(spec.system)()
    original = base if value is None else base.grow(value, spec.family)
    laws = pair.held_laws(spec.controller, base, original, spec.family)
    return (base, "morphed", laws[1]) if value is None else (original, "dimensionless", laws[0])


def odd(spec: BasinSpec, value: float | None, seed: int = 0) -> bool:
    """Whether the closed loop (the law on the form's equations) is odd, f(-x) = -f(x),
    at ``ODD_STATES`` random states of the grid's box (and random rates) and two times:
    then the state (-q, -q') runs as the mirror image of (q, q') and shares its verdict.
    A mirror-symmetric mechanism under a law that is odd about an upright goal is; the
    check is on the analytic equations, which the cross-check holds MuJoCo's to 1e-12."""
    system, form, law = _closed_loops(spec, value)
    eq = system.equations(form)
    rng = np.random.default_rng(seed)
    (lo_a, hi_a), (lo_b, hi_b) = spec.ranges
    scale = np.zeros(len(system.coordinates))
    scale[list(spec.axes)] = max(abs(lo_a), abs(hi_a)), max(abs(lo_b), abs(hi_b))
    scale[scale == 0] = 1.0
    with np.errstate(all="ignore"):
        for k in range(ODD_STATES):
            q = rng.uniform(-1, 1, len(scale)) * scale
            qd = rng.uniform(-1, 1, len(scale))
            t = 0.0 if k % 2 == 0 else 1.3
            try:
                u, v = np.atleast_1d(law(t, q, qd)), np.atleast_1d(law(t, -q, -qd))
                a, b = eq.accelerations(q, qd, u), eq.accelerations(-q, -qd, v)
            except (ArithmeticError, ValueError):  # a singular state: look at another
                continue
            f, g = np.concatenate([u, a]), np.concatenate([v, b])
            if not (np.all(np.isfinite(f)) and np.all(np.isfinite(g))):
                continue
            if np.max(np.abs(f + g)) > ODD_TOLERANCE * max(1.0, float(np.max(np.abs(f)))):
                return False
    return True


def _symmetric_box(ranges) -> bool:
    return all(lo == -hi for lo, hi in ranges)


def run_value(spec: BasinSpec, value: float | None) -> dict:
    """One basin: the original grown to ``value`` under its dimensionless law with the
    base's dimensionless gains held (``value`` None: the target under the morphed law)
    from every grid state; its map (``LEGEND``), fractions, causes and wall time. With
    ``spec.mirror``, a box symmetric about the goal and an ``odd`` closed loop, only the
    first half of the states run (row-major; state k mirrors state N^2 - 1 - k)."""
    start = time.perf_counter()
    system, form, law = _closed_loops(spec, value)
    q0, qd0 = initial_states(spec)
    n_all = len(q0)
    mirrored = spec.mirror and _symmetric_box(spec.ranges) and odd(spec, value)
    run_n = (n_all + 1) // 2 if mirrored else n_all
    q, qd = q0[:run_n], qd0[:run_n]
    if form == "dimensionless":  # the original's state: a sign per coordinate
        q, qd = system.from_target(q, qd)
    run = batch.closed_loop(system, law, q, qd, spec.horizon, form=form,
                            family=spec.family if form == "morphed" else None,
                            record=False, goal=np.zeros(q0.shape[1]), tail=V.SETTLE_WINDOW,
                            timestep=spec.timestep, integrator=spec.integrator)
    codes = np.full(run_n, UNSETTLED)
    codes[V.settled(run.t, run.goal_error, diverged=run.status != "ok")] = STABILIZED
    codes[run.status == "diverged"] = DIVERGED
    codes[run.status == "invalid"] = INVALID
    causes = collections.Counter(c.rsplit(" at t = ", 1)[0] for c in run.cause if c)
    if mirrored:
        codes = np.concatenate([codes, codes[:n_all - run_n][::-1]])
        causes = collections.Counter({k: 2 * c for k, c in causes.items()})
        if n_all % 2:  # the centre state mirrors itself: counted once
            centre = run.cause[run_n - 1]
            if centre:
                causes[centre.rsplit(" at t = ", 1)[0]] -= 1
    n = spec.grid
    return {"value": None if value is None else float(value),
            "stabilized_fraction": float(np.mean(codes == STABILIZED)),
            "ok_fraction": float(np.mean((codes == STABILIZED) | (codes == UNSETTLED))),
            "causes": {k: c for k, c in causes.most_common() if c > 0},
            "mirrored": bool(mirrored), "runs": int(run_n),
            "seconds": time.perf_counter() - start,
            "basin": ["".join(codes[i * n:(i + 1) * n]) for i in range(n)]}


def _job(job):
    """A Dask task (module level: pickled to the workers)."""
    return run_value(*job)


def stabilized_set(basin_rows) -> np.ndarray:
    """The map's stabilized states as a boolean array (angle rows, position columns)."""
    return np.array([[c == STABILIZED for c in row] for row in basin_rows], bool)


def distance(a, b) -> float | None:
    """``DISTANCE`` between two maps (or boolean arrays) on one grid; None where both
    stabilized sets are empty (``EMPTY``)."""
    a = a if isinstance(a, np.ndarray) else stabilized_set(a)
    b = b if isinstance(b, np.ndarray) else stabilized_set(b)
    union = np.count_nonzero(a | b)
    return None if union == 0 else 1.0 - np.count_nonzero(a & b) / union


def fitted_order(points) -> morph.Order:
    """morph.fit_order over the points with distance > 0."""
    good = [p for p in points if (p["distance_to_target"] or 0.0) > 0]
    fit = morph.fit_order([p["value"] for p in good], [p["distance_to_target"] for p in good])
    if fit.order is None:
        return morph.Order(None, f"{fit.reason} (over the {len(good)} of {len(points)} values "
                                 f"with distance > 0)")
    return morph.Order(0.0 if abs(fit.order) < 1e-12 else fit.order, None)  # not -0.000


# ---- arguments --------------------------------------------------------------
def defaults(system: str) -> BasinSettings:
    """The basin settings ``system`` declares (``System.basin``), a horizon left None
    being its ``closed_loop_horizon``."""
    cls = lookup(system)
    d = cls.basin
    return d if d.horizon is not None else dataclasses.replace(d, horizon=cls.closed_loop_horizon)


def fastest_rate(spec: BasinSpec, values) -> tuple[float, str]:
    """(omega, where): the largest |eigenvalue| [per t/gamma] of the closed loop's Jacobian
    at the goal over the target and every growth value, at least 1 (the natural
    frequency sqrt(g/l) in t/gamma); a closed loop whose law cannot be linearized at the
    goal (singular, non-finite) counts as the natural frequency."""
    best, where = 1.0, "the natural frequency sqrt(g/l)"
    name = lookup(spec.system).growth_parameter
    for value in [None] + list(values):
        system, form, law = _closed_loops(spec, value)
        family = spec.family if value is None else None
        try:
            J = pair.closed_loop_jacobian(system, form, law, family)
            rate = float(np.max(np.abs(np.linalg.eigvals(J))))
        except (ArithmeticError, ValueError, np.linalg.LinAlgError):
            continue
        if math.isfinite(rate) and rate > best:
            best = rate
            where = ("the closed loop's fastest mode on the target" if value is None
                     else f"the closed loop's fastest mode at {name} = {value:.4g}")
    return best, where


def check_timestep(spec: BasinSpec, base, values) -> None:
    """An InputError where the models' timestep h exceeds the bar ``RK4_BOUND`` / omega
    (module docstring), omega from ``fastest_rate``, before any basin runs."""
    dt = spec.timestep if spec.timestep is not None else _model_timestep(base)
    gamma = base.scaling().gamma
    omega, where = fastest_rate(spec, values)
    h = dt / gamma
    if h * omega > RK4_BOUND:
        raise InputError("timestep", f"{dt:g} s is {h:.3g} t/gamma (gamma = sqrt(l/g) = "
                         f"{gamma:.4g} s), h omega = {h * omega:.3g} with omega = {omega:.3g} "
                         f"per t/gamma ({where}): beyond h omega = {RK4_BOUND} the models' RK4 "
                         f"step amplifies that mode; at most {RK4_BOUND * gamma / omega:.3g} s")


def _ranges(ranges) -> tuple:
    """((lo, hi), (lo, hi)): finite, lo < hi, magnitudes within the state limit."""
    try:
        pairs = [tuple(r) for r in ranges]
    except TypeError:
        pairs = []
    if len(pairs) != 2 or any(len(r) != 2 for r in pairs):
        raise InputError("ranges", f"must be ((lo, hi), (lo, hi)) of the position and the "
                                   f"angle, got {ranges!r}")
    out = []
    for i, (lo, hi) in enumerate(pairs):
        lo = real(f"ranges[{i}][0]", lo, lo=-STATE_LIMIT, hi=STATE_LIMIT)
        hi = real(f"ranges[{i}][1]", hi, lo=-STATE_LIMIT, hi=STATE_LIMIT)
        if not lo < hi:
            raise InputError(f"ranges[{i}]", f"must have lo < hi, got ({lo:g}, {hi:g})")
        out.append((lo, hi))
    return tuple(out)


def _spec(system, family, controller, grid, horizon, timestep, ranges,
          mirror, integrator=None) -> tuple[BasinSpec, object]:
    if not isinstance(system, str) or system not in SYSTEMS:
        choice("system", system, list(SYSTEMS))
    cls = lookup(system)
    if cls.target is None:
        raise InputError("system", f"must be a system that morphs ({', '.join(morphing())}), "
                                   f"got {system!r}")
    base = cls()
    if family is not None:
        family = choice("family", family, cls.family_names())
    family = base.family(family)
    if controller is not None and not isinstance(controller, str):
        raise InputError("controller", f"must be a control law's name, got {controller!r}")
    laws = pair.held_laws(controller, base, base, family)  # InputError: no such law
    d = defaults(system)
    grid = d.grid if grid is None else integer("grid", grid, lo=2, hi=MAX_GRID)
    horizon = d.horizon if horizon is None else real("horizon", horizon, lo=0.0, lo_open=True)
    timestep = (d.timestep if timestep is None
                else real("timestep", timestep, lo=1e-5, hi=1.0))
    ranges = d.ranges if ranges is None else _ranges(ranges)
    if not isinstance(mirror, (bool, np.bool_)):
        raise InputError("mirror", f"must be True or False, got {mirror!r}")
    if integrator is not None:
        choice("integrator", integrator, INTEGRATORS)
    axes = _axes(cls.target.dimensionless_coordinates)
    return BasinSpec(system, family, laws[0].name, axes, ranges, grid, horizon, timestep,
                     bool(mirror), integrator), base


def basin(system: str, *, values=None, grid: int | None = None, controller: str | None = None,
          family: str | None = None, horizon: float | None = None,
          timestep: float | None = None, ranges=None, mirror: bool = True,
          out: str | None = None, scheduler: str | None = None, progress=None,
          integrator: str | None = None) -> dict:
    """The basins of ``system`` at each growth value and of its target; the JSON document
    of ``morphval basin`` (module docstring).

    ``values``: growth values [m] (default: the system's, ``System.basin``), positive, finite,
    distinct; ``grid``: states per axis, 2 to ``MAX_GRID`` (default: the system's);
    ``controller``: a law registered for the system with dimensionless and morphed forms
    (default: the system's); ``horizon``: t/gamma (> 0); ``timestep``: the models'
    timestep [s], 1e-5 to 1; ``integrator``: MuJoCo's (None: the models' own, RK4; the
    timestep's bar is RK4's whichever runs); ``ranges``: ((lo, hi), (lo, hi)) of the target's position
    and angle; ``mirror``: run half the states where the closed loop is odd and the box
    symmetric; ``out``: a folder for ``<system>_<family>_basin.json`` and ``.png`` (None:
    nothing written); ``scheduler``: a Dask scheduler's address or ``"local"``, where the
    basins run (``morphval.distributed.map_jobs``; None: here, each basin on both cores);
    ``progress``: called with one line per basin (default: ``morphval.progress.note``).
    A tqdm bar counts the basins. Bad input: ``errors.InputError``, before any work."""
    spec, base = _spec(system, family, controller, grid, horizon, timestep, ranges, mirror,
                       integrator)
    d = defaults(system)
    if values is None:
        values = list(base.reference() * np.logspace(*d.decades, DEFAULT_VALUES))
    values = check_values("values", values, base, spec.family, least=1)
    check_timestep(spec, base, values)
    if out is not None:
        out = output_dir("out", out)
    if progress is not None and not callable(progress):
        raise InputError("progress", f"must be a function of one line of text or None, "
                                     f"got {progress!r}")
    cls = lookup(system)
    if scheduler is not None:
        distributed.check(scheduler)
    say = progress or progress_bars.note
    name, unit = cls.growth_parameter, _unit(cls)
    results = {}
    start = time.perf_counter()
    jobs = [(spec, None)] + [(spec, v) for v in values]
    with progress_bars.bar(total=len(jobs), desc=f"{system} basin", unit="basin") as bar:
        def done(job, result):
            results[job[1]] = result
            bar.update(1)
            label = (f"target {cls.target.name}" if job[1] is None
                     else f"{name} = {job[1]:.4g} {unit}")
            text = (f"  {label}: stabilized {100 * result['stabilized_fraction']:.1f} %, "
                    f"ended ok {100 * result['ok_fraction']:.1f} %")
            if job[1] is not None and None in results:
                text += f", 1 - IoU {_number(distance(result['basin'], results[None]['basin']))}"
            say(text + f" ({result['seconds']:.1f} s)")

        if scheduler is not None:
            distributed.map_jobs(_job, jobs, scheduler, done, systems=[cls])
        else:
            for job in jobs:
                done(job, _job(job))
    doc = summarize(spec, base, values, results, time.perf_counter() - start)
    if out is not None:
        os.makedirs(out, exist_ok=True)
        stem = os.path.join(out, f"{spec.system}_{spec.family}_basin")
        store.write_json_atomic(stem + ".json", doc)
        plot(doc, stem + ".png")
    return doc


def _unit(cls) -> str:
    return cls.Params.describe().get(cls.growth_parameter, {}).get("unit", "m")


def summarize(spec: BasinSpec, base, values, results: dict, seconds: float) -> dict:
    cls = lookup(spec.system)
    target = results[None]
    points = []
    for v in values:
        r = dict(results[v])
        r["distance_to_target"] = distance(r["basin"], target["basin"])
        r["distance_reason"] = EMPTY if r["distance_to_target"] is None else None
        points.append({k: r[k] for k in POINT_KEYS})
    coords = cls.target.dimensionless_coordinates
    dt = spec.timestep if spec.timestep is not None else _model_timestep(base)
    order = fitted_order(points)
    doc = {"system": spec.system, "target": cls.target.name, "controller": spec.controller,
           "family": spec.family, "parameter": cls.growth_parameter,
           "parameter_unit": _unit(cls), "reference_length": base.reference(),
           "coordinates": [coords[i] for i in spec.axes],
           "ranges": [list(r) for r in spec.ranges], "grid": spec.grid,
           "states": spec.grid ** 2, "horizon": spec.horizon, "timestep": dt,
           "integrator": spec.integrator,
           "timestep_dimensionless": dt / base.scaling().gamma,
           "settle_band": V.SETTLE_BAND, "settle_window": V.SETTLE_WINDOW,
           "distance": DISTANCE, "legend": LEGEND,
           "points": points, "target_fraction": target["stabilized_fraction"],
           "target_ok_fraction": target["ok_fraction"], "target_causes": target["causes"],
           "target_basin": target["basin"], "target_seconds": target["seconds"],
           "target_mirrored": target["mirrored"],
           "ended_ok": any(r["ok_fraction"] > 0 for r in results.values()),
           "fitted_order": order.order, "order_reason": order.reason, "seconds": seconds}
    return jsonable(doc)


def _model_timestep(system) -> float:
    """The timestep [s] of the system's generated joint model."""
    from ..sim.plant import compiled

    return float(compiled(system, "joint").opt.timestep)


# ---- output -----------------------------------------------------------------
def plot(doc: dict, path: str) -> None:
    """The basins side by side, one panel per growth value and the target's last."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from ..output.figures import dimensionless_label, save

    order = (STABILIZED, UNSETTLED, DIVERGED, INVALID)
    colors = ("#2ca02c", "#d9d9d9", "#d62728", "#ff9f1c")
    cmap = ListedColormap(colors)
    panels = [(f"{doc['parameter']} = {p['value']:.3g} {doc['parameter_unit']}", p["basin"],
               p["stabilized_fraction"], f", 1-IoU {_number(p['distance_to_target'], '.2g')}")
              for p in doc["points"]]
    panels.append((f"target {doc['target']}", doc["target_basin"], doc["target_fraction"], ""))
    cols = min(len(panels), 6)
    rows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.3 * cols, 2.4 * rows + 0.7), squeeze=False,
                             sharex=True, sharey=True)
    (x_lo, x_hi), (y_lo, y_hi) = doc["ranges"]
    hx, hy = (x_hi - x_lo) / (2 * (doc["grid"] - 1)), (y_hi - y_lo) / (2 * (doc["grid"] - 1))
    for ax in axes.ravel()[len(panels):]:
        ax.set_visible(False)
    for ax, (title, rows_, frac, dist) in zip(axes.ravel(), panels):
        image = np.array([[order.index(c) for c in row] for row in rows_])
        ax.imshow(image, cmap=cmap, vmin=-0.5, vmax=len(order) - 0.5, origin="lower",
                  extent=(x_lo - hx, x_hi + hx, y_lo - hy, y_hi + hy), aspect="auto", interpolation="nearest")
        sub = f"{100 * frac:.0f} % stabilized{dist}"
        ax.set_title(f"{title}\n{sub}", fontsize=8)
        ax.tick_params(labelsize=7)
    target = lookup(doc["target"])()
    x_label, y_label = (dimensionless_label(target, c) for c in doc["coordinates"])
    for ax in axes[-1]:
        ax.set_xlabel(x_label, fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel(y_label, fontsize=8)
    fig.legend(handles=[Patch(color=c, label=LEGEND[k].split(" (")[0])
                        for k, c in zip(order, colors)],
               loc="lower center", ncol=4, fontsize=7, frameon=False)
    fig.suptitle(f"{doc['system']} -> {doc['target']}: basins of {doc['controller']} "
                 f"({doc['family']}), rates 0, {doc['horizon']:g} t/gamma", fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    save(fig, path)


def table(doc: dict) -> str:
    """The basins' numbers as plain text."""
    (x_lo, x_hi), (y_lo, y_hi) = doc["ranges"]
    x, y = doc["coordinates"]
    head = f"{doc['parameter']} [{doc['parameter_unit']}]"
    lines = [f"{doc['system']} -> {doc['target']}: basins of {doc['controller']} "
             f"({doc['family']}), {doc['grid']}x{doc['grid']} states, {x} in [{x_lo:g}, "
             f"{x_hi:g}], {y} in [{y_lo:g}, {y_hi:g}], rates 0, {doc['horizon']:g} t/gamma",
             f"{head:>12}{'stabilized':>12}{'ended ok':>10}{'1 - IoU':>10}"]
    for p in doc["points"]:
        lines.append(f"{p['value']:>12.4g}{100 * p['stabilized_fraction']:>11.1f}%"
                     f"{100 * p['ok_fraction']:>9.1f}%{_number(p['distance_to_target']):>10}")
    lines.append(f"{'target':>12}{100 * doc['target_fraction']:>11.1f}%"
                 f"{100 * doc['target_ok_fraction']:>9.1f}%")
    if any(p["distance_to_target"] is None for p in doc["points"]):
        lines.append(f"1 - IoU -: {EMPTY}")
    if not doc["ended_ok"]:
        lines.append("nothing ended ok: every state of every basin diverged or left its "
                     "model's validity (causes in the JSON)")
    order = doc["fitted_order"]
    lines.append("fitted order of 1 - IoU: " + (f"- ({doc['order_reason']})"
                                                if order is None else f"{order:.3f}"))
    return "\n".join(lines)


def _number(x, spec: str = ".3g") -> str:
    """A distance as text: "-" for null."""
    return "-" if x is None else format(x, spec)
