"""LQR morphing: the thesis's question of section 7.2, "What effect does the morphing
process have on non-energy-based controllers?", for the LQR of ``controllers.lqr``.

At each growth value P (default: ``morph.default_values``) the original grown to P
runs the LQR of its dimensionless linearization with the base's dimensionless
weights held, the target the LQR of the morphed equations (the target's
dimensionless ones at the limit); the law is built by ``controllers.make`` and run
by the engine. A point reports

* ``gains``: K_n(P) of the original, in the target's dimensionless coordinates
  (K_n D with D = diag(target_signs) on coordinates and rates; the inputs u_N are
  the target's as they are), rows the inputs, columns ``state``;
* ``gain_distance``: max_ij |K_n(P) D - K_t| (max-abs), K_t = ``target_gains``;
  ``relative_gain_distance`` that over max |K_t|; ``linearization_distance`` the
  same max-abs distance of (D A D, D B_x) from the target's linearization;
* ``stabilized``: the original's MuJoCo closed loop from the studies' start
  (``study.default_state``, the target's dimensionless coordinates) over ``horizon``,
  judged as the studies judge (``verdict``, in the target's coordinates), with the
  run's ``status`` and ``cause``.

``fitted_order`` is minus the log-log slope of the gain distance (``morph.fit_order``);
``exact`` says the gains are the target's at every value to rounding (then the order
is null). Why the orders: K solves the Riccati equation, analytic in (A, B) where
(A, B) is stabilizable, so K(P) - K_t = O(|(A, B)(P) - (A_t, B_t)|): the gains
converge with the order of the *linear part* of the morph, not with the order of
the vector field (``expected_order``), which counts nonlinear terms too. The two
agree where the leading difference is linear in the state about the upright (the
ball and arc's G2 - sin(theta) = -rho cos(theta)/(k7 + 1); the arms' M11 - lim M11 =
2 k2 cos(q2), which is 2 k2 at q2 = 0); where every leading term is at least
quadratic (the rotary pendulums' k2^2 sin^2(theta), k2^2 sin cos rho'^2) the
linearization, and with it the LQR, is the target's at every R.

``linearization_agreement`` holds MuJoCo's linearization of the base (``mujoco_linearization``)
against the exact one the law is designed from (``controllers.lqr.linearize``).
"""
from __future__ import annotations

import mujoco
import numpy as np
from scipy.linalg import block_diag

import controllers
from controllers import lqr as law_lqr

from ..checks import morph
from ..errors import InputError
from ..sim.plant import compiled, reduction
from ..systems import System
from . import pair
from . import verdict as V
from .study import check_sweep, default_state

#: mjd_transitionFD's step. Worst agreement with the exact linearization over the
#: nine untied systems: 1.2e-10 at 1e-6; 3.4e-10 at 1e-5 and 1.7e-8 at 1e-4
#: (truncation, ~eps^2), 8.6e-10 at 1e-7 and 1.4e-8 at 1e-8 (rounding, ~1e-16/eps)
FD_EPS = 1e-6
#: MuJoCo's linearization against the exact one, relative to max|A| and max|B|:
#: measured worst 1.2e-10 (A, three_link) and 4.6e-12 (B: the point masses' 1e-12
#: inertia); 1e-8 leaves two decades, and a wrong term is O(1)
LINEARIZATION_RTOL = 1e-8
#: the same for a model with a tied joint (the rolling ball's spin): measured 9.3e-6
#: (ball_beam) and 2.9e-5 (ball_arc) in A, 2e-7 and 4e-7 in B, the same for eps from
#: 1e-4 to 1e-8. It is MuJoCo's soft joint equality, not the differencing: the error
#: scales with 1 - d (solimp d = 0.99 gives 100 times more), and d = 0.9999 is the
#: largest MuJoCo allows (mjMAXIMP)
TIED_RTOL = 1e-4
#: gains within this of the target's, relative to max|K_t|, are the target's to
#: rounding: measured 9.3e-13 (the rotary double pendulum; 0 for the rotary pendulum)
EXACT_RTOL = 1e-10
#: the closed-loop horizon, in time constants of the slowest closed-loop pole over the
#: target and every value: the start's error of ~1 decays below the 2 % band
#: (verdict.SETTLE_BAND) after ~4, so the judged last fifth starts at 8
HORIZON_TIME_CONSTANTS = 10.0


def mujoco_linearization(system: System, eps: float = FD_EPS):
    """Continuous-time (A, B_x) of ``system``'s joint model at its full-form equilibrium,
    from MuJoCo's own centred finite differences (``mjd_transitionFD``).

    mjd_transitionFD refuses RK4 (the models' integrator), so it differences one Euler
    step with implicit damping off: its velocity rows are exactly v+ = v + dt qacc(x, u),
    which divided by dt are the continuous Jacobians with no discretization error
    ((A_d - I)/dt is first order in dt only in the position rows, which are not used).
    MuJoCo's constraint solver (the tied spin), passive and actuator forces are in it.
    The state is reduced to the thesis's coordinates by qpos = J q, qvel = J q'
    (``sim.plant.reduction``), whose first n velocity rows are the coordinates'."""
    model = compiled(system, "joint")
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP
    data = mujoco.MjData(model)
    n, nv, dt = len(system.coordinates), model.nv, model.opt.timestep
    J = reduction(model, n)
    data.qpos[:] = J @ law_lqr.equilibrium(system, "full")
    mujoco.mj_forward(model, data)
    A, B = np.zeros((2 * nv, 2 * nv)), np.zeros((2 * nv, model.nu))
    mujoco.mjd_transitionFD(model, data, eps, True, A, B, None, None)
    velocity = slice(nv, nv + n)
    A_v = A[velocity] @ block_diag(J, J) - np.hstack([np.zeros((n, n)), np.eye(n)])
    return (np.vstack([np.hstack([np.zeros((n, n)), np.eye(n)]), A_v / dt]),
            np.vstack([np.zeros((n, model.nu)), B[velocity] / dt]))


def linearization_agreement(system: System) -> dict:
    """MuJoCo's linearization against the exact one, each relative to its max|.|."""
    A_mj, B_mj = mujoco_linearization(system)
    A, B = law_lqr.linearize(system, "full")
    tied = len(system.coordinates) < compiled(system, "joint").nv
    tolerance = TIED_RTOL if tied else LINEARIZATION_RTOL
    error_A = float(np.max(np.abs(A_mj - A)) / np.max(np.abs(A)))
    error_B = float(np.max(np.abs(B_mj - B)) / np.max(np.abs(B)))
    return {"A": error_A, "B": error_B, "tolerance": tolerance,
            "passed": bool(max(error_A, error_B) <= tolerance)}


# ---- the study ---------------------------------------------------------------
def _signs(system: System) -> np.ndarray:
    """D on (coordinates, rates): target dimensionless state = D x_n."""
    return np.tile(np.array(system.target_signs, float), 2)


def slowest_rate(A, B, K) -> float:
    """The decay rate of the closed loop's slowest pole: min -Re eig(A - B K)."""
    return float(np.min(-np.linalg.eigvals(A - B @ K).real))


def _design(base: System, family: str, value: float, weights, A_t, B_t) -> dict:
    """The original at ``value``: its law (``controllers.make``), gains in the target's
    coordinates, the distance of its linearization from the target's (A_t, B_t) and
    its closed loop's slowest rate."""
    original = base.grow(value, family)
    law = controllers.make("lqr", original, "dimensionless", weights)
    A, B = law_lqr.linearize(original, "dimensionless")
    D = _signs(original)
    K = np.array(law.K) * D
    lin = max(np.max(np.abs(D[:, None] * A * D - A_t)), np.max(np.abs(D[:, None] * B - B_t)))
    return {"original": original, "law": law, "K": K, "linearization_distance": float(lin),
            "rate": slowest_rate(A, B, np.array(law.K))}


def _point(value: float, design: dict, K_t, start, horizon: float) -> dict:
    """One value's JSON point: gains, distances and the MuJoCo closed loop's verdict."""
    run = pair.run_original(design["original"], *start, horizon, design["law"])
    distance = float(np.max(np.abs(design["K"] - K_t)))
    return {"value": float(value), "gains": design["K"].tolist(), "gain_distance": distance,
            "relative_gain_distance": distance / float(np.max(np.abs(K_t))),
            "linearization_distance": design["linearization_distance"],
            "stabilized": V.stabilized(run.t, run.in_target().q, np.zeros(len(start[0])),
                                       diverged=run.status != "ok"),
            "status": run.status, "cause": run.cause}


def _order(values, distances, scale: float):
    """(``morph.fit_order`` over the distances above rounding, exact): exact where none is
    above it (then no order: there is no distance to fit)."""
    above = [(v, d) for v, d in zip(values, distances) if d > EXACT_RTOL * scale]
    if not above:
        return morph.Order(None, "exact: the distance is within rounding at every value"), True
    fit = morph.fit_order(*zip(*above))
    reason = fit.reason and (f"{fit.reason} (over the {len(above)} of {len(values)} values "
                             f"whose distance is above rounding)")
    return morph.Order(fit.order, reason), False


def _check(system, family, values, weights, progress):
    base, family, values = check_sweep("system", system, family, values)
    weights = law_lqr.LQRWeights() if weights is None else weights
    if not isinstance(weights, law_lqr.LQRWeights):
        raise InputError("weights", f"must be controllers.lqr.LQRWeights, got {weights!r}")
    weights.matrices(len(base.coordinates), len(base.inputs))
    if progress is not None and not callable(progress):
        raise InputError("progress", f"must be a function of one line of text or None, "
                                     f"got {progress!r}")
    return base, family, values, weights


def lqr(system: str, *, values=None, family=None, weights=None, progress=None) -> dict:
    """The LQR morphing study of the system called ``system`` (module docstring); the
    JSON document of ``morphval lqr``.

    ``values``: growth values [m], at least two, distinct, positive (default
    ``morph.default_values``); ``family``: the growth family (default the first);
    ``weights``: ``controllers.lqr.LQRWeights`` (default Q = I, R = I); ``progress``:
    called with one line of text per value. Every argument is checked first
    (``errors.InputError``), and so is that the target has an LQR (not the acrobot's).

    Keys: ``system``, ``target``, ``parameter``, ``parameter_unit``, ``family``,
    ``expected_order`` (the vector field's), ``weights`` (Q, R diagonals), ``state`` and
    ``inputs`` (the gains' columns and rows), ``q0``, ``qd0``, ``horizon`` (t/gamma),
    ``target_gains``, ``points`` (``value``, ``gains``, ``gain_distance``,
    ``relative_gain_distance``, ``linearization_distance``, ``stabilized``, ``status``,
    ``cause``), ``fitted_order`` (``morph.fit_order``; null where ``exact`` or where no order
    can be trusted, with ``order_reason`` saying why), ``exact``,
    ``linearization_order`` (and its ``linearization_order_reason``),
    ``stabilized_everywhere`` and ``linearization_agreement``
    (of the base: ``A``, ``B``, ``tolerance``, ``passed``)."""
    base, family, values, weights = _check(system, family, values, weights, progress)
    A_t, B_t = law_lqr.linearize(base, "morphed", family)
    Q, R = weights.matrices(len(A_t) // 2, B_t.shape[1])
    K_t = law_lqr.design(A_t, B_t, Q, R, f"{base.target.name}, the target of {base.name}")
    designs = [_design(base, family, v, weights, A_t, B_t) for v in values]
    rate = min([slowest_rate(A_t, B_t, K_t)] + [d["rate"] for d in designs])
    horizon = HORIZON_TIME_CONSTANTS / rate
    start = default_state(base.name)
    points = []
    for v, d in zip(values, designs):
        points.append(_point(v, d, K_t, start, horizon))
        if progress:
            progress(f"  {base.growth_parameter} = {v:.4g}: {_describe(points[-1])}")
    scale = float(np.max(np.abs(K_t)))
    order, exact = _order(values, [p["gain_distance"] for p in points], scale)
    lin_order, _ = _order(values, [p["linearization_distance"] for p in points],
                          max(np.max(np.abs(A_t)), np.max(np.abs(B_t))))
    coords = base.target.dimensionless_coordinates
    return {"system": base.name, "target": base.target.name,
            "parameter": base.growth_parameter,
            "parameter_unit": type(base).Params.describe()[base.growth_parameter]["unit"],
            "family": family, "expected_order": base.growth_family(family).expected_order,
            "weights": {"Q": np.diag(Q).tolist(), "R": np.diag(R).tolist()},
            "state": list(coords) + [f"{c}_dot" for c in coords],
            "inputs": list(base.form_inputs("morphed")),
            "q0": list(start[0]), "qd0": list(start[1]), "horizon": horizon,
            "target_gains": K_t.tolist(), "points": points, "fitted_order": order.order,
            "order_reason": order.reason, "exact": exact,
            "linearization_order": lin_order.order,
            "linearization_order_reason": lin_order.reason,
            "stabilized_everywhere": all(p["stabilized"] for p in points),
            "linearization_agreement": linearization_agreement(base)}


def _describe(point: dict) -> str:
    text = (f"gain distance {point['gain_distance']:.3e}, "
            f"{'stabilized' if point['stabilized'] else 'not stabilized'}")
    return text + (f" ({point['status']}: {point['cause']})" if point["status"] != "ok" else "")


def _order_text(doc: dict) -> str:
    if doc["exact"]:
        return "exact: the gains are the target's at every value (to rounding)"
    order = doc["fitted_order"]
    return ("fitted gain order " + (f"{order:.3f}" if order is not None
                                    else f"- ({doc['order_reason']})"))


# ---- reading it -----------------------------------------------------------------
def table(doc: dict) -> str:
    """The study as plain text: per value the distances and the verdict, then the orders."""
    lin = doc["linearization_agreement"]
    head = f"{doc['parameter']} [{doc['parameter_unit']}]"
    lines = [f"LQR of {doc['system']} -> {doc['target']} as {doc['parameter']} grows "
             f"({doc['family']}; weights Q = {doc['weights']['Q']}, R = {doc['weights']['R']})",
             f"target gains K_t = {np.array2string(np.array(doc['target_gains']), precision=4)}",
             f"{head:>12}{'|K - K_t|':>12}{'relative':>11}{'|AB - AB_t|':>13}  stabilized"]
    for p in doc["points"]:
        lines.append(f"{p['value']:>12.4g}{p['gain_distance']:>12.3e}"
                     f"{p['relative_gain_distance']:>11.2e}{p['linearization_distance']:>13.3e}  "
                     f"{p['stabilized']}" + (f" ({p['status']}: {p['cause']})"
                                             if p["status"] != "ok" else ""))
    lin_order = doc["linearization_order"]
    lines += [f"{_order_text(doc)}; linearization order "
              + (f"{lin_order:.3f}" if lin_order is not None
                 else f"- ({doc['linearization_order_reason']})")
              + "; vector-field order "
              f"{doc['expected_order']}",
              f"closed loop (MuJoCo, {doc['horizon']:.4g} t/gamma from q0 = {doc['q0']}): "
              f"stabilized at {sum(p['stabilized'] for p in doc['points'])}/"
              f"{len(doc['points'])} values",
              f"linearization, MuJoCo against exact: A {lin['A']:.2e}, B {lin['B']:.2e} "
              f"(tolerance {lin['tolerance']:g}): {'pass' if lin['passed'] else 'FAIL'}"]
    return "\n".join(lines)


def plot(doc: dict, path: str) -> None:
    """Log-log plot of the gain distance (and the linearization's) against P; a value
    whose closed loop did not stabilize is marked by a red x."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..output.figures import save

    fig, ax = plt.subplots(figsize=(5.5, 4), layout="constrained")
    ax.set_xscale("log")
    pts = doc["points"]
    logarithmic = not doc["exact"]  # exact: the distances are 0, drawn on a linear axis
    for key, style in (("gain_distance", "o-"), ("linearization_distance", "s--")):
        shown = [p for p in pts if p[key] > 0 or not logarithmic]
        if shown:
            ax.plot([p["value"] for p in shown], [p[key] for p in shown], style,
                    label=key.replace("_", " "))
    if logarithmic:
        ax.set_yscale("log")
    failed = [p for p in pts if not p["stabilized"]]
    if failed:
        ax.plot([p["value"] for p in failed], [1.0] * len(failed), "x", color="red", ms=9,
                mew=2, clip_on=False, transform=ax.get_xaxis_transform(), label="not stabilized")
    ax.set_xlabel(f"growth parameter {doc['parameter']} [{doc['parameter_unit']}]")
    ax.set_ylabel("max-abs distance from the target's [dimensionless]")
    order = "gains exact" if doc["exact"] else _order_text(doc)
    ax.set_title(f"LQR {doc['system']} -> {doc['target']} ({doc['family']}): {order}"
                 f" (vector field {doc['expected_order']})", fontsize=8, pad=10)
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    save(fig, path)
