"""``morphval bench``: speed, as ratios of two things measured in one run.

These machines are shared and noisy, so each figure compares two timings
taken back to back in the same process; keys ending in ``ratio`` are > 1 when
the thing measured is faster than the reference it names.

* ``closed_loop.<system>.ratio``: steps per second of ``simulate`` with the
  system's default control law in the loop (from its ``closed_loop_state``) over steps per second of a bare ``mj_step``
  loop of the same model and integrator (RK4, 1e-3 s);
* ``batched.cart_pole.ratio``: the same for 64 cart-poles stepped together by
  ``mujoco.batch`` on two threads with the law evaluated once per tick for the
  batch, over the bare batch;
* ``analytic.<system>.ratio``: a hand-written ``scipy.integrate.solve_ivp``
  (DOP853, the same right-hand side M^-1 (B u - C q' - G) with the law, the same
  rtol and atol, no sampling or monitors) over morphval's analytic engine, both
  closed loop; ``mujoco_over_analytic``: a MuJoCo rollout's time over the
  engine's; ``seconds_per_simulated_second``: the engine's;
* ``study.ratio``: a study's wall time on one process over its wall time on
  two, with the wall times for 2 and 4 points.
"""
from __future__ import annotations

import tempfile
import time

import mujoco
import numpy as np

import controllers

from . import progress as bars
from .sim import batch

from .systems import mjcf_util as mu

from .studies import study
from .sim.simulate import simulate
from .systems import SYSTEMS, get

def _timed(f):
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def closed_loop(duration: float = 5.0) -> dict:
    out = {}
    for name, cls in SYSTEMS.items():
        if cls.default_controller is None:
            continue
        system, q0 = cls(), cls.closed_loop_state
        ctrl = controllers.make(None, system, "full")
        model = mu.compile_model(system.mjcf())
        data = mujoco.MjData(model)
        steps = int(round(duration / model.opt.timestep))
        t_loop = _timed(lambda: simulate(system, controller=ctrl, q0=q0, duration=duration))

        def bare():
            for _ in range(steps):
                mujoco.mj_step(model, data)
        t_bare = _timed(bare)
        t_ode = _timed(lambda: simulate(system, engine="analytic", controller=ctrl, q0=q0,
                                        duration=duration))
        t_scipy = _timed(lambda: _scipy_rollout(system, ctrl, q0, duration))
        out[name] = {"steps_per_second": steps / t_loop, "bare_steps_per_second": steps / t_bare,
                     "ratio": t_bare / t_loop}
        out[f"analytic_{name}"] = {"seconds_per_simulated_second": t_ode / duration,
                                   "mujoco_over_analytic": t_loop / t_ode,
                                   "ratio": t_scipy / t_ode}
    return out


def _scipy_rollout(system, law, q0, duration: float):
    """The closed loop as a user would write it for scipy: solve_ivp on the same field."""
    from scipy.integrate import solve_ivp

    from .sim.simulate import ODE_ATOL, ODE_RTOL

    field, n = system.equations("full").accelerations_of, len(q0)

    def rhs(t, y):
        q, qd = y[:n], y[n:]
        return np.concatenate([qd, field(q, qd, np.atleast_1d(law(t, q, qd)))])
    return solve_ivp(rhs, (0.0, duration), np.concatenate([q0, np.zeros(n)]), method="DOP853",
                     rtol=ODE_RTOL, atol=ODE_ATOL)


def batched(nsim: int = 64, duration: float = 2.0) -> dict:
    system = get("cart_pole")
    law = controllers.make("controlled_lagrangian", system, "full")
    rng = np.random.default_rng(0)
    q0 = np.column_stack([rng.uniform(-1, 1, nsim), rng.uniform(-0.3, 0.3, nsim)])
    steps = int(round(duration / 1e-3))
    t_law = _timed(lambda: batch.closed_loop(system, law, q0, np.zeros_like(q0), duration))
    t_bare = _timed(lambda: batch.bare(system, nsim, steps))
    return {"nsim": nsim, "model_steps_per_second": nsim * steps / t_law,
            "bare_model_steps_per_second": nsim * steps / t_bare, "ratio": t_bare / t_law}


def study_scaling() -> dict:
    values = [1.0, 3.0, 10.0, 30.0]
    times = {}
    for workers in (1, 2):
        for n in (2, 4):
            with tempfile.TemporaryDirectory() as out:
                times[(workers, n)] = _timed(lambda: study.study(
                    "rotary_pendulum", values=values[:n], out=out, workers=workers))
    return {"wall_seconds": {f"{w}_workers_{n}_points": t for (w, n), t in times.items()},
            "ratio": times[(1, 4)] / times[(2, 4)]}


def run(progress=print) -> dict:
    """Every timing, with a bar over the three stages (``morphval.progress``)."""
    doc = {"closed_loop": {}, "analytic": {}}
    with bars.bar(total=3, desc="bench", unit="stage") as bar:
        progress("timing closed loops against bare stepping ...")
        for key, value in closed_loop().items():
            if key.startswith("analytic_"):
                doc["analytic"][key[len("analytic_"):]] = value
            else:
                doc["closed_loop"][key] = value
        bar.update()
        progress("timing a batch of 64 cart-poles ...")
        doc["batched"] = {"cart_pole": batched()}
        bar.update()
        progress("timing a study on one and two processes ...")
        doc["study"] = study_scaling()
        bar.update()
    return doc


def table(doc: dict) -> str:
    lines = [f"{'closed loop (one rollout)':<28}{'steps/s':>10}{'bare steps/s':>14}{'ratio':>8}"]
    for name, r in doc["closed_loop"].items():
        lines.append(f"{name:<28}{r['steps_per_second']:>10.0f}{r['bare_steps_per_second']:>14.0f}"
                     f"{r['ratio']:>8.2f}")
    b = doc["batched"]["cart_pole"]
    lines.append(f"{'cart_pole, batch of ' + str(b['nsim']):<28}{b['model_steps_per_second']:>10.0f}"
                 f"{b['bare_model_steps_per_second']:>14.0f}{b['ratio']:>8.2f}")
    lines += ["", f"{'analytic ODE (closed loop)':<28}{'s per sim. s':>14}{'MuJoCo/ODE':>12}"
                  f"{'scipy/ODE':>11}"]
    for name, r in doc["analytic"].items():
        lines.append(f"{name:<28}{r['seconds_per_simulated_second']:>14.3f}"
                     f"{r['mujoco_over_analytic']:>12.2f}{r['ratio']:>11.2f}")
    s = doc["study"]
    lines += ["", "study wall time [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in s["wall_seconds"].items()),
              f"study speed-up on two processes (4 points): {s['ratio']:.2f}"]
    return "\n".join(lines)
