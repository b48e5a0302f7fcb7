"""Rollouts: any system, in any form, in MuJoCo or as the analytic ODE, with an
optional controller in the loop, returned in the thesis's coordinates.

Forms (``systems.base.FORMS``) decide the coordinates and the clock of the
trajectory: ``full`` is the thesis's dimensional coordinates in seconds;
``dimensionless`` the dimensionless ones in dimensionless time t/gamma;
``morphed`` the morphed equations, whose coordinates are the target's
dimensionless ones.

Engines:

``analytic``  the form's equations of motion integrated by scipy's DOP853
              (rtol 1e-11, atol 1e-12 by default), the controller evaluated
              continuously inside the right-hand side;
``mujoco``    the system's MuJoCo model (``joint`` or, for the rolling systems,
              ``contact`` variant) stepped with the model's integrator and
              timestep (RK4 and 1e-3 s unless given), the controller sampled
              once per step (zero-order hold). A dimensionless or morphed run
              steps the dimensional model (for ``morphed``, the target's at the
              limit parameters) and reports the state mapped through the
              dimensionless scaling.

A run ends ``ok``, ``diverged`` or ``invalid``, and it is reported, never raised:
it *diverges* at a non-finite state or input, MuJoCo's bad-qacc/qpos/qvel/ctrl
warnings (autoreset is disabled in every model), a control law's denominator
through zero or changing sign, or a state beyond ``state_limit``; it is
*invalid* when a modelling assumption stops holding (``sim.monitors``). The
trajectory keeps everything up to that time, with the time and the cause, and
``monitors`` holds each monitor's first failure time (or None).
"""
from __future__ import annotations

import contextlib
import math

import mujoco
import numpy as np
from scipy.integrate import DOP853

from controllers.base import ControllerSingularity

from .. import errors as E
from .. import progress
from ..systems import FORMS, System
from ..systems import mjcf_util as mu
from .monitors import Monitors, Stop
from .plant import reduction
from .trajectory import Trajectory

ODE_RTOL, ODE_ATOL = 1e-11, 1e-12
STATE_LIMIT = 1e6
#: the most steps (or output samples) one rollout may take: 1e7 is ~3 h of RK4 at
#: 1e-3 s of model time in ~2 min of wall time; beyond it is an input error
MAX_STEPS = 10_000_000
#: rollouts of at least this many MuJoCo steps (~2 s of wall time) show a progress bar
PROGRESS_STEPS = 100_000
#: the shortest rollout, in the form's time units (a tenth of a microsecond)
MIN_DURATION = 1e-7
ENGINES = ("mujoco", "analytic")
INTEGRATORS = ("RK4", "Euler", "implicit", "implicitfast")
BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL)


class Diverged(Exception):
    """Raised inside a rollout to stop it; reported in the Trajectory."""


def _check_state(t, q, qd, limit):
    """Raise Diverged for a non-finite state or one whose norm exceeds ``limit``.

    One dot product per call (NaN fails the comparison): this runs every step.
    """
    size = q.dot(q) + qd.dot(qd)
    if not size <= limit * limit:
        if not math.isfinite(size):
            raise Diverged(f"non-finite state at t = {t:.6g}")
        raise Diverged(f"state beyond {limit:g} (unbounded)")


def _control(controller, t, q, qd, m):
    """The controller's input, zero without one; a non-finite input is a divergence."""
    if controller is None:
        return np.zeros(m)
    u = np.atleast_1d(np.asarray(controller(t, q, qd), dtype=float))
    if u.shape != (m,) or not np.all(np.isfinite(u)):
        raise Diverged(f"controller gave a non-finite or misshapen input {u} at t = {t:.6g}")
    return u


def simulate(system: System, *, form: str = "full", engine: str = "mujoco",
             variant: str = "joint", controller=None, q0=None, qd0=None,
             duration: float = 5.0, timestep: float | None = None, integrator: str = "RK4",
             sample: float | None = None, family: str | None = None,
             rtol: float = ODE_RTOL, atol: float = ODE_ATOL,
             state_limit: float = STATE_LIMIT, plant: System | None = None,
             hold: float | None = None) -> Trajectory:
    """Roll ``system`` out for ``duration`` (in the form's time units) from (q0, qd0).

    ``controller(t, q, qd) -> u`` acts in the form's coordinates and units;
    without one the inputs are zero. ``sample`` is the output interval of the
    analytic engine (default: every 1/100 of the duration, at most 1e-2);
    MuJoCo reports every step. ``plant``, a system of the same kind, is the
    true physics where it differs from the nominal ``system`` that defines the
    coordinates and that the controller knows (the two-link arm's unknown
    load): it is then integrated in dimensional form and mapped through the
    nominal scaling. ``hold`` (analytic engine only): the law is evaluated every
    ``hold`` (the form's time units) and its input held in between, the zero-order
    hold MuJoCo applies per step (``None``: the law acts continuously). Every
    argument is checked (``errors.InputError``).
    """
    if not isinstance(system, System):
        raise E.InputError("system", f"must be a System, got {type(system).__name__}")
    E.choice("form", form, FORMS)
    system.check_form(form)
    E.choice("engine", engine, ENGINES)
    E.choice("variant", variant, system.behind(form, family).variants)
    if controller is not None and not callable(controller):
        raise E.InputError("controller", f"must be callable as u(t, q, qd), got {controller!r}")
    if plant is not None and type(plant) is not type(system):
        raise E.InputError("plant", f"must be a {type(system).__name__} like the system, "
                           f"got {type(plant).__name__}")
    state_limit = E.real("state_limit", state_limit, lo=0, hi=1e12, lo_open=True)
    coords = system.form_coordinates(form)
    q0 = np.zeros(len(coords)) if q0 is None else E.vector("q0", q0, len(coords), limit=state_limit)
    qd0 = (np.zeros(len(coords)) if qd0 is None
           else E.vector("qd0", qd0, len(coords), limit=state_limit))
    duration = E.real("duration", duration, lo=MIN_DURATION)
    if engine == "analytic":
        if variant != "joint":
            raise E.InputError("variant", "the analytic engine has only the joint variant")
        rtol = E.real("rtol", rtol, lo=1e-14, hi=1e-2)
        atol = E.real("atol", atol, lo=1e-300, hi=1.0)
        sample = (min(duration / 100, 1e-2) if sample is None
                  else E.real("sample", sample, lo=0, hi=duration, lo_open=True))
        _check_steps(duration / sample, "duration / sample")
        if hold is not None:
            hold = E.real("hold", hold, lo=0, hi=duration, lo_open=True)
            _check_steps(duration / hold, "duration / hold")
        run = _run_ode(system, form, family, plant, controller, q0, qd0, duration, sample,
                       rtol, atol, state_limit, hold)
        settings = {"method": "DOP853", "rtol": rtol, "atol": atol, "hold": hold}
    else:
        if hold is not None:
            raise E.InputError("hold", "MuJoCo holds the input over each step already; "
                               "hold is for the analytic engine")
        E.choice("integrator", integrator, INTEGRATORS)
        if timestep is not None:
            timestep = E.real("timestep", timestep, lo=1e-7, hi=0.1)
        run = _run_mujoco(system, form, variant, controller, q0, qd0, duration, timestep,
                          integrator, family, state_limit, plant)
        settings = run.pop("settings")
    return Trajectory(system, form, engine, variant,
                      getattr(controller, "name", None) if controller else None,
                      family=system.family(family) if form == "morphed" else None,
                      settings=settings, **run)


def _check_steps(steps: float, what: str) -> None:
    if steps > MAX_STEPS:
        raise E.InputError("duration", f"{what} = {steps:.3g} steps exceeds the limit of "
                           f"{MAX_STEPS:g} per rollout")


# --------------------------------------------------------------------------
def _model_systems(system, form, family, plant):
    """(nominal, true) dimensional systems behind a form (``System.behind``)."""
    return system.behind(form, family), (plant or system).behind(form, family)


def _ode_field(system, form, family, plant):
    """q'' = f(q, q', u) in the form's coordinates."""
    if plant is None:
        return system.equations(form, family=family).accelerations_of
    nominal, true = _model_systems(system, form, family, plant)
    full = true.equations("full").accelerations_of
    if form == "full":
        return full
    sc = nominal.scaling()

    def accelerations(qn, qnd, un):
        q, qd = sc.state_back(qn, qnd)
        return sc.acceleration(full(q, qd, sc.input_back(un)))
    return accelerations


def _dimensional(nominal: System, form: str):
    """(q, qd, u) of the form -> dimensional, through the nominal scaling."""
    if form == "full":
        return lambda q, qd, u: (q, qd, u)
    sc = nominal.scaling()
    return lambda q, qd, u: (*sc.state_back(q, qd), sc.input_back(u))


class _Done(Exception):
    """The held-law integration reached the end."""


class _Failed(Exception):
    """A failing evaluation inside a long step: the last accepted (t, y) and sample index."""

    def __init__(self, t, y, k, cause):
        super().__init__(str(cause))
        self.t, self.y, self.k, self.cause = t, np.array(y), k, cause


def _run_ode(system, form, family, plant, controller, q0, qd0, duration, sample, rtol, atol,
             limit, hold=None):
    field = _ode_field(system, form, family, plant)
    nominal, true = _model_systems(system, form, family, plant)
    to_dimensional = _dimensional(nominal, form)
    monitors = Monitors(true, "analytic", "joint", controller)
    n, m = len(q0), len(system.inputs)
    times = np.arange(0.0, duration + sample / 2, sample)

    held = []  # under a zero-order hold: the input of the current interval

    def inputs(t, q, qd):
        return held[-1] if held else _control(controller, t, q, qd, m)

    failed_at = []

    def rhs(t, y):
        q, qd = y[:n], y[n:]
        try:
            monitors.check_law(t, q, qd)  # at every stage: the solver stalls at the pole
            return np.concatenate([qd, field(q, qd, inputs(t, q, qd))])
        except (Diverged, ControllerSingularity, np.linalg.LinAlgError):
            failed_at.append(float(t))
            raise

    def keep(t, y):
        """Check the sample at t, then record it."""
        q, qd = y[:n], y[n:]
        _check_state(t, q, qd, limit)
        u = inputs(t, q, qd)
        monitors.check(t, *to_dimensional(q, qd, u))
        ts.append(t), ys.append(y), us.append(u)

    def integrate(t0, y0, k, max_step, end=duration):
        """Step from (t0, y0) to ``end``, keeping the samples from index k; returns the
        solver and the next sample's index."""
        solver = DOP853(rhs, t0, y0, end, rtol=rtol, atol=atol, max_step=max_step)
        while solver.status == "running":
            try:
                message = solver.step()
            except (Diverged, ControllerSingularity, np.linalg.LinAlgError) as exc:
                raise _Failed(solver.t, solver.y, k, exc) from exc
            if solver.status == "failed":
                raise Diverged(f"integrator failed: {message}")
            dense = solver.dense_output()
            while k < len(times) and times[k] <= solver.t + 1e-12:
                keep(float(times[k]), dense(times[k]))
                k += 1
            _check_state(solver.t, solver.y[:n], solver.y[n:], limit)
        return solver, k

    def held_law():
        """The law sampled every ``hold`` and held between (MuJoCo's ctrl per step)."""
        t, y, k = 0.0, ys[0], 1
        for t0 in np.arange(0.0, duration, hold):
            held[:] = [_control(controller, t0, y[:n], y[n:], m)]
            try:
                solver, k = integrate(t0, y, k, np.inf, min(t0 + hold, duration))
            except _Failed as failed:
                raise failed.cause from None
            y = solver.y

    ts, ys, us = [], [], []
    status, at, cause = "ok", None, None
    try:
        keep(0.0, np.concatenate([q0, qd0]))
        if hold is not None:
            held_law()
            raise _Done
        try:  # steps as long as the tolerances allow (DOP853's dense output gives the samples)
            integrate(0.0, ys[0], 1, np.inf)
        except _Failed as failed:  # find where it fails to within a sample: step again from
            failed_at.clear()      # the last accepted state, at most a sample at a time
            try:
                integrate(failed.t, failed.y, failed.k, sample)
            except _Failed as again:
                raise again.cause from None
    except _Done:
        pass
    except Stop as stop:
        status, at, cause = stop.status, monitors.first[stop.monitor], stop.cause
    except (Diverged, ControllerSingularity, np.linalg.LinAlgError) as exc:
        # the time of the failing evaluation: within one sample after the last kept one
        status, at = "diverged", failed_at[0] if failed_at else float(ts[-1] if ts else 0)
        cause = monitors.singular_cause() or str(exc)
        if monitors.first.get("singular_law") is not None:
            at = monitors.first["singular_law"]
    y = np.array(ys).reshape(len(ys), 2 * n)
    return dict(t=np.array(ts), q=y[:, :n], qd=y[:, n:], u=np.array(us).reshape(len(ts), m),
                status=status, diverged_at=at, cause=cause, monitors=monitors.first)


# --------------------------------------------------------------------------
class _MujocoRun:
    """A compiled model with the map between its state and the form's coordinates."""

    def __init__(self, system, form, variant, timestep, integrator, family, plant):
        nominal, self.plant_system = _model_systems(system, form, family, plant)
        root = self.plant_system.mjcf(variant)
        if timestep is not None:
            root.option.timestep = timestep
        root.option.integrator = integrator
        self.model = mu.compile_model(root)
        self.data = mujoco.MjData(self.model)
        self.variant, self.n = variant, len(system.coordinates)
        self.scaling = None if form == "full" else nominal.scaling()
        self.J = reduction(self.model, self.n) if variant == "joint" else None

    def set_state(self, q, qd):
        """Place the model at the form's state (q, qd)."""
        if self.scaling is not None:
            q, qd = self.scaling.state_back(q, qd)
        if self.variant == "joint":
            self.data.qpos[:], self.data.qvel[:] = self.J @ q, self.J @ qd
        else:
            self.plant_system.contact_set_state(self.model, self.data, q, qd)
        mujoco.mj_forward(self.model, self.data)

    def dimensional_state(self):
        """The thesis's dimensional (q, qd) now."""
        if self.variant == "joint":
            return self.data.qpos[:self.n].copy(), self.data.qvel[:self.n].copy()
        return self.plant_system.contact_state(self.model, self.data)

    def to_form(self, q, qd):
        return (q, qd) if self.scaling is None else self.scaling.state(q, qd)

    def clock(self):
        return self.data.time / (1.0 if self.scaling is None else self.scaling.gamma)

    def dimensional_input(self, u_form):
        return u_form if self.scaling is None else self.scaling.input_back(u_form)


@contextlib.contextmanager
def _mujoco_warnings_as_results():
    """MuJoCo's warnings are read off ``data.warning`` and reported as the run's status;
    its own log line ("The simulation is unstable") would only repeat them on stderr."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda message: None)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


def _run_mujoco(system, form, variant, controller, q0, qd0, duration, timestep,
                integrator, family, limit, plant):
    with _mujoco_warnings_as_results():
        return _step_mujoco(system, form, variant, controller, q0, qd0, duration, timestep,
                            integrator, family, limit, plant)


def _step_mujoco(system, form, variant, controller, q0, qd0, duration, timestep,
                 integrator, family, limit, plant):
    run = _MujocoRun(system, form, variant, timestep, integrator, family, plant)
    model, data = run.model, run.data
    monitors = Monitors(run.plant_system, "mujoco", variant, controller,
                        model=model if variant == "joint" else None, J=run.J)
    m = model.nu
    run.set_state(q0, qd0)
    dt_form = model.opt.timestep / (1.0 if run.scaling is None else run.scaling.gamma)
    _check_steps(duration / dt_form, "duration / timestep")
    steps = int(round(duration / dt_form))
    ts, qs, qds, us = [], [], [], []
    status, at, cause = "ok", None, None
    t = 0.0
    bar = progress.bar(total=steps, desc=f"{system.name} ({form})", unit="step",
                       disable=steps < PROGRESS_STEPS or not progress.enabled())
    try:
        for k in range(steps + 1):
            if k % 1000 == 0 and k:
                bar.update(1000)
            t = run.clock()
            q_dim, qd_dim = run.dimensional_state()
            q, qd = run.to_form(q_dim, qd_dim)
            _check_state(t, q, qd, limit)
            monitors.check_law(t, q, qd)
            u = _control(controller, t, q, qd, m)
            data.ctrl[:] = u_dim = run.dimensional_input(u)
            monitors.check(t, q_dim, qd_dim, u_dim, mj=(model, data))
            ts.append(t), qs.append(q), qds.append(qd), us.append(u)
            if len(ts) > steps:
                break
            mujoco.mj_step(model, data)
            for w in BAD_WARNINGS:
                if data.warning[w].number:
                    raise Diverged(f"MuJoCo warning {w.name} at "
                                   f"t = {run.clock():.6g}")
    except Stop as stop:
        status, at, cause = stop.status, monitors.first[stop.monitor], stop.cause
    except (Diverged, ControllerSingularity) as exc:
        status, at, cause = "diverged", float(t), str(exc)
    finally:
        bar.close()
    n = run.n
    settings = {"integrator": integrator, "timestep": float(model.opt.timestep),
                "variant": variant, "model": run.plant_system.name}
    return dict(t=np.array(ts), q=np.array(qs).reshape(len(ts), n),
                qd=np.array(qds).reshape(len(ts), n), u=np.array(us).reshape(len(ts), m),
                status=status, diverged_at=at, cause=cause, monitors=monitors.first,
                settings=settings)
