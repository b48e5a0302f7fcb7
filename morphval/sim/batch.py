"""Closed loop across a batch: many rollouts of one model stepped together by
``mujoco.batch`` on both cores, the control law evaluated once per tick for all.

Every thesis law is elementwise (``controllers.base``): given the batch's
states as one array per coordinate it returns one array per input, so the
Python cost of a call is shared by every simulation. A run is judged per
simulation as ``simulate`` judges one: it *diverges* at a non-finite or
unbounded state, a non-finite input (a law's guard turns a singular entry into
NaN), a denominator of the law changing sign (``singular_law``) or MuJoCo's
bad-acceleration warnings; any other MuJoCo warning makes it *invalid*. A
simulation that failed stops there (the others go on), with its time and cause.

Studies and basins need no trajectory, only whether each run settled: with
``goal`` given, ``goal_error`` keeps each run's max-norm distance from it at the
samples of the run's last ``tail`` (a fraction; a sample more at the start), so
that the caller judges it with ``studies.verdict.settled``, the one judgement of
"stabilized" (this layer judges nothing: studies use sim, not the reverse).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import mujoco.batch
import mujoco.rollout
import numpy as np

from ..errors import InputError, choice, real
from ..systems import System
from .plant import compiled, reduction
from .simulate import BAD_WARNINGS, INTEGRATORS, STATE_LIMIT, mujoco_warnings_as_results

@dataclass
class BatchRun:
    """n_sim closed loops in the coordinates and clock of their form.

    ``t`` (steps + 1,); ``q``, ``qd`` (steps + 1, n_sim, n) when recorded, else None;
    ``final_q``, ``final_qd`` (n_sim, n): the last sample each run kept; ``status``
    (n_sim,) of ``ok``, ``diverged`` or ``invalid``; ``diverged_at`` (n_sim,), NaN
    where ok; ``cause`` per run (None where ok); ``goal_error`` (k, n_sim) with a
    goal: the distance to it at the last k samples of ``t`` (module docstring).
    """

    t: np.ndarray
    q: np.ndarray | None
    qd: np.ndarray | None
    final_q: np.ndarray
    final_qd: np.ndarray
    status: np.ndarray
    diverged_at: np.ndarray
    cause: list
    goal_error: np.ndarray | None = None


class _Maps:
    """The affine maps between the model's dimensional state and the form's (elementwise)."""

    def __init__(self, system: System, form: str, family, model):
        nominal = system.behind(form, family)
        sc = None if form == "full" else nominal.scaling()
        n = len(system.coordinates)
        self.S = np.ones(n) if sc is None else sc.S
        self.q0 = np.zeros(n) if sc is None else sc.q0
        self.gamma = 1.0 if sc is None else sc.gamma
        self.s_u = np.ones(model.nu) if sc is None else sc.s_u

    def to_form(self, q, qd):
        return self.S * (q - self.q0), self.gamma * self.S * qd

    def to_model(self, q, qd):
        return q / self.S + self.q0, qd / (self.gamma * self.S)


def closed_loop(system: System, law, q0, qd0, duration: float, *, form: str = "full",
                family: str | None = None, record: bool = True, goal=None,
                tail: float = 1.0, state_limit: float = STATE_LIMIT,
                timestep: float | None = None, integrator: str | None = None,
                nthread: int = 2) -> BatchRun:
    """Run ``law`` (an elementwise ``controllers.base.Controller`` of ``form``, or None)
    on n_sim copies of the system's joint model from the rows of q0, qd0 (n_sim, n) in
    the form's coordinates, for ``duration`` in the form's time units; with ``goal``
    (n,), keep the distance to it over the last ``tail`` of the run (``goal_error``).
    ``timestep`` and ``integrator`` (default: the model's own) set the model's."""
    if integrator is not None:
        integrator = choice("integrator", integrator, INTEGRATORS)
    model = compiled(system.behind(form, family), "joint", timestep, integrator)
    maps = _Maps(system, form, family, model)
    n = len(system.coordinates)
    q0, qd0 = _starts("q0", q0, n, state_limit), _starts("qd0", qd0, n, state_limit)
    if q0.shape != qd0.shape:
        raise InputError("qd0", f"must have the shape of q0 {q0.shape}, got {qd0.shape}")
    duration = real("duration", duration, lo=0, lo_open=True)
    tail = real("tail", tail, lo=0.0, hi=1.0)
    with mujoco_warnings_as_results(), np.errstate(all="ignore"):
        return _Ticks(model, maps, law, q0, qd0, duration, record, goal, state_limit,
                      nthread).run(tail)


def _starts(name, rows, n, limit) -> np.ndarray:
    """(n_sim, n) finite starts of magnitude at most ``limit``, checked."""
    rows = np.atleast_2d(np.asarray(rows, dtype=float))
    if rows.ndim != 2 or rows.shape[1] != n or len(rows) == 0:
        raise InputError(name, f"must be rows of {n} numbers, got shape {rows.shape}")
    if not np.all(np.abs(rows) <= limit):
        raise InputError(name, f"must be finite with magnitudes at most {limit:g}")
    return rows


class _Ticks:
    """The batch stepped tick by tick, each run judged as it goes (module docstring)."""

    def __init__(self, model, maps, law, q0, qd0, duration, record, goal, limit, nthread):
        self.model, self.maps, self.law, self.limit = model, maps, law, limit
        self.nsim, self.n = q0.shape
        self.dt = model.opt.timestep / maps.gamma
        self.steps = int(round(duration / self.dt))
        self.batch = mujoco.batch.Batch(model, nsim=self.nsim, nthread=nthread)
        qpos, qvel = self.batch.bind("qpos"), self.batch.bind("qvel")
        J = reduction(model, self.n)
        q, qd = maps.to_model(q0, qd0)
        qpos[:], qvel[:] = q @ J.T, qd @ J.T
        self.batch.forward()
        self.goal = None if goal is None else np.asarray(goal, float)
        self.record = record
        self.active = np.ones(self.nsim, bool)
        self.status = np.full(self.nsim, "ok", dtype=object)
        self.at = np.full(self.nsim, np.nan)
        self.cause = [None] * self.nsim
        self.signs = None

    def fail(self, mask, t, status, cause):
        """Stop the active runs in ``mask`` at time t."""
        mask = mask & self.active
        for i in np.flatnonzero(mask):
            self.status[i], self.at[i], self.cause[i] = status, t, f"{cause} at t = {t:.6g}"
        self.active &= ~mask

    def run(self, tail: float) -> BatchRun:
        b, n, steps = self.batch, self.n, self.steps
        qpos, qvel, ctrl = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl")
        shape = (steps + 1, self.nsim, n)
        qs, qds = (np.empty(shape), np.empty(shape)) if self.record else (None, None)
        final_q, final_qd = np.empty((self.nsim, n)), np.empty((self.nsim, n))
        start = max(0, steps - math.ceil(tail * steps) - 1)   # a sample more than the tail
        errors = None if self.goal is None else np.empty((steps + 1 - start, self.nsim))
        clock, times = b.bind("time").reshape(-1), np.empty(steps + 1)   # MuJoCo's own time
        for k in range(steps + 1):
            times[k] = t = clock[np.argmax(self.active)] / self.maps.gamma
            q, qd = self.maps.to_form(qpos[:, :n], qvel[:, :n])
            self.check_state(q, qd, t)
            final_q[self.active], final_qd[self.active] = q[self.active], qd[self.active]
            if self.record:
                qs[k], qds[k] = q, qd
            if errors is not None and k >= start:
                errors[k - start] = np.max(np.abs(q - self.goal), axis=1)
            if k == steps or not self.active.any():
                break
            ctrl[:] = self.inputs(t, q, qd) / self.maps.s_u
            b.step(np.flatnonzero(self.active))
            self.check_warnings(t, clock[np.argmax(self.active)] / self.maps.gamma)
        if errors is not None:
            errors = errors[:max(0, k + 1 - start)]
        return BatchRun(times[:k + 1], qs, qds, final_q, final_qd,
                        self.status.astype(str), self.at, self.cause, errors)

    def check_state(self, q, qd, t):
        size = np.einsum("ij,ij->i", q, q) + np.einsum("ij,ij->i", qd, qd)
        beyond = ~(size <= self.limit ** 2)   # NaN fails the comparison too
        if beyond.any():
            self.fail(~np.isfinite(size), t, "diverged", "non-finite state")
            self.fail(beyond, t, "diverged", f"state beyond {self.limit:g} (unbounded)")
        if self.law is None:
            return
        signs = {k: np.copysign(1.0, v) for k, v in self.law.denominators(q.T, qd.T).items()}
        if self.signs is not None:
            for name, s in signs.items():
                self.fail(s != self.signs[name], t, "diverged",
                          f"control law singular: {name} changed sign (through zero)")
        self.signs = signs

    def inputs(self, t, q, qd):
        """The law's inputs for every run (zero for the runs that stopped)."""
        if self.law is None:
            return np.zeros((self.nsim, self.model.nu))
        u = np.column_stack([np.broadcast_to(x, (self.nsim,))
                             for x in self.law.inputs(t, tuple(q.T), tuple(qd.T))])
        self.fail(~np.isfinite(u).all(axis=1), t, "diverged", "controller gave a non-finite input")
        u[~self.active] = 0.0
        return u

    def check_warnings(self, t, t_next):
        """MuJoCo's warnings of the step from t to t_next: a bad one diverges a run at t
        (the state it stepped from is its last), any other invalidates it at t_next."""
        counts = self.batch.warning[:, :, 1]
        if not counts.any():
            return
        for w in BAD_WARNINGS:
            self.fail(counts[:, int(w)] > 0, t, "diverged", f"MuJoCo warning {w.name}")
        for i in np.flatnonzero(counts.any(axis=1) & self.active):
            name = mujoco.mjtWarning(int(np.flatnonzero(counts[i])[0])).name
            self.fail(np.arange(self.nsim) == i, t_next, "invalid", f"MuJoCo warning {name}")


def open_loop_floor(system: System, nsim: int, steps: int, *, nthread: int = 2) -> None:
    """``mujoco.rollout`` of the same model with no law: the reference for ``closed_loop``."""
    model = compiled(system, "joint")
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.zeros((nsim, mujoco.mj_stateSize(model, spec)))
    state[:, 2] = 0.1          # [time, qpos...]: the second coordinate off its rest
    mujoco.rollout.rollout(model, datas, state, nstep=steps, skip_checks=False)
