"""``morphval bench``: speed, as ratios of two things measured in one run.

These machines are shared and noisy, so each figure compares two timings
taken back to back in the same process, each the best of ``REPEATS``; keys
ending in ``ratio`` are > 1 when the thing measured is faster than the
reference it names.

* ``closed_loop.<system>.ratio``: for each system with a default law, steps
  per second of ``simulate`` with the law in the loop (``closed_loop_state``,
  20 s) over steps per second of a bare ``mj_step`` loop of the same model and
  integrator (RK4, 1e-3 s) from the same state; ``stages_ratio``: that
  ``simulate``'s time over the same run's with the law at every RK4 stage
  (``simulate(..., stages=True)``, MuJoCo's control callback): what the
  continuous law costs on MuJoCo;
* ``batched.<system>.ratio``: the same law on a batch of ``BATCH`` runs stepped
  by ``mujoco.batch`` on two threads, the law evaluated once per tick for the
  batch (``sim.batch``), over ``mujoco.rollout`` of the same model, N and steps
  with no law (the open-loop floor);
* ``analytic.<system>.ratio``: a hand-written ``scipy.integrate.solve_ivp``
  (DOP853, the same right-hand side M^-1 (B u - C q' - G) with the law, the same
  rtol, atol and output samples by ``t_eval``, no checks or monitors) over
  morphval's analytic engine, both closed loop; ``mujoco_over_analytic``: a
  MuJoCo rollout's time over the engine's; ``seconds_per_simulated_second``:
  the engine's;
* ``study.ratio``: a study's wall time on one process over its wall time on
  two, with the wall times for 2 and 4 points;
* ``startup.ratio``: a bare ``python -c "import numpy, mujoco"`` process's wall time
  over that of the whole ``morphval crosscheck`` of the thesis's seven systems at
  ``STARTUP_STATES`` states per parameter set, with both times (``seconds``,
  ``floor_seconds``): the cross-check's cost beyond starting Python and MuJoCo;
  ``startup.version_ratio``: a bare ``python -c pass`` over ``morphval --version`` as
  a process (``bare_seconds``, ``version_seconds``): what the command line costs before
  any command runs (it parses with the standard library alone);
* ``stock.<file>.ratio``: for dm_control's ``humanoid_CMU.xml`` (62 degrees of freedom)
  and ``dog.xml`` (85), the issue's bar (``STOCK_BARS``: 30 s, 60 s) over the wall time of
  ``morphval crosscheck --mjcf FILE`` at its default 100 states as a whole process
  (``seconds``; > 1: within the bar);
* ``atlas.ratio``: the bare ``mujoco.rollout`` calls of every setting the atlas of
  ``atlas_system()`` steps (each integrator and timestep of each loop, its states, its
  horizon: the MuJoCo stepping it cannot do without) over the whole atlas at its
  defaults (``morphval atlas``'s sweep: the truth, the closed loops' laws, the judging,
  the repeats that time the cheap settings, the reruns); one timing each (the atlas
  takes ~10 s);
* ``peers.<name>.ratio`` (``--peers``, ``morphval.peers``): another tool's time
  on the cart-pole task over morphval's path of equal accuracy;
* ``derive.<n>.ratio``: a whole ``python -c`` process forming the equations of a cart
  carrying n links (``mechanism.examples.cart_chain``, n in ``DERIVE_LINKS``) with
  ``sympy.physics.mechanics``' ``KanesMethod`` (``KANE_CHAIN``) over the whole
  ``morphval derive`` of it (equations, dimensionless groups and form), with both
  times; ``grow_seconds``: that derive with the morph limit as L1 grows (``--grow L1``,
  its every equilibrium), timed once, and ``grow_ratio``: the issue's bar for it
  (``DERIVE_GROW_BAR``, 10 s, set for five links) over that time (> 1: within the bar).
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time

import mujoco
import numpy as np

import controllers

from . import cache
from . import mechanism  # noqa: F401 - provides the described systems to systems.SYSTEMS
from . import progress as bars
from .sim import batch
from .sim.plant import compiled
from .sim.simulate import simulate
from .studies import study
from .systems import SYSTEMS
from .systems import mjcf_util as mu

#: each timing is the best of this many, the two compared taken in turn
REPEATS = 3
#: simulated seconds of a single closed loop (the model's 12 ms set-up is then 0.6 us
#: of a step's ~12)
DURATION = 20.0
#: runs in a batch (a basin's batch: the law's per-tick cost is then shared by enough
#: runs that the open-loop floor is within reach for every law)
BATCH = 1000
#: the startup figure's cross-check: the thesis's systems (``startup_systems``) at this
#: many random states per parameter set, run as a whole process
STARTUP_STATES = 1000
#: the stock files whose whole cross-check is timed, with the bar each is held to (s)
STOCK_BARS = {"humanoid_CMU.xml": 30.0, "dog.xml": 60.0}
#: the chains on a cart whose derivation ``derive_chains`` times (links)
DERIVE_LINKS = (3, 4, 5)
#: the bar for a whole ``morphval derive --grow L1`` of a cart with five links (s)
DERIVE_GROW_BAR = 10.0
#: the same chain's equations by ``KanesMethod``, as a user of sympy.physics.mechanics
#: writes them: the cart on x, link i hinged at the previous tip at q_i about the plane's
#: normal, its mass centre at L_i/2 with centroidal inertia I_i, gravity and the force F
KANE_CHAIN = """
import sympy as sp
from sympy.physics.mechanics import (KanesMethod, Particle, Point, ReferenceFrame, RigidBody,
                                     dynamicsymbols, inertia)
n = {n}
q, u, F = dynamicsymbols(f"q0:{{n + 1}}"), dynamicsymbols(f"u0:{{n + 1}}"), dynamicsymbols("F")
m, L, I = (sp.symbols(f"{{s}}0:{{n + 1}}") for s in "mLI")
g = sp.Symbol("g")
N, O = ReferenceFrame("N"), Point("O")
O.set_vel(N, 0)
cart = O.locatenew("cart", q[0] * N.x)
cart.set_vel(N, u[0] * N.x)
bodies, loads = [Particle("cart", cart, m[0])], [(cart, F * N.x - m[0] * g * N.z)]
frame, joint = N, cart
for i in range(1, n + 1):
    A = frame.orientnew(f"A{{i}}", "Axis", (q[i], frame.y))
    A.set_ang_vel(frame, u[i] * frame.y)
    com = joint.locatenew(f"c{{i}}", L[i] / 2 * A.z)
    com.v2pt_theory(joint, N, A)
    bodies.append(RigidBody(f"b{{i}}", com, A, m[i], (inertia(A, I[i], I[i], I[i]), com)))
    loads.append((com, -m[i] * g * N.z))
    tip = joint.locatenew(f"t{{i}}", L[i] * A.z)
    tip.v2pt_theory(joint, N, A)
    frame, joint = A, tip
kane = KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=[a.diff() - b for a, b in zip(q, u)])
kane.kanes_equations(bodies, loads)
kane.mass_matrix, kane.forcing
"""
#: the system file ``morphval derive`` reads the same chain from
CHAIN_FILE = """
from morphval.mechanism import described
from morphval.mechanism.examples import cart_chain

CHAIN = described(cart_chain({n}), name="cart_chain")
"""


def _timed(f) -> float:
    t = time.perf_counter()
    f()
    return time.perf_counter() - t


def _best(*fs) -> list[float]:
    """The best of REPEATS wall times of each function, the functions taken in turn."""
    best = [float("inf")] * len(fs)
    for _ in range(REPEATS):
        for i, f in enumerate(fs):
            best[i] = min(best[i], _timed(f))
    return best


class TruncatedRun(RuntimeError):
    """A timed run that did not end ok: its time would be a shorter run's, not the task's."""


def _complete(what: str, statuses) -> None:
    """Raise TruncatedRun unless every run timed ended ``ok``."""
    bad = [s for s in np.atleast_1d(statuses) if s != "ok"]
    if bad:
        raise TruncatedRun(f"bench: {what}: {len(bad)} timed run(s) ended {bad[0]!r}; "
                           f"a ratio of unequal work is not reported")


def _laws():
    """(name, system, its default full-form law, its start) for every system with a law."""
    for name, cls in SYSTEMS.items():
        if cls.default_controller is not None:
            system = cls()
            yield name, system, controllers.make(None, system, "full"), cls.closed_loop_state


def closed_loop(duration: float = DURATION) -> dict:
    out = {}
    for name, system, law, q0 in _laws():
        model = compiled(system)      # the very model ``simulate`` steps (collision off)
        data = mujoco.MjData(model)
        steps = int(round(duration / model.opt.timestep))

        def bare():
            data.qpos[:len(q0)], data.qvel[:] = q0, 0.0
            for _ in range(steps):
                mujoco.mj_step(model, data)
        runs = {}
        t_loop, t_bare, t_stages, t_ode, t_scipy = _best(
            lambda: runs.update(mujoco=simulate(system, controller=law, q0=q0,
                                                duration=duration)), bare,
            lambda: runs.update(stages=simulate(system, controller=law, q0=q0,
                                                duration=duration, stages=True)),
            lambda: runs.update(analytic=simulate(system, engine="analytic", controller=law,
                                                  q0=q0, duration=duration)),
            lambda: _scipy_rollout(system, law, q0, duration))
        _complete(f"{name} closed loop", [r.status for r in runs.values()])
        out[name] = {"steps_per_second": steps / t_loop, "bare_steps_per_second": steps / t_bare,
                     "ratio": t_bare / t_loop, "stages_ratio": t_loop / t_stages}
        out[f"analytic_{name}"] = {"seconds_per_simulated_second": t_ode / duration,
                                   "mujoco_over_analytic": t_loop / t_ode,
                                   "ratio": t_scipy / t_ode}
    return out


def _scipy_rollout(system, law, q0, duration: float, sample: float | None = None):
    """The closed loop as a user would write it for scipy: solve_ivp on the same field,
    with the engine's output samples (``sample``, default as the engine's) by t_eval."""
    from scipy.integrate import solve_ivp

    from .sim.simulate import ODE_ATOL, ODE_RTOL

    field, n = system.equations("full").accelerations_of, len(q0)
    sample = min(duration / 100, 1e-2) if sample is None else sample

    def rhs(t, y):
        q, qd = y[:n], y[n:]
        return np.concatenate([qd, field(q, qd, np.atleast_1d(law(t, q, qd)))])
    return solve_ivp(rhs, (0.0, duration), np.concatenate([q0, np.zeros(n)]), method="DOP853",
                     rtol=ODE_RTOL, atol=ODE_ATOL,
                     t_eval=np.arange(0.0, duration + sample / 2, sample))


def batched(nsim: int = BATCH, duration: float = 1.0) -> dict:
    """Every default law on ``nsim`` runs from about its start, against the floor."""
    out, rng = {}, np.random.default_rng(0)
    for name, system, law, q0 in _laws():
        # within 0.01 of the start every run of every law ends ok (at 0.05, 5 % of the
        # pendubot's diverge and stop stepping, which would flatter the ratio)
        start = np.asarray(q0) + rng.uniform(-0.01, 0.01, (nsim, len(q0)))
        steps = int(round(duration / 1e-3))
        runs = {}
        t_law, t_floor = _best(
            lambda: runs.update(run=batch.closed_loop(system, law, start, np.zeros_like(start),
                                                      duration, record=False)),
            lambda: batch.open_loop_floor(system, nsim, steps))
        _complete(f"{name} batch", runs["run"].status)
        out[name] = {"nsim": nsim, "model_steps_per_second": nsim * steps / t_law,
                     "floor_model_steps_per_second": nsim * steps / t_floor,
                     "ratio": t_floor / t_law}
    return out


def startup_systems() -> tuple[str, ...]:
    """The thesis's own systems (``System.thesis``), in thesis order."""
    return tuple(name for name, cls in SYSTEMS.items() if cls.thesis)


def study_system() -> str:
    """The system whose study is timed: the thesis's first morph with a default law."""
    return next(name for name, cls in SYSTEMS.items()
                if cls.thesis and cls.target is not None and cls.default_controller)


def study_scaling() -> dict:
    """A study of ``study_system`` at 2 and 4 growth values (1, 3, 10, 30 m) on one and
    on two processes."""
    name = study_system()
    values = [1.0, 3.0, 10.0, 30.0]
    times = {}
    for workers in (1, 2):
        for n in (2, 4):
            with tempfile.TemporaryDirectory() as out:
                times[(workers, n)] = _timed(lambda: study.study(
                    name, values=values[:n], out=out, workers=workers))
    return {"system": name,
            "wall_seconds": {f"{w}_workers_{n}_points": t for (w, n), t in times.items()},
            "ratio": times[(1, 4)] / times[(2, 4)]}


def atlas_system() -> str:
    """The system of the atlas's figure: the thesis's first with a default law (both
    loops to time: the cart-pole)."""
    return next(name for name, cls in SYSTEMS.items()
                if cls.thesis and cls.default_controller is not None)


def atlas(name: str | None = None, **settings) -> dict:
    """The atlas of ``name`` (default ``atlas_system``; ``atlas.document`` without its
    other parts, ``settings`` its options, default its defaults) against the bare
    rollouts of its settings."""
    from .atlas import document

    name = atlas_system() if name is None else name
    system = SYSTEMS[name]()
    doc_holder = {}
    t_atlas = _timed(lambda: doc_holder.update(doc=document.document(system, parts=False,
                                                                     **settings)))
    doc = doc_holder["doc"]
    runs = list(_atlas_settings(doc))
    t_bare = _timed(lambda: _bare_rollouts(system, runs, doc["states"]))
    return {"system": name, "settings": len(runs), "states": doc["states"],
            "seconds": t_atlas, "bare_seconds": t_bare, "ratio": t_bare / t_atlas}


def _atlas_settings(doc):
    """(integrator, timestep, steps) of every curve's points of every loop of the atlas."""
    loops = [doc] + ([doc["closed_loop"]] if doc.get("closed_loop") else [])
    for loop in loops:
        curves = list(loop.get("integrators", {}).items())
        if loop.get("law_at_stages"):
            curves.append(("RK4", loop["law_at_stages"]))
        for name, curve in curves:
            for point in curve["points"]:
                yield name, point["timestep"], point["steps"]


def _bare_rollouts(system, runs, states: int) -> None:
    """``mujoco.rollout`` of ``states`` starts at each (integrator, timestep, steps)."""
    import mujoco.rollout

    model = mu.compile_model(system.mjcf("joint"))
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    start = np.zeros((states, mujoco.mj_stateSize(model, spec)))
    start[:, 2] = 0.1          # [time, qpos...]: the second coordinate off its rest
    data = mujoco.MjData(model)
    for integrator, timestep, steps in runs:
        model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
        model.opt.timestep = timestep
        mujoco.rollout.rollout(model, data, start, nstep=steps)


def _process(*args: str) -> None:
    """Run ``python args`` to completion, the on-disk cache off (a timing is of the work,
    not of reading a result an earlier repeat stored); a failure is the bench's error."""
    done = subprocess.run([sys.executable, *args], capture_output=True, text=True,
                          env={**os.environ, cache.ENVIRONMENT: "off"})
    if done.returncode != 0:
        raise RuntimeError(f"python {' '.join(args[:3])} ... exited {done.returncode}: "
                           f"{done.stderr.strip()[-500:]}")


def startup(states: int = STARTUP_STATES) -> dict:
    """``morphval crosscheck`` of ``startup_systems`` as a whole process against a process
    that only imports numpy and MuJoCo; ``morphval --version`` against a bare Python. The
    cross-check runs first: one that fails is the bench's error before any other process
    has run."""
    names = startup_systems()
    t_check, t_floor, t_bare, t_version = _best(
        lambda: _process("-m", "morphval.cli", "crosscheck", *names,
                         "--states", str(states), "--json"),
        lambda: _process("-c", "import numpy, mujoco"),
        lambda: _process("-c", "pass"),
        lambda: _process("-m", "morphval.cli", "--version"))
    return {"systems": len(names), "states": states, "seconds": t_check,
            "floor_seconds": t_floor, "ratio": t_floor / t_check,
            "bare_seconds": t_bare, "version_seconds": t_version,
            "version_ratio": t_bare / t_version}


def stock() -> dict:
    """``morphval crosscheck --mjcf FILE`` of each of ``STOCK_BARS``' files, as a process,
    against its bar."""
    from .mechanism import stock as files

    paths = {os.path.basename(p): p for p in files.files()[0]}
    out = {}
    for name, bar in STOCK_BARS.items():
        (seconds,) = _best(lambda: _process("-m", "morphval.cli", "crosscheck", "--mjcf",
                                            paths[name], "--json"))
        out[name] = {"seconds": seconds, "bar_seconds": bar, "ratio": bar / seconds}
    return out


def derive_chains(links=DERIVE_LINKS) -> dict:
    """``morphval derive`` of a cart with n links against ``KanesMethod`` forming the same
    chain's equations, each as a whole process (module docstring)."""
    out = {}
    with tempfile.TemporaryDirectory() as folder:
        for n in links:
            path = f"{folder}/cart_chain_{n}.py"
            with open(path, "w") as f:
                f.write(CHAIN_FILE.format(n=n))
            derive = ("-m", "morphval.cli", "derive", "--system-file", path, "cart_chain", "--json")
            t_kane, t_derive = _best(lambda: _process("-c", KANE_CHAIN.format(n=n)),
                                     lambda: _process(*derive))
            t_grow = _timed(lambda: _process(*derive, "--grow", "L1"))
            out[str(n)] = {"seconds": t_derive, "kane_seconds": t_kane,
                           "ratio": t_kane / t_derive, "grow_seconds": t_grow,
                           "grow_ratio": DERIVE_GROW_BAR / t_grow}
    return out


def run(progress=print, peers: bool = False) -> dict:
    """Every timing, with a bar over the stages (``morphval.progress``)."""
    doc = {"closed_loop": {}, "analytic": {}}
    with bars.bar(total=8 if peers else 7, desc="bench", unit="stage") as bar:
        progress("timing closed loops against bare stepping ...")
        for key, value in closed_loop().items():
            if key.startswith("analytic_"):
                doc["analytic"][key[len("analytic_"):]] = value
            else:
                doc["closed_loop"][key] = value
        bar.update()
        progress(f"timing every law on batches of {BATCH} against mujoco.rollout ...")
        doc["batched"] = batched()
        bar.update()
        progress("timing a study on one and two processes ...")
        doc["study"] = study_scaling()
        bar.update()
        progress(f"timing the cross-check of {len(startup_systems())} systems as a process ...")
        doc["startup"] = startup()
        bar.update()
        progress(f"timing the cross-check of {', '.join(STOCK_BARS)} as processes ...")
        doc["stock"] = stock()
        bar.update()
        progress(f"timing the atlas of {atlas_system()} against its bare rollouts ...")
        doc["atlas"] = atlas()
        bar.update()
        progress(f"timing derive of a cart with {', '.join(map(str, DERIVE_LINKS))} links "
                 "against KanesMethod ...")
        doc["derive"] = derive_chains()
        bar.update()
        if peers:
            from . import peers as peer_bench
            p = peer_bench.run(progress=progress, held=False)
            doc["peers"] = p["peers"]
            doc["peers_reference"] = {"task": p["task"], "morphval": p["morphval"]}
            bar.update()
    return doc


def table(doc: dict) -> str:
    lines = [f"{'closed loop (one rollout)':<28}{'steps/s':>10}{'bare steps/s':>14}{'ratio':>8}"
             f"{'held/stages':>13}"]
    for name, r in doc["closed_loop"].items():
        lines.append(f"{name:<28}{r['steps_per_second']:>10.0f}{r['bare_steps_per_second']:>14.0f}"
                     f"{r['ratio']:>8.2f}{r['stages_ratio']:>13.2f}")
    lines += ["", f"{'batched closed loop':<28}{'steps/s':>10}{'rollout /s':>14}{'ratio':>8}"]
    for name, r in doc["batched"].items():
        lines.append(f"{name + ', ' + str(r['nsim']) + ' runs':<28}"
                     f"{r['model_steps_per_second']:>10.0f}"
                     f"{r['floor_model_steps_per_second']:>14.0f}{r['ratio']:>8.2f}")
    lines += ["", f"{'analytic ODE (closed loop)':<28}{'s per sim. s':>14}{'MuJoCo/ODE':>12}"
                  f"{'scipy/ODE':>11}"]
    for name, r in doc["analytic"].items():
        lines.append(f"{name:<28}{r['seconds_per_simulated_second']:>14.3f}"
                     f"{r['mujoco_over_analytic']:>12.2f}{r['ratio']:>11.2f}")
    s = doc["study"]
    lines += ["", "study wall time [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in s["wall_seconds"].items()),
              f"study speed-up on two processes (4 points): {s['ratio']:.2f}"]
    if "startup" in doc:
        s = doc["startup"]
        lines += [f"crosscheck of {s['systems']} systems x {s['states']} states as a process: "
                  f"{s['seconds']:.2f} s (python + numpy + mujoco alone: "
                  f"{s['floor_seconds']:.2f} s)",
                  f"morphval --version as a process: {s['version_seconds']:.2f} s (bare "
                  f"python: {s['bare_seconds']:.2f} s)"]
    for name, r in doc.get("stock", {}).items():
        lines.append(f"crosscheck --mjcf {name} as a process: {r['seconds']:.2f} s "
                     f"(bar {r['bar_seconds']:g} s, ratio {r['ratio']:.1f})")
    if "atlas" in doc:
        a = doc["atlas"]
        lines.append(f"atlas of {a['system']} ({a['settings']} settings x {a['states']} states): "
                     f"{a['seconds']:.1f} s, its bare rollouts {a['bare_seconds']:.2f} s "
                     f"(ratio {a['ratio']:.3f})")
    if "derive" in doc:
        lines += ["", f"{'derive, cart with n links':<28}{'derive s':>10}{'Kane s':>9}{'ratio':>8}"
                      f"{'with limit s':>14}{'bar ratio':>11}"]
        for n, r in doc["derive"].items():
            lines.append(f"{n:<28}{r['seconds']:>10.2f}{r['kane_seconds']:>9.2f}{r['ratio']:>8.2f}"
                         f"{r['grow_seconds']:>14.2f}{r['grow_ratio']:>11.2f}")
    if "peers" in doc:
        from . import peers as peer_bench
        lines += ["", peer_bench.table({**doc["peers_reference"], "peers": doc["peers"]})]
    return "\n".join(lines)
