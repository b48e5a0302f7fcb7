"""Sampled-data truth: the law as MuJoCo applies it, held over each step, against the law
acting continuously.

MuJoCo sets ``ctrl`` once per ``mj_step``, so its closed loop is the plant under a
zero-order hold of the law at the timestep dt; the analytic engine's law acts
continuously unless it too holds its input (``simulate(..., hold=dt)``). For a
system's default law from its ``closed_loop_state`` (full form) this measures

* ``mujoco_vs_held``: MuJoCo (RK4 at dt = 1 ms) against the held ODE, the largest
  coordinate difference over the run: the same sampled-data system on two engines;
* ``points``: for each hold dt, the continuous law against the held one
  (``continuous_vs_held``), and MuJoCo at timestep dt with the law evaluated at every
  RK4 stage (``simulate(..., stages=True)``) against the continuous law
  (``mujoco_stages_vs_continuous``);
* ``order``: the fitted p in continuous_vs_held ~ dt^p (a zero-order hold lags the law
  by dt/2 on average, so p = 1). mujoco_stages_vs_continuous falls as RK4's dt^4 for a
  smooth law (11-16x from 4 to 2 ms, measured) and slower for the two-link's, which
  saturates; at 1 ms it meets the ODE's own accuracy (~1e-11), so no order is fitted to it;
* ``status``: ``ok`` only when every run ended ok (else the first other status, the
  order None and the check failed: differences over a truncated run prove nothing);
  ``order_reason`` says why the order is None (``morph.fit_order``'s reason, or the status).
"""
from __future__ import annotations

import numpy as np

from ..sim.simulate import simulate
from ..systems import lookup
from .morph import Order, fit_order

#: the holds compared, s (MuJoCo's step, and two coarser)
HOLDS = (4e-3, 2e-3, 1e-3)
#: the least span of the holds an order is fitted over (``morph.fit_order``'s ``span``):
#: the designed holds span a factor of 4 (1 to 4 ms), not a decade; over them a zero-order
#: hold's first-order lag fits 1.002 (test_sampled), so a factor of 4 is the bar here
HOLD_SPAN = 4.0
#: the output interval of the compared runs, s (every held interval's end)
SAMPLE = 1e-3
#: MuJoCo and the held ODE are one sampled-data system, and MuJoCo with the law at its
#: RK4 stages is RK4 of the continuous closed loop: both within this of the ODE. Measured
#: over 10 s at 1 ms, held: 5e-11 (cart-pole), 4e-10 (rotary), 5e-12 (pendubot), 1e-12
#: (two-link); at the stages: 7e-12, 2e-10, 4e-12, 7e-8 (the two-link law saturates, so
#: RK4 loses its order there)
TOLERANCE = 1e-6


def sampled_data(name: str, *, duration: float = 10.0, holds=HOLDS) -> dict:
    """The module docstring's figures for ``name``'s default law over ``duration`` s."""
    import controllers

    system = lookup(name)()
    law = controllers.make(None, system, "full")
    q0 = np.array(system.closed_loop_state, float)
    continuous = simulate(system, engine="analytic", controller=law, q0=q0, duration=duration,
                          sample=SAMPLE)
    points, statuses = [], []
    for dt in holds:
        held = simulate(system, engine="analytic", controller=law, q0=q0, duration=duration,
                        sample=SAMPLE, hold=dt)
        stages = simulate(system, controller=law, q0=q0, duration=duration, timestep=dt,
                          stages=True)
        statuses.append(stages.status)
        points.append({"hold": dt, "status": held.status,
                       "continuous_vs_held": _difference(continuous, held),
                       "mujoco_stages_vs_continuous": _difference(continuous, stages)})
    mujoco = simulate(system, controller=law, q0=q0, duration=duration, timestep=holds[-1])
    held = simulate(system, engine="analytic", controller=law, q0=q0, duration=duration,
                    sample=holds[-1], hold=holds[-1])
    statuses += [r.status for r in (continuous, mujoco, held)] + [p["status"] for p in points]
    status = next((s for s in statuses if s != "ok"), "ok")
    fit = (fit_order([p["hold"] for p in points], [p["continuous_vs_held"] for p in points],
                     span=HOLD_SPAN) if status == "ok"
           else Order(None, f"a run ended {status}: a truncated run's differences prove nothing"))
    return {"system": name, "law": law.name, "duration": duration, "points": points,
            "status": status, "mujoco_vs_held": _difference(mujoco, held),
            "order": None if fit.order is None else -fit.order, "order_reason": fit.reason}


def _difference(a, b) -> float:
    """max |q_a - q_b| at ``b``'s samples, which lie on ``a``'s grid (both from t = 0; a run
    that stopped early is compared as far as both go; NaN, which no bar passes, where the
    two share no sample)."""
    if len(a.t) < 2 or len(b.t) == 0:
        return float("nan")
    i = np.rint(b.t / (a.t[1] - a.t[0])).astype(int)
    keep = i < len(a.t)
    return float(np.max(np.abs(a.q[i[keep]] - b.q[keep]))) if keep.any() else float("nan")


def run(names, progress=None) -> dict:
    """``crosscheck --sampled``'s document: ``sampled_data`` of each of ``names`` that has a
    default law, the tolerance and whether every one passed."""
    doc = {"sampled_data": [], "tolerance": TOLERANCE}
    for name in names:
        if lookup(name).default_controller is not None:
            doc["sampled_data"].append(sampled_data(name))
            if progress:
                progress(name)
    doc["passed"] = all(passed(d) for d in doc["sampled_data"])
    return doc


def passed(d: dict) -> bool:
    """Every run ok, MuJoCo within TOLERANCE of the held ODE and, with the law at its RK4
    stages and MuJoCo's step (the finest hold), of the continuous one."""
    return (d["status"] == "ok" and d["mujoco_vs_held"] <= TOLERANCE
            and min(d["points"], key=lambda p: p["hold"])["mujoco_stages_vs_continuous"]
            <= TOLERANCE)


def table(doc: dict) -> str:
    """``crosscheck --sampled`` as text."""
    if not doc["sampled_data"]:
        return "no system with a default law"
    ms = ", ".join(f"{p['hold'] * 1e3:g}" for p in doc["sampled_data"][0]["points"])
    lines = [f"{'system':<18}{'law':<24}{'MuJoCo vs held':>15}  continuous vs held at {ms} ms"
             f"   order   MuJoCo at RK4 stages vs continuous at {ms} ms"]
    for d in doc["sampled_data"]:
        held = ", ".join(f"{p['continuous_vs_held']:.2e}" for p in d["points"])
        stages = ", ".join(f"{p['mujoco_stages_vs_continuous']:.1e}" for p in d["points"])
        order = f"{d['order']:.2f}" if d["order"] is not None else f"- ({d['order_reason']})"
        lines.append(f"{d['system']:<18}{d['law']:<24}{d['mujoco_vs_held']:>15.1e}  {held}"
                     f"   {order:<7} {stages}")
    lines.append(f"(MuJoCo against the held ODE, and at its RK4 stages and 1 ms against the "
                 f"continuous one, within {doc['tolerance']:g}: "
                 f"{'passed' if doc['passed'] else 'FAILED'})")
    return "\n".join(lines)
