"""Transfer: a law designed on the target, carried to the original at any size.

The reverse of the growth studies' question: an engineer holds a law for the target (the
cart-pole, the ball and beam) and a real original (a rotary pendulum, a pendubot, a ball
on an arc) of a given size. The target's law in its dimensionless form,
u_N = law_t(t, q_t, q_t') in the target's dimensionless coordinates (a registered law of
the target, ``lqr`` or one a ``--system-file`` registers, built by ``controllers.make`` on
the target at the limit, ``System.target_system``; or any callable, e.g. a dm_env policy
through ``from_policy``), is carried to the original grown to P through the scaling: the
original's dimensionless state maps to the target's by D = diag(target_signs)
(``System.to_target``), the inputs u_N are the target's as they are (``envs``: tested),
and MuJoCo applies ``Scaling.input_back`` of them. Per growth value a point reports

* ``stabilized``: the one judgement (``verdict.stabilized``), in the target's
  dimensionless coordinates, over ``horizon`` (t/gamma) from the studies' start
  (``study.default_state``), as ``morphval study`` judges its closed loops;
* ``distance``: max over the run of max |q_t(original) - q_t(target)|, the original's
  closed loop from the target's own closed loop under the same law and start, in the
  target's dimensionless coordinates (null for a run that did not end ``ok``);
* ``settling_time`` [s]: when the original's error to the goal last leaves the 2 % band
  (``verdict.settling_time``) times its gamma (null where it did not stabilize);
* ``peak_input``: max |u| over the run per input of the original, in SI (N m, N).

``fitted_order`` is ``morph.fit_order`` of the distances of the values that stabilized
(null with ``order_reason`` where fewer than three have one or they span less than a
decade: the distance of a loop that failed, bounded or not, is no agreement); it is the
morph's order (``expected_order``): the closed loops' vector fields differ by the
morph's leading terms. ``large_enough`` is the smallest sampled value from which the
law stabilizes and its distance stays below ``tolerance`` at every larger sampled value
(``study.large_enough``'s rule and ``bound``), null with ``large_enough_reason`` where
the largest value fails. With ``corrected`` the same runs are made with the corrected
law (``studies.corrected``: u = u_t + epsilon u1 cancelling the morph's first-order
difference where the inputs reach it), reported under ``corrected`` with the same keys,
what the projection leaves and ``large_enough_ratio`` (uncorrected over corrected).

Points run in this process, or, with ``scheduler``, as Dask tasks
(``distributed.map_jobs``, as the growth studies do): the numbers are the same.
"""
from __future__ import annotations

import functools
import os
from dataclasses import dataclass

import numpy as np

import controllers

from .. import distributed
from ..checks import morph
from ..errors import InputError, choice, law as check_law, output_dir, real
from ..systems import lookup
from . import corrected as C
from . import pair
from . import verdict as V
from .lqr import HORIZON_TIME_CONSTANTS
from .study import DEFAULT_TOLERANCE, check_sweep, default_state, large_enough

#: the keys of one point (the contract's first five, then the run's own)
POINT_KEYS = ("value", "stabilized", "distance", "settling_time", "peak_input", "status",
              "cause")
#: the longest default horizon, t/gamma: a target law whose slowest mode is slower than
#: HORIZON_TIME_CONSTANTS / MAX_HORIZON is judged over this (and then may not settle)
MAX_HORIZON = 2000.0


@dataclass(frozen=True)
class TransferSpec:
    """What decides a transfer's numbers: the pair, the law (a name of the target's laws
    or a callable in its dimensionless coordinates), the start and the horizon."""

    original: str
    family: str
    controller: object
    q0: tuple
    qd0: tuple
    horizon: float

    def target_law(self):
        """The law on the target's dimensionless coordinates."""
        if callable(self.controller):
            return self.controller
        base = lookup(self.original)()
        return controllers.make(self.controller, base.target_system(self.family),
                                "dimensionless")


def from_policy(policy):
    """A dm_env policy, ``policy(observation) -> action`` on ``envs.load``'s observation
    (an OrderedDict ``position``, ``velocity`` in the target's dimensionless coordinates)
    and action (the target's u_N), as a law u(t, q, q'), evaluated at every MuJoCo step
    (the environment holds an action over its agent step)."""
    import collections

    def law(t, q, qd):
        return policy(collections.OrderedDict(position=np.asarray(q, float),
                                              velocity=np.asarray(qd, float)))

    law.name = getattr(policy, "name", None) or getattr(policy, "__name__", "policy")
    return law


@functools.lru_cache(maxsize=8)
def _target_run(spec: TransferSpec):
    """The target's own closed loop under the law: the same at every value."""
    base = lookup(spec.original)()
    return pair.run_target(base, spec.family, spec.q0, spec.qd0, spec.horizon,
                           spec.target_law())


def carried(spec: TransferSpec, original, corrected: bool = False):
    """The law on ``original`` (grown) in its dimensionless coordinates: the target's law
    through D, or its corrected form."""
    law_t = spec.target_law()
    if corrected:
        return C.CorrectedLaw(lookup(spec.original)(), spec.family, original, law_t)
    D = np.array(original.target_signs, float)

    def law(t, q, qd):
        return law_t(t, D * np.asarray(q, float), D * np.asarray(qd, float))

    law.name = getattr(law_t, "name", None) or "law"
    return law


def run_point(spec: TransferSpec, value: float, corrected: bool = False) -> dict:
    """One growth value's point (module docstring; keys ``POINT_KEYS``)."""
    original = lookup(spec.original)().grow(value, spec.family)
    run = pair.run_original(original, spec.q0, spec.qd0, spec.horizon,
                            carried(spec, original, corrected))
    target = _target_run(spec)
    q = run.in_target().q
    ok = run.status == "ok" and target.status == "ok"
    stable = V.stabilized(run.t, q, np.zeros(len(spec.q0)), diverged=run.status != "ok")
    n = min(len(q), len(target.q))
    si = run.dimensional()
    return {"value": float(value), "stabilized": stable,
            "distance": float(np.max(V.error_to_goal(q[:n], target.q[:n]))) if ok else None,
            "settling_time": V.settling_time(si.t, q, 0.0) if stable else None,
            "peak_input": np.max(np.abs(si.u), axis=0).tolist() if len(si.u) else None,
            "status": run.status if run.status != "ok" else target.status,
            "cause": run.cause or target.cause}


def _job(job):
    spec, value, corrected = job
    return run_point(spec, value, corrected)


# ---- arguments ------------------------------------------------------------------
def check_controller(base, controller):
    """The law's name among the target's laws (default: the target's own default law,
    else ``lqr``), or a callable u(t, q, q'); an InputError where the target has none."""
    target = base.target.name
    known = controllers.available(target)
    if controller is None:
        if not known:
            raise InputError("controller", f"the target {target} of {base.name} has no "
                                           f"control law to carry (none is registered)")
        return base.target.default_controller or "lqr"
    if callable(controller):
        return check_law("controller", controller)
    if not known:
        raise InputError("controller", f"the target {target} of {base.name} has no "
                                       f"control law to carry (none is registered)")
    return choice(f"controller (a law of the target {target})", controller, known)


def default_horizon(base, family: str, law) -> float:
    """HORIZON_TIME_CONSTANTS over the slowest rate of the target's closed loop at the
    goal (``pair.closed_loop_jacobian``), at least the system's ``closed_loop_horizon``
    and at most ``MAX_HORIZON`` (where the linearization is not stable: the latter)."""
    A = pair.closed_loop_jacobian(base, "morphed", law, family)
    rate = float(np.min(-np.linalg.eigvals(A).real))
    if not rate > HORIZON_TIME_CONSTANTS / MAX_HORIZON:
        return MAX_HORIZON
    return max(type(base).closed_loop_horizon, HORIZON_TIME_CONSTANTS / rate)


# ---- the study --------------------------------------------------------------------
def _summary(points, tolerance: float) -> dict:
    """``fitted_order`` (and ``order_reason``), ``large_enough`` (and its reason) of points."""
    good = [p for p in points if p["stabilized"] and p["distance"]]
    fit = morph.fit_order([p["value"] for p in good], [p["distance"] for p in good])
    reason = fit.reason and (f"{fit.reason} (over the {len(good)} of {len(points)} values "
                             f"stabilized, with a distance)")
    passes = [bool(p["stabilized"]) and p["distance"] is not None and p["distance"] < tolerance
              for p in points]
    found = large_enough(points, tolerance, passes)
    why = None
    if found["value"] is None:
        found, last = None, points[-1]
        why = ("the law stabilizes the original at no value" if not any(p["stabilized"]
                                                                         for p in points)
               else f"at the largest value {last['value']:.4g} the law "
                    + ("does not stabilize the original" if not last["stabilized"] else
                       f"tracks the target only to {last['distance']:.3g} > {tolerance:g}"))
    return {"points": points, "fitted_order": fit.order, "order_reason": reason,
            "large_enough": found, "large_enough_reason": why}


def _compute(jobs, scheduler, progress, cls) -> dict:
    """{job: point}: in this process, or on the Dask cluster at ``scheduler``."""
    out = {}

    def done(job, point):
        out[job] = point
        if progress:
            kind = " (corrected)" if job[2] else ""
            progress(f"  {cls.growth_parameter} = {job[1]:.4g}{kind}: {describe(point)}")

    if scheduler is None:
        for job in jobs:
            done(job, _job(job))
    else:
        distributed.map_jobs(_job, jobs, scheduler, done, systems=[cls])
    return out


def transfer(original: str, *, controller=None, family: str | None = None, values=None,
             corrected: bool = False, tolerance: float = DEFAULT_TOLERANCE,
             horizon: float | None = None, scheduler: str | None = None,
             progress=None) -> dict:
    """The target's law carried to ``original`` at each growth value (module docstring);
    the JSON document of ``morphval transfer``.

    ``controller``: a law of the target (its name; default the target's default law, else
    ``lqr``) or a callable u_N(t, q, q') in the target's dimensionless coordinates (e.g.
    ``from_policy(policy)``); ``values`` [m]: at least two, distinct, positive (default
    ``morph.default_values``); ``corrected``: also run the corrected law;
    ``tolerance``: the distance "large enough" must keep below (default 1e-2);
    ``horizon``: t/gamma (default ``default_horizon``); ``scheduler``: a Dask scheduler's
    address or ``"local"`` (None: this process); ``progress``: called with a line per
    point. Every argument is checked first (``errors.InputError``).

    Keys: ``system``, ``target``, ``controller``, ``parameter``, ``parameter_unit``,
    ``family``, ``expected_order``, ``tolerance``, ``q0``, ``qd0``, ``horizon``,
    ``inputs`` (the original's, the order of ``peak_input``), ``input_units``,
    ``target_run`` (the target's own ``stabilized``, ``settling_time`` [s] and
    ``peak_input`` in its SI), ``points`` (``POINT_KEYS``), ``fitted_order``,
    ``order_reason``, ``large_enough`` ({``tolerance``, ``value``, ``bound``} or null),
    ``large_enough_reason``, ``corrected`` (null, or the same for the corrected law with
    ``diagnosis`` per value (``corrected.diagnose``), ``failure`` and
    ``large_enough_ratio``)."""
    base, family, values = check_sweep("original", original, family, values)
    law_name = check_controller(base, controller)
    if not isinstance(corrected, (bool, np.bool_)):
        raise InputError("corrected", f"must be True or False, got {corrected!r}")
    tolerance = real("tolerance", tolerance, lo=0.0, lo_open=True)
    if horizon is not None:
        horizon = real("horizon", horizon, lo=0.0, lo_open=True, hi=1e5)
    if scheduler is not None:
        distributed.check(scheduler)
    if progress is not None and not callable(progress):
        raise InputError("progress", f"must be a function of one line of text or None, "
                                     f"got {progress!r}")
    q0, qd0 = default_state(base.name)
    probe = TransferSpec(base.name, family, law_name, q0, qd0, 1.0)
    if horizon is None:
        horizon = default_horizon(base, family, probe.target_law())
    spec = TransferSpec(base.name, family, law_name, q0, qd0, float(horizon))
    cls = type(base)
    jobs = [(spec, v, False) for v in values] + [(spec, v, True) for v in values if corrected]
    points = _compute(jobs, scheduler, progress, cls)
    doc = _document(spec, base, values, tolerance, points)
    if corrected:
        doc["corrected"] = _corrected(spec, base, values, tolerance, points, doc)
    return doc


def _document(spec, base, values, tolerance, points) -> dict:
    cls = type(base)
    target = _target_run(spec)
    stable = V.stabilized(target.t, target.q, np.zeros(len(spec.q0)),
                          diverged=target.status != "ok")
    si = target.dimensional()
    units = _input_units(base)
    name = spec.controller if isinstance(spec.controller, str) else (
        getattr(spec.controller, "name", None) or getattr(spec.controller, "__name__", "callable"))
    doc = {"system": base.name, "target": cls.target.name, "controller": name,
           "parameter": cls.growth_parameter,
           "parameter_unit": cls.Params.describe()[cls.growth_parameter]["unit"],
           "family": spec.family, "expected_order": base.growth_family(spec.family).expected_order,
           "tolerance": tolerance, "q0": list(spec.q0), "qd0": list(spec.qd0),
           "horizon": spec.horizon, "inputs": list(base.inputs), "input_units": units,
           "target_run": {"stabilized": stable,
                          "settling_time": V.settling_time(si.t, target.q, 0.0) if stable
                          else None,
                          "peak_input": np.max(np.abs(si.u), axis=0).tolist()}}
    doc.update(_summary([points[(spec, v, False)] for v in values], tolerance))
    doc["corrected"] = None
    return doc


def _input_units(base) -> list[str]:
    """N for an input that acts on a slide, N m on a hinge (the system's own B)."""
    from ..output.figures import coordinate_units

    units = coordinate_units(base)
    B = np.asarray(base.equations("full").input_matrix(), float)
    return ["N" if units[int(np.argmax(np.abs(B[:, j])))] == "m" else "N m"
            for j in range(B.shape[1])]


def _corrected(spec, base, values, tolerance, points, doc) -> dict:
    """The corrected law's summary, with what the projection leaves at each value."""
    out = _summary([points[(spec, v, True)] for v in values], tolerance)
    target = _target_run(spec)
    diagnoses = []
    for v in values:
        law = carried(spec, base.grow(v, spec.family), corrected=True)
        diagnoses.append({"value": float(v), **C.diagnose(law, target.q, target.qd, target.u)})
    failures = sorted({d["failure"] for d in diagnoses if d["failure"]})
    before, after = doc["large_enough"], out["large_enough"]
    out.update({"diagnosis": diagnoses, "failure": "; ".join(failures) or None,
                "remaining": max((d["remaining"] for d in diagnoses
                                  if d["remaining"] is not None), default=None),
                "remaining_reason": diagnoses[0]["remaining_reason"],
                "large_enough_ratio": (before["value"] / after["value"] if before and after
                                       else None)})
    return out


def describe(point: dict) -> str:
    """One point in words, for progress lines."""
    d = point["distance"]
    text = (f"distance {d:.3e}, " if d is not None else "no distance, ") + \
        ("stabilized" if point["stabilized"] else "not stabilized")
    return text + (f" ({point['status']}: {point['cause']})" if point["status"] != "ok" else "")


def write(doc: dict, out: str) -> list[str]:
    """The document as ``transfer_<system>_<family>.json`` in ``out``, its table beside it
    and its plot (``output.transfer_view``); returns the paths written."""
    from ..output import transfer_view
    from .store import write_json_atomic, write_text_atomic

    out = output_dir("out", out)
    os.makedirs(out, exist_ok=True)
    stem = os.path.join(out, f"transfer_{doc['system']}_{doc['family']}")
    write_json_atomic(stem + ".json", doc)
    write_text_atomic(stem + ".txt", transfer_view.table(doc) + "\n")
    transfer_view.plot(doc, stem + ".png")
    return [stem + ".json", stem + ".txt", stem + ".png"]
