"""``morphval bench --peers``: the same closed loop timed in morphval and in other tools.

The task: the cart-pole (thesis section 4.1) with its controlled-Lagrangian
law (eq 4.1.14), 60 s simulated from q = (x, theta) = (0, 0.3), q' = 0. morphval runs it
three ways (``sim.simulate``): ``mujoco`` (RK4 at 1 ms, the law held over each step),
``analytic`` (DOP853, rtol 1e-11, atol 1e-12, the law continuous inside the right-hand
side, samples every 0.01 s from the dense output) and ``held`` (the analytic engine with
the law held over each 1 ms, as MuJoCo holds it).

Each peer is an optional dependency; one whose import fails is reported ``skipped`` with
the reason, never as an error:

``python_control``  one ``control.nlsys`` whose update function is the closed loop
                    M^-1 (B u - C q' - G) (eqs 4.1.5-4.1.8) with the law, run by
                    ``control.input_output_response`` with solve_ivp's DOP853 at
                    morphval's rtol and atol, evaluated at morphval's sample times.
                    (The idiomatic two-block ``interconnect`` of plant and static law
                    ends at the identical state but cost 3-4x as much here, 0.80-1.05 s
                    against 0.23-0.27 s for 60 s: the peer is timed at its best.)
``scipy``           a hand-written ``solve_ivp`` (DOP853, the same field, rtol and atol:
                    ``bench._scipy_rollout``) with ``t_eval`` at morphval's samples.
``dm_control``      ``dm_control.mujoco.Physics.from_xml_string`` of the same MJCF
                    (RK4, 1 ms); per step ``data.ctrl`` from the law, ``physics.step()``.
``drake``           a continuous ``MultibodyPlant`` parsed from the same MJCF, with the
                    law as a ``LeafSystem`` from the plant's state to its actuation port,
                    integrated by Drake's ``Simulator``. Why the plant and not a
                    LeafSystem of morphval's equations: the plant is Drake's own
                    physics, so its agreement also cross-checks the MJCF (Drake reads
                    the ``<motor>`` as a joint actuator, unlike ``<general>``, so the
                    actuation port takes the law's force directly). Why RK5 at target
                    accuracy 1e-12 with dense output: measured over the 60 s against
                    morphval at rtol 1e-13 (morphval's own error at its default
                    tolerances: 2.7e-10 in x, 2.1e-10 in theta), RK5's error is 7.3e-10
                    / 2.5e-10 at 1e-11, 9.5e-11 / 3.6e-11 at 1e-12 (the loosest setting
                    at least as accurate as morphval, ~1,460 steps); the default RK3
                    needs 1e-10 and 14,181 steps (~6x the time) for the same; a
                    ``VectorLogSink`` at the 0.01 s samples forces a step end at each
                    (6,000-6,400 steps, 3-5x the time), so the samples come from the
                    integrator's dense output (cubic Hermite; at 1e-12 its samples
                    stay within 9.5e-11 of the rtol-1e-13 solution). Drake
                    warns that it ignores the MJCF's texture, light, ``<visual>`` and
                    ``<option timestep/integrator>`` and ``<flag>``: none touches the
                    continuous dynamics (Drake's integrator replaces MuJoCo's; the
                    autoreset flag is MuJoCo's divergence handling); it does read
                    ``<option gravity>`` and every ``<inertial>``. The warnings are kept
                    in the peer's ``mjcf_warnings``.

Timings are wall seconds, the best of ``repeats`` runs, each repeat timing morphval's
paths and every peer back to back in this process (the ``held`` path once: it takes
35-46 s for 60 s, and no ratio uses it). A run's time covers what a call does from the
MJCF string or the equations: compiling or parsing the model, integrating, sampling.

``peers.<name>.ratio`` = the peer's wall time / that of morphval's path of equal
accuracy, named in ``compared_with`` (> 1: morphval is faster): the continuous-law
integrators (python_control, scipy, drake) against morphval's ``analytic`` engine, the
per-step MuJoCo loop (dm_control) against morphval's ``mujoco`` simulate. Their held
and continuous laws differ by 1.3e-2 m over 60 s (first order in the hold), so each
peer's ``agreement`` (the larger of max |x| and max |theta| difference at the common
sample times; ``difference`` gives both) is taken against that same path: measured
over 60 s, 0 (identical) for python_control, scipy and dm_control (bit-identical
``mj_step``), 2.7e-10 for drake (morphval's own error, above).
"""
from __future__ import annotations

import importlib
import time
from dataclasses import dataclass

import numpy as np

import controllers

from .sim.simulate import ODE_ATOL, ODE_RTOL, simulate
from .systems import get

PEERS = ("python_control", "scipy", "dm_control", "drake")
#: the module each peer imports first; a failing import skips the peer
MODULES = {"python_control": "control", "scipy": "scipy.integrate",
           "dm_control": "dm_control.mujoco", "drake": "pydrake.all"}
#: morphval's path of equal accuracy for each peer (module docstring)
COMPARED_WITH = {"python_control": "analytic", "scipy": "analytic", "dm_control": "mujoco",
                 "drake": "analytic"}
SYSTEM, LAW, Q0 = "cart_pole", "controlled_lagrangian", (0.0, 0.3)
#: MuJoCo's step (the model's RK4 timestep) and the held law's interval
TIMESTEP = 1e-3
#: Drake's integrator and target accuracy (module docstring: the measured choice)
DRAKE_INTEGRATOR, DRAKE_ACCURACY = "runge_kutta5", 1e-12


@dataclass
class Task:
    """The closed loop every path runs; ``times`` the reference's samples per path."""

    system: object
    law: object
    duration: float
    xml: str
    assets: dict
    times: dict


def _task(duration: float) -> Task:
    system = get(SYSTEM)
    root = system.mjcf()
    return Task(system, controllers.make(LAW, system, "full"), float(duration),
                root.to_xml_string(), root.get_assets(), {})


def _morphval(task: Task) -> dict:
    """morphval's three paths, each a callable returning its Trajectory."""
    s, law, d = task.system, task.law, task.duration
    return {"mujoco": lambda: simulate(s, controller=law, q0=Q0, duration=d),
            "analytic": lambda: simulate(s, engine="analytic", controller=law, q0=Q0,
                                         duration=d),
            "held": lambda: simulate(s, engine="analytic", controller=law, q0=Q0, duration=d,
                                     hold=TIMESTEP)}


def _closed_loop(task: Task):
    """y' = (q', M^-1 (B u - C q' - G)) with u the law: eqs 4.1.5-4.1.8 and 4.1.14."""
    field, law = task.system.equations("full").accelerations_of, task.law

    def rhs(t, y):
        q, qd = y[:2], y[2:]
        return np.concatenate([qd, field(q, qd, np.atleast_1d(law(t, q, qd)))])
    return rhs


def _y0():
    return np.array([*Q0, 0.0, 0.0])


# ---- the peers: each prepare(task) imports its tool and returns a rollout ------------
def _python_control(task: Task):
    """An ``nlsys`` with no inputs (the law inside), DOP853 at morphval's tolerances."""
    import control

    rhs = _closed_loop(task)
    plant = control.nlsys(lambda t, x, u, params: rhs(t, x), None, states=4, inputs=0,
                          outputs=4, name="cart_pole_closed_loop")

    def rollout():
        times = task.times["analytic"]
        r = control.input_output_response(plant, times, 0.0, _y0(), solve_ivp_method="DOP853",
                                          solve_ivp_kwargs=dict(rtol=ODE_RTOL, atol=ODE_ATOL))
        return np.asarray(r.time), np.asarray(r.states)[:2].T
    return rollout


def _scipy(task: Task):
    """``bench._scipy_rollout``'s solve_ivp with ``t_eval`` at morphval's samples."""
    from scipy.integrate import solve_ivp

    def rollout():
        times = task.times["analytic"]
        sol = solve_ivp(_closed_loop(task), (0.0, task.duration), _y0(), method="DOP853",
                        rtol=ODE_RTOL, atol=ODE_ATOL, t_eval=times)
        return sol.t, sol.y[:2].T
    return rollout


def _dm_control(task: Task):
    """dm_control's ``Physics`` stepped in a Python loop, ctrl from the law each step."""
    from dm_control import mujoco as dm_mujoco

    law = task.law

    def rollout():
        physics = dm_mujoco.Physics.from_xml_string(task.xml, assets=task.assets)
        data = physics.data
        data.qpos[:] = Q0
        physics.forward()
        steps = int(round(task.duration / physics.model.opt.timestep))
        t, q = np.empty(steps + 1), np.empty((steps + 1, 2))
        for k in range(steps + 1):
            t[k], q[k] = data.time, data.qpos
            if k < steps:
                data.ctrl[:] = law(data.time, data.qpos.copy(), data.qvel.copy())
                physics.step()
        return t, q
    return rollout


def _drake(task: Task):
    """A continuous MultibodyPlant from the MJCF, the law as a LeafSystem, RK5 at 1e-12."""
    from pydrake.all import (DiagramBuilder, LeafSystem, MultibodyPlant, Parser,
                             ResetIntegratorFromFlags, Simulator)

    from .checks.drake import Collect, warnings_to

    law = task.law

    class Law(LeafSystem):
        def __init__(self):
            super().__init__()
            self.DeclareVectorInputPort("state", 4)
            self.DeclareVectorOutputPort("u", 1, self.calc)

        def calc(self, context, out):
            x = self.get_input_port(0).Eval(context)
            out.SetFromVector(law(context.get_time(), x[:2], x[2:]))

    collect = Collect()

    def rollout():
        builder = DiagramBuilder()
        plant = builder.AddSystem(MultibodyPlant(0.0))
        with warnings_to(collect):
            Parser(plant).AddModelsFromString(task.xml, "xml")
        plant.Finalize()
        controller = builder.AddSystem(Law())
        builder.Connect(plant.get_state_output_port(), controller.get_input_port(0))
        builder.Connect(controller.get_output_port(0), plant.get_actuation_input_port())
        simulator = Simulator(builder.Build())
        plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
        plant.SetPositions(plant_context, Q0)
        integrator = ResetIntegratorFromFlags(simulator, DRAKE_INTEGRATOR, 0.1)
        integrator.set_target_accuracy(DRAKE_ACCURACY)
        simulator.Initialize()
        integrator.StartDenseIntegration()
        simulator.AdvanceTo(task.duration)
        times = task.times["analytic"]
        return times, integrator.StopDenseIntegration().vector_values(times)[:2].T
    rollout.extra = lambda: {"mjcf_warnings": collect.messages,
                             "integrator": f"{DRAKE_INTEGRATOR}, target accuracy "
                                           f"{DRAKE_ACCURACY:g}"}
    return rollout


PREPARE = {"python_control": _python_control, "scipy": _scipy, "dm_control": _dm_control,
           "drake": _drake}


def _prepare(name: str, task: Task):
    """(rollout, None), or (None, why skipped) when the peer's tool does not import."""
    try:
        importlib.import_module(MODULES[name])
        return PREPARE[name](task), None
    except (ImportError, OSError) as exc:  # OSError: a package whose shared library fails
        return None, f"{MODULES[name]} not importable ({type(exc).__name__}: {exc})"


# ---- measuring ----------------------------------------------------------------------
def _timed(f):
    start = time.perf_counter()
    out = f()
    return time.perf_counter() - start, out


def difference(ref_t, ref_q, t, q) -> dict:
    """Max |x| and |theta| difference at the sample times the two share (to 1e-9 s)."""
    _, i, j = np.intersect1d(np.round(ref_t, 9), np.round(t, 9), return_indices=True)
    d = np.abs(np.asarray(ref_q)[i] - np.asarray(q)[j]).max(axis=0)
    return {"x": float(d[0]), "theta": float(d[1]), "samples": int(len(i))}


def _task_doc(task: Task, repeats: int, held: bool) -> dict:
    return {"system": SYSTEM, "law": LAW, "section": "4.1 (eq 4.1.14)", "q0": list(Q0),
            "qd0": [0.0, 0.0], "duration": task.duration,
            "mujoco": f"RK4, timestep {TIMESTEP:g} s, law held over each step",
            "analytic": f"DOP853, rtol {ODE_RTOL:g}, atol {ODE_ATOL:g}, law continuous",
            "held": f"analytic with the law held over each {TIMESTEP:g} s",
            "statistic": f"best of {repeats} wall-clock runs" + (", held: one" if held else "")}


def _peer_doc(name, best, traj, refs, morphval, rollout) -> dict:
    path = COMPARED_WITH[name]
    diff = difference(refs[path].t, refs[path].q, *traj)
    doc = {"seconds": best, "ratio": best / morphval[f"{path}_seconds"], "compared_with": path,
           "agreement": max(diff["x"], diff["theta"]), "difference": diff, "skipped": None}
    doc.update(getattr(rollout, "extra", dict)())
    return doc


def run(duration: float = 60.0, repeats: int = 2, progress=print, *, peers=PEERS,
        held: bool = True) -> dict:
    """Time morphval's paths and each peer in ``peers`` (module docstring); JSON-able."""
    task = _task(duration)
    paths = _morphval(task)
    ready = {name: _prepare(name, task) for name in peers}
    seconds = {key: [] for key in ("mujoco", "analytic", *ready)}
    refs, trajs = {}, {}
    for r in range(repeats):
        progress(f"peers: repeat {r + 1} of {repeats}: morphval mujoco, analytic ...")
        for path in ("mujoco", "analytic"):
            dt, refs[path] = _timed(paths[path])
            seconds[path].append(dt)
            task.times[path] = refs[path].t
        for name, (rollout, _) in ready.items():
            if rollout is not None:
                progress(f"peers: {name} ...")
                dt, trajs[name] = _timed(rollout)
                seconds[name].append(dt)
    morphval = {f"{p}_seconds": min(seconds[p]) for p in ("mujoco", "analytic")}
    morphval["held_seconds"] = None
    if held:
        progress("peers: morphval analytic with the law held per step (once) ...")
        morphval["held_seconds"], _ = _timed(paths["held"])
    morphval["status"] = {p: refs[p].status for p in refs}
    out = {}
    for name, (rollout, why) in ready.items():
        out[name] = ({"skipped": why} if rollout is None else
                     _peer_doc(name, min(seconds[name]), trajs[name], refs, morphval, rollout))
    return {"task": _task_doc(task, repeats, held), "morphval": morphval, "peers": out}


def table(doc: dict) -> str:
    """One row per peer: wall time, morphval's path and time, ratio, agreement."""
    m = doc["morphval"]
    held = "" if m.get("held_seconds") is None else f", held {m['held_seconds']:.2f} s"
    lines = [f"{doc['task']['system']} + {doc['task']['law']}, {doc['task']['duration']:g} s "
             f"({doc['task']['statistic']}); morphval: mujoco {m['mujoco_seconds']:.2f} s, "
             f"analytic {m['analytic_seconds']:.2f} s{held}",
             f"{'peer':<16}{'seconds':>9}{'vs morphval':>13}{'seconds':>9}{'ratio':>8}"
             f"{'agreement':>11}"]
    for name, p in doc["peers"].items():
        if p.get("skipped"):
            lines.append(f"{name:<16}skipped: {p['skipped']}")
            continue
        lines.append(f"{name:<16}{p['seconds']:>9.3f}{p['compared_with']:>13}"
                     f"{m[p['compared_with'] + '_seconds']:>9.3f}{p['ratio']:>8.2f}"
                     f"{p['agreement']:>11.1e}")
    lines.append("ratio = peer seconds / morphval seconds (> 1: morphval is faster)")
    return "\n".join(lines)
