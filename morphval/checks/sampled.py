"""Sampled-data truth: the law as MuJoCo applies it, held over each step, against the law
acting continuously.

MuJoCo sets ``ctrl`` once per ``mj_step``, so its closed loop is the plant under a
zero-order hold of the law at the timestep dt; the analytic engine's law acts
continuously unless it too holds its input (``simulate(..., hold=dt)``). For a
system's default law from its ``closed_loop_state`` (full form) this measures

* ``mujoco_vs_held``: MuJoCo (RK4 at dt = 1 ms) against the held ODE, the largest
  coordinate difference over the run: the same sampled-data system on two engines;
* ``points``: for each hold dt, the continuous law against the held one;
* ``order``: the fitted p in that difference ~ dt^p (a zero-order hold lags the law
  by dt/2 on average, so p = 1);
* ``status``: ``ok`` only when every run ended ok (else the first other status, the
  order None and the check failed: differences over a truncated run prove nothing).
"""
from __future__ import annotations

import numpy as np

from ..sim.simulate import simulate
from ..systems import lookup
from .morph import fit_order

#: the holds compared, s (MuJoCo's step, and two coarser)
HOLDS = (4e-3, 2e-3, 1e-3)
#: the output interval of the compared runs, s (every held interval's end)
SAMPLE = 1e-3
#: MuJoCo and the held ODE are one sampled-data system: the issue's bar. Measured over
#: 10 s: 5e-11 (cart-pole), 4e-10 (rotary), 5e-12 (pendubot), 1e-12 (two-link)
TOLERANCE = 1e-6


def sampled_data(name: str, *, duration: float = 10.0, holds=HOLDS) -> dict:
    """The module docstring's figures for ``name``'s default law over ``duration`` s."""
    import controllers

    system = lookup(name)()
    law = controllers.make(None, system, "full")
    q0 = np.array(system.closed_loop_state, float)
    continuous = simulate(system, engine="analytic", controller=law, q0=q0, duration=duration,
                          sample=SAMPLE)
    points = []
    for dt in holds:
        held = simulate(system, engine="analytic", controller=law, q0=q0, duration=duration,
                        sample=SAMPLE, hold=dt)
        points.append({"hold": dt, "status": held.status,
                       "continuous_vs_held": _difference(continuous, held)})
    mujoco = simulate(system, controller=law, q0=q0, duration=duration, timestep=holds[-1])
    held = simulate(system, engine="analytic", controller=law, q0=q0, duration=duration,
                    sample=holds[-1], hold=holds[-1])
    statuses = [r.status for r in (continuous, mujoco, held)] + [p["status"] for p in points]
    status = next((s for s in statuses if s != "ok"), "ok")
    return {"system": name, "law": law.name, "duration": duration, "points": points,
            "status": status, "mujoco_vs_held": _difference(mujoco, held),
            "order": -fit_order([p["hold"] for p in points],
                                [p["continuous_vs_held"] for p in points])
            if status == "ok" else None}


def _difference(a, b) -> float:
    """max |q_a - q_b| over the samples both runs share (both sampled on one grid)."""
    k = min(len(a.t), len(b.t))
    return float(np.max(np.abs(a.q[:k] - b.q[:k])))


def passed(d: dict) -> bool:
    """Every run ok and MuJoCo within TOLERANCE of the held ODE."""
    return d["status"] == "ok" and d["mujoco_vs_held"] <= TOLERANCE


def table(doc: dict) -> str:
    """``crosscheck --sampled`` as text."""
    lines = [f"{'system':<18}{'law':<24}{'MuJoCo vs held':>15}  continuous vs held at "
             + ", ".join(f"{p['hold'] * 1e3:g}" for p in doc["sampled_data"][0]["points"])
             + " ms   order" if doc["sampled_data"] else "no system with a default law"]
    for d in doc["sampled_data"]:
        diffs = ", ".join(f"{p['continuous_vs_held']:.2e}" for p in d["points"])
        order = f"{d['order']:.2f}" if d["order"] is not None else f"- ({d['status']})"
        lines.append(f"{d['system']:<18}{d['law']:<24}{d['mujoco_vs_held']:>15.1e}  {diffs}"
                     f"   {order}")
    lines.append(f"(MuJoCo against the held ODE within {doc['tolerance']:g}: "
                 f"{'passed' if doc['passed'] else 'FAILED'})")
    return "\n".join(lines)
