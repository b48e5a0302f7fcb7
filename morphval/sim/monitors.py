"""Validity monitors: every modelling assumption a rollout rests on, checked as it runs.

A rollout can go wrong in two ways, and both are results, never exceptions:
it *diverges* (non-finite numbers, MuJoCo's bad-acceleration warnings, a
control law through its singularity), or it stays finite but *leaves its
model's validity* (status ``invalid``): the ball would need more friction than
the track gives, loses contact, leaves the beam; an unforced run stops
conserving energy; MuJoCo reports any other warning. Each monitor below is
checked at every MuJoCo step, or at every output sample of the analytic engine,
and the run stops at the first failure, named with its time and cause.

``rolling`` (the rolling systems, ``System.rolls``; analytic engine, joint variant): the
ball centre c(q) (eqs 3.1.5-3.1.6, 3.2.1-3.2.2) accelerates as a_c = J q'' + q'^T
(d^2 c/dq^2) q' with q'' from the equations of motion, so the track must push on
the ball with F = m (a_c + g y^) (the only other force on it is its weight):
normal component N = F . n and tangential F_t = F . t at the contact normal n.
Rolling without slip needs N > 0 and |F_t| <= mu N, mu the contact variant's
friction coefficient (``System.friction``).
``contact`` (contact variant): MuJoCo's own contact between ball and track
exists (their gap below ``CONTACT_GAP`` of the ball's radius) and does not slide
(slip speed below ``SLIP_SPEED``).
``on_track``: the ball's contact point lies on the track (``System.on_track``).
``energy`` (unforced runs, joint variant or analytic): |E - E0| stays below
``ENERGY_DRIFT`` of the run's energy scale (largest kinetic energy plus range
of potential energy so far), E from MuJoCo's energy of the joint model.
``singular_law`` (a law that declares ``Controller.denominators``): no denominator changes sign
between two steps; a sign change is the law's singularity, so it is named as
the cause (status ``diverged``) before the huge inputs it causes reach MuJoCo.
``mujoco_warnings`` (MuJoCo engine): any warning MuJoCo raises other than the
bad-acceleration ones, which are divergences.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from controllers.base import Controller

from .contact import slip_speed

#: an unforced run's energy may drift by this fraction of its energy scale. Measured
#: drifts over 5 s of every system from random states (RK4, 1e-3 s; DOP853 at rtol
#: 1e-11) stay below 1e-6 (the rolling joint variants' soft spin tie dissipates
#: least of all); 1e-3 is a thousand-fold margin and catches RK4 losing 70 % of a
#: cart-pole spun at 3000 rad/s within a step.
ENERGY_DRIFT = 1e-3
#: the contact variant's ball slides when its contact point moves faster than this
#: over the track [m/s]; soft contact creeps at ~1e-5 m/s while it rolls (measured).
SLIP_SPEED = 1e-3
#: the contact variant's ball has left the track when the gap between them exceeds
#: this fraction of its radius (``mj_geomDistance``; at rest the soft contact's
#: penetration is ~1e-6 R_o)
CONTACT_GAP = 0.01
#: a denominator below this fraction of its starting size, where the integrator
#: stalls, is the law's singularity (the thesis's laws start at O(1) of it)
NEAR_SINGULAR = 1e-3
#: step for the numerical derivatives of the ball centre c(q) (q is O(1) rad or m)
_H1, _H2 = 1e-6, 1e-4


class Stop(Exception):
    """A monitor failed: ``status`` (``invalid`` or ``diverged``), ``monitor`` and why."""

    def __init__(self, status: str, monitor: str, cause: str):
        super().__init__(cause)
        self.status, self.monitor, self.cause = status, monitor, cause


def _ball_acceleration(system, q, qd, qdd):
    """d^2 c/dt^2 = J q'' + q'^T (d^2 c / dq^2) q' by central differences."""
    n = len(q)
    J = np.column_stack([(system.ball_centre(q + _H1 * e) - system.ball_centre(q - _H1 * e))
                         / (2 * _H1) for e in np.eye(n)])
    speed = float(np.linalg.norm(qd))
    if speed == 0.0:
        return J @ qdd
    v = qd / speed
    curvature = (system.ball_centre(q + _H2 * v) - 2 * system.ball_centre(q)
                 + system.ball_centre(q - _H2 * v)) / _H2 ** 2
    return J @ qdd + speed ** 2 * curvature


def rolling_forces(system, q, qd, u, equations=None):
    """(N, F_t): the normal and tangential force the track must exert for the rolling
    model's motion at (q, q', u) (module docstring); dimensional, full form.
    ``equations``: the system's full equations, where the caller holds them already."""
    qdd = (equations or system.equations("full")).accelerations_of(q, qd, u)
    p = system.params
    force = p.m * (_ball_acceleration(system, q, qd, qdd) + np.array([0.0, p.g]))
    n = system.contact_normal(q)
    return float(force @ n), float(force @ np.array([n[1], -n[0]]))


class Monitors:
    """The monitors that apply to one rollout, with the first failure time of each.

    ``system`` is the dimensional system whose model runs (the true plant),
    ``variant`` its model variant, ``model`` the compiled joint-variant MjModel
    used for energies (None: compiled here when needed), ``law`` the controller
    (None: unforced).
    """

    def __init__(self, system, engine: str, variant: str, law=None, model=None, J=None):
        self.system, self.variant, self.law = system, variant, law
        rolling = system.rolls
        self.names = []
        if rolling and variant == "joint":
            self.names.append("rolling")
        if rolling and variant == "contact":
            self.names.append("contact")
        if rolling:
            self.names.append("on_track")
        if law is None and variant == "joint":
            self.names.append("energy")
        if isinstance(law, Controller) and law.has_denominators():
            self.names.append("singular_law")
        if engine == "mujoco":
            self.names.append("mujoco_warnings")
        self.first = {name: None for name in self.names}
        self._signs = None
        self._energy = None
        self._equations = system.equations("full") if "rolling" in self.names else None
        if "energy" in self.names:
            self._energy = _Energy(system, model, J)

    def _fail(self, t, status, monitor, cause):
        self.first[monitor] = float(t)
        raise Stop(status, monitor, f"{cause} at t = {t:.6g}")

    def per_state(self) -> bool:
        """Whether ``check`` has anything to check."""
        return any(name in self.first for name in ("on_track", "rolling", "energy"))

    def check(self, t, q, qd, u) -> None:
        """Raise ``Stop`` at the first failing monitor of a state: on_track, rolling,
        energy. (q, qd, u): the dimensional state and the input acting from t. The
        MuJoCo engine checks ``contact`` on its live data (``check_contact``) and its
        own warnings itself."""
        system = self.system
        if "on_track" in self.first and not system.on_track(q):
            self._fail(t, "invalid", "on_track", f"the ball left the track (q = {_fmt(q)})")
        if "rolling" in self.first:
            N, F_t = rolling_forces(system, q, qd, u, self._equations)
            if not N > 0:
                self._fail(t, "invalid", "rolling",
                           f"rolling model invalid: the normal force N = {N:.3g} N is not positive")
            if abs(F_t) > system.friction * N:
                self._fail(t, "invalid", "rolling",
                           f"rolling model invalid: friction needed {abs(F_t):.3g} N exceeds "
                           f"mu N = {system.friction * N:.3g} N (the ball slips)")
        if self._energy is not None:
            drift = self._energy.drift(q, qd)
            if drift > ENERGY_DRIFT:
                self._fail(t, "invalid", "energy",
                           f"energy not conserved on an unforced run: drift {drift:.3g} of its "
                           f"scale (> {ENERGY_DRIFT:g}; the integration is inaccurate)")

    def check_contact(self, t, model, data) -> None:
        """``contact``: raise ``Stop`` if MuJoCo's ball has left or slides on its track."""
        track = model.geom(self.system.track_geom).id
        gap = mujoco.mj_geomDistance(model, data, model.geom("ball").id, track, 1.0, None)
        if gap > CONTACT_GAP * self.system.params.R_o:
            self._fail(t, "invalid", "contact",
                       f"the ball lost contact with the track (gap {gap:.3g} m)")
        slip = slip_speed(model, data)
        if slip > SLIP_SPEED:
            self._fail(t, "invalid", "contact",
                       f"the ball slips on the track ({slip:.3g} m/s > {SLIP_SPEED:g})")

    def check_law(self, t, q, qd) -> None:
        """Before the law is evaluated at (q, q') of its form: did a denominator change
        sign since the last step? (A sign is its sign bit, as ``math.copysign`` reads it.)"""
        if "singular_law" not in self.first:
            return
        values = self.law.denominators(q, qd)
        signs = [math.copysign(1.0, v) for v in values.values()]
        if self._signs is None:
            self._scale = {k: abs(v) for k, v in values.items()}
        elif signs != self._signs:
            name = next(k for k, s, s0 in zip(values, signs, self._signs) if s != s0)
            self._fail(t, "diverged", "singular_law",
                       f"control law singular: {name} changed sign (through zero)")
        self._signs, self._last = signs, (t, values)

    def first_sign_change(self, t, q, qd):
        """``check_law`` over many samples at once (q, qd: a row of samples per coordinate):
        (index, denominator) of the first sample where one changed sign, or None."""
        if "singular_law" not in self.first or len(t) == 0:
            return None
        values = {k: np.broadcast_to(v, np.shape(t)) for k, v in
                  self.law.denominators(q, qd).items()}
        signs = np.copysign(1.0, np.array(list(values.values())))      # (denominators, samples)
        before = np.column_stack([signs[:, :1] if self._signs is None else
                                  np.array(self._signs)[:, None], signs[:, :-1]])
        changed = np.flatnonzero((signs != before).any(axis=0))
        if self._signs is None:
            self._scale = {k: abs(float(v[0])) for k, v in values.items()}
        end = int(changed[0]) if len(changed) else len(t) - 1
        self._signs = signs[:, end].tolist()
        self._last = (float(t[end]), {k: float(v[end]) for k, v in values.items()})
        if not len(changed):
            return None
        name = next(k for k, row, row0 in zip(values, signs, before) if row[end] != row0[end])
        return end, name

    def singular_cause(self) -> str | None:
        """Where a rollout stopped without a sign change (an integrator stalling as the
        denominator closes in on zero): the law's singularity, if a denominator has
        fallen below ``NEAR_SINGULAR`` of its starting size, else None."""
        if self._signs is None:
            return None
        t, values = self._last
        for name, v in values.items():
            if abs(v) < NEAR_SINGULAR * self._scale[name]:
                self.first["singular_law"] = float(t)
                return f"control law singular: {name} = {v:.3g} closing in on zero at t = {t:.6g}"
        return None


class _Energy:
    """T + V of the joint model at dimensional states, and its drift from the start.

    The drift is judged against the run's energy scale: its largest kinetic energy plus
    the range of its potential energy so far, and at least ``floor``, the kinetic energy
    that the start's generalized gravity G(q0) gives the mechanism in one natural time
    tau (the system's time unit gamma) from rest, tau^2 G^T M^-1 G / 2 (for a pendulum
    swinging an angle theta about its bottom, its energy m g l theta^2 / 2). Without the
    floor a run from rest of a first-order integrator (Euler, implicit) failed at its
    first step: after one step its energy error is a third of the little energy it has
    moved, whatever the timestep; against the floor it is (h / tau)^2 of it. A model with
    joint dampers may only lose energy (they take q'^T D q' >= 0), so there the drift is
    the energy gained, T + V - E0 where positive (a damped pendulum's run was called
    inaccurate for losing what its dampers take)."""

    def __init__(self, system, model, J):
        from .plant import compiled, reduction

        self.system = system
        self.model = model if model is not None else compiled(system, "joint")
        self.model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
        self.data = mujoco.MjData(self.model)
        self.J = J if J is not None else reduction(self.model, len(system.coordinates))
        self.E0 = None
        self.floor = 0.0
        self.T_max, self.V_lo, self.V_hi = 0.0, math.inf, -math.inf
        self.damped = bool(np.any(self.model.dof_damping > 0))

    def drift(self, q, qd) -> float:
        d = self.data
        d.qpos[:], d.qvel[:] = self.J @ q, self.J @ qd
        mujoco.mj_forward(self.model, d)
        V, T = float(d.energy[0]), float(d.energy[1])
        if self.E0 is None:
            self.E0, self.floor = T + V, self._floor(q)
        self.T_max = max(self.T_max, T)
        self.V_lo, self.V_hi = min(self.V_lo, V), max(self.V_hi, V)
        scale = max(self.T_max + (self.V_hi - self.V_lo), self.floor)
        if scale <= 1e-12 * (abs(self.E0) + 1e-300):
            return 0.0  # at rest at an equilibrium: nothing to drift
        gained = T + V - self.E0
        return (max(gained, 0.0) if self.damped else abs(gained)) / scale

    def _floor(self, q) -> float:
        """tau^2 G^T M^-1 G / 2 at the configuration q (class docstring); 0 for a system
        without a natural time."""
        if not self.system.dimensionless_applies():  # no dimensionless form: no time unit
            return 0.0
        tau = self.system.scaling().gamma
        d = self.data
        d.qpos[:], d.qvel[:] = self.J @ q, 0.0
        mujoco.mj_forward(self.model, d)
        M = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, d, M)
        G, Mr = self.J.T @ d.qfrc_bias, self.J.T @ M @ self.J
        return float(tau ** 2 * G @ np.linalg.solve(Mr, G) / 2)


def _fmt(q) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in q) + ")"
