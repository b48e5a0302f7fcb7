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

Divergence stops a run and is reported, never raised: a non-finite state,
MuJoCo's bad-qacc/qpos/qvel warnings (autoreset is disabled in every model),
a controller denominator through zero (``ControllerSingularity``), or a state
beyond ``state_limit``. The trajectory keeps everything up to that time.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
from scipy.integrate import DOP853

from controllers.base import ControllerSingularity

from ..systems import mjcf_util as mu
from .plant import reduction
from ..systems import System
from .trajectory import Trajectory

ODE_RTOL, ODE_ATOL = 1e-11, 1e-12
STATE_LIMIT = 1e6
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


def _initial(system: System, form: str, q0, qd0):
    coords = system.form_coordinates(form)
    n = len(coords)
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, float)
    if q0.shape != (n,) or qd0.shape != (n,):
        raise ValueError(f"initial state of {system.name} needs {n} coordinates {coords}")
    if not (np.all(np.isfinite(q0)) and np.all(np.isfinite(qd0))):
        raise ValueError("initial state must be finite")
    return coords, q0, qd0


def simulate(system: System, *, form: str = "full", engine: str = "mujoco",
             variant: str = "joint", controller=None, q0=None, qd0=None,
             duration: float = 5.0, timestep: float | None = None, integrator: str = "RK4",
             sample: float | None = None, family: str | None = None,
             rtol: float = ODE_RTOL, atol: float = ODE_ATOL,
             state_limit: float = STATE_LIMIT, plant: System | None = None) -> Trajectory:
    """Roll ``system`` out for ``duration`` (in the form's time units) from (q0, qd0).

    ``controller(t, q, qd) -> u`` acts in the form's coordinates and units;
    without one the inputs are zero. ``sample`` is the output interval of the
    analytic engine (default: every 1/100 of the duration, at most 1e-2);
    MuJoCo reports every step. ``plant``, a system of the same kind, is the
    true physics where it differs from the nominal ``system`` that defines the
    coordinates and that the controller knows (the two-link arm's unknown
    load): it is then integrated in dimensional form and mapped through the
    nominal scaling.
    """
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration must be positive and finite, got {duration}")
    _, q0, qd0 = _initial(system, form, q0, qd0)
    if engine == "analytic":
        if variant != "joint":
            raise ValueError("the analytic engine has no contact variant")
        run = _run_ode(_ode_field(system, form, family, plant), len(system.inputs), controller,
                       q0, qd0, duration, sample, rtol, atol, state_limit)
        settings = {"method": "DOP853", "rtol": rtol, "atol": atol}
    elif engine == "mujoco":
        run = _run_mujoco(system, form, variant, controller, q0, qd0, duration, timestep,
                          integrator, family, state_limit, plant)
        settings = run.pop("settings")
    else:
        raise ValueError(f"engine must be mujoco or analytic, got {engine!r}")
    return Trajectory(system, form, engine, variant,
                      getattr(controller, "name", None) if controller else None,
                      family=system.family(family) if form == "morphed" else None,
                      settings=settings, **run)


# --------------------------------------------------------------------------
def _model_systems(system, form, family, plant):
    """(nominal, true) dimensional systems behind a form (``System.behind``)."""
    return system.behind(form, family), (plant or system).behind(form, family)


def _ode_field(system, form, family, plant):
    """q'' = f(q, q', u) in the form's coordinates."""
    if plant is None:
        return system.equations(form, family=family).accelerations
    nominal, true = _model_systems(system, form, family, plant)
    full = true.equations("full").accelerations
    if form == "full":
        return full
    sc = nominal.scaling()

    def accelerations(qn, qnd, un):
        q, qd = sc.state_back(qn, qnd)
        return sc.acceleration(full(q, qd, sc.input_back(un)))
    return accelerations


def _run_ode(field, m, controller, q0, qd0, duration, sample, rtol, atol, limit):
    n = len(q0)
    sample = sample or min(duration / 100, 1e-2)
    times = np.arange(0.0, duration + sample / 2, sample)

    def inputs(t, q, qd):
        return _control(controller, t, q, qd, m)

    failed_at = []

    def rhs(t, y):
        q, qd = y[:n], y[n:]
        try:
            return np.concatenate([qd, field(q, qd, inputs(t, q, qd))])
        except (Diverged, ControllerSingularity, np.linalg.LinAlgError):
            failed_at.append(float(t))
            raise

    ts, ys, us = [0.0], [np.concatenate([q0, qd0])], []
    status, at, cause = "ok", None, None
    try:
        us.append(inputs(0.0, q0, qd0))
        solver = DOP853(rhs, 0.0, ys[0], duration, rtol=rtol, atol=atol, max_step=sample)
        k = 1
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed":
                raise Diverged(f"integrator failed: {message}")
            dense = solver.dense_output()
            while k < len(times) and times[k] <= solver.t + 1e-12:
                y = dense(times[k])
                _check_state(times[k], y[:n], y[n:], limit)
                ts.append(times[k]), ys.append(y), us.append(inputs(times[k], y[:n], y[n:]))
                k += 1
            _check_state(solver.t, solver.y[:n], solver.y[n:], limit)
    except (Diverged, ControllerSingularity, np.linalg.LinAlgError) as exc:
        # the time of the failing evaluation: within one sample after the last kept one
        status, at, cause = "diverged", (failed_at[0] if failed_at else float(ts[-1])), str(exc)
        ys, ts = ys[:len(us)], ts[:len(us)]
    y = np.array(ys)
    return dict(t=np.array(ts), q=y[:, :n], qd=y[:, n:], u=np.array(us).reshape(len(ts), m),
                status=status, diverged_at=at, cause=cause)


# --------------------------------------------------------------------------
class _MujocoRun:
    """A compiled model with the map between its state and the form's coordinates."""

    def __init__(self, system, form, variant, timestep, integrator, family, plant):
        nominal, self.plant_system = _model_systems(system, form, family, plant)
        if variant not in self.plant_system.variants:
            raise ValueError(f"variant of {self.plant_system.name} must be one of "
                             f"{', '.join(self.plant_system.variants)}, got {variant!r}")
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

    def state(self):
        """The form's (q, qd) now."""
        if self.variant == "joint":
            q, qd = self.data.qpos[:self.n].copy(), self.data.qvel[:self.n].copy()
        else:
            q, qd = self.plant_system.contact_state(self.model, self.data)
        return (q, qd) if self.scaling is None else self.scaling.state(q, qd)

    def clock(self):
        return self.data.time / (1.0 if self.scaling is None else self.scaling.gamma)

    def set_input(self, u_form):
        self.data.ctrl[:] = u_form if self.scaling is None else self.scaling.input_back(u_form)


def _run_mujoco(system, form, variant, controller, q0, qd0, duration, timestep,
                integrator, family, limit, plant):
    run = _MujocoRun(system, form, variant, timestep, integrator, family, plant)
    model, data = run.model, run.data
    m = model.nu
    run.set_state(q0, qd0)
    dt_form = model.opt.timestep / (1.0 if run.scaling is None else run.scaling.gamma)
    steps = int(round(duration / dt_form))
    ts, qs, qds, us = [], [], [], []
    status, at, cause = "ok", None, None
    t = 0.0
    try:
        for _ in range(steps + 1):
            t = run.clock()
            q, qd = run.state()
            _check_state(t, q, qd, limit)
            u = _control(controller, t, q, qd, m)
            ts.append(t), qs.append(q), qds.append(qd), us.append(u)
            if len(ts) > steps:
                break
            run.set_input(u)
            mujoco.mj_step(model, data)
            for w in BAD_WARNINGS:
                if data.warning[w].number:
                    raise Diverged(f"MuJoCo warning {w.name} at "
                                   f"t = {data.time:.6g} s")
    except (Diverged, ControllerSingularity) as exc:
        status, at, cause = "diverged", float(t), str(exc)
        ts, qs, qds, us = ts[:len(us)], qs[:len(us)], qds[:len(us)], us
    settings = {"integrator": integrator, "timestep": float(model.opt.timestep),
                "variant": variant, "model": run.plant_system.name}
    return dict(t=np.array(ts), q=np.array(qs), qd=np.array(qds),
                u=np.array(us).reshape(len(ts), m), status=status, diverged_at=at,
                cause=cause, settings=settings)
