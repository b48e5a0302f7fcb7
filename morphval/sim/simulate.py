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

from controllers.base import Controller

from .. import errors as E
from .. import progress
from ..systems import FORMS, System
from . import INTEGRATORS
from .monitors import Monitors, Stop
from .plant import compiled, reduction, warn_if_inaccurate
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
ENGINE_NAMES = {"mujoco": "MuJoCo", "analytic": "analytic"}
#: what the chunk's replay restores: a bit-identical restart (warm start included)
STATE = mujoco.mjtState.mjSTATE_INTEGRATION
BAD_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQPOS,
                mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADCTRL)


class Diverged(Exception):
    """Raised inside a rollout to stop it; reported in the Trajectory."""


#: what a law raises where it fails (its guards; math on a NaN or an overflow)
LAW_ERRORS = (ArithmeticError, ValueError, np.linalg.LinAlgError)


def _elementwise(controller) -> bool:
    """Whether the law has an elementwise ``inputs`` (``controllers.base``)."""
    return isinstance(controller, Controller) and type(controller).inputs is not Controller.inputs


class LawFailed(ValueError):
    """A plain callable law raised a TypeError, or gave what is not m real numbers: the
    run's cause of divergence (the law was callable as u(t, q, q'), ``errors.law``)."""


def _real_inputs(value, m) -> list:
    """A plain callable law's value as m floats, or ``LawFailed`` saying what it was
    (a complex number is not cast to its real part, nor None to NaN)."""
    try:
        u = np.atleast_1d(np.asarray(value))
    except ValueError as exc:   # a ragged sequence
        raise LawFailed(f"controller gave a misshapen input {E.show(value)} ({exc})") from None
    if u.dtype.kind == "c":
        raise LawFailed(f"controller gave a complex input {E.show(value)}")
    if u.dtype.kind not in "biuf":
        raise LawFailed(f"controller gave {E.show(value)}, not real numbers")
    if u.shape != (m,):
        raise LawFailed(f"controller gave a misshapen input {E.show(value)} "
                        f"(shape {u.shape}; the system has {m} inputs)")
    return u.astype(float).tolist()


def _fast_law(controller, m):
    """(t, q, q') -> m inputs, q and q' lists of floats: a thesis law's elementwise
    ``inputs`` (no array is built), a plain callable's value, or zeros without a law."""
    if controller is None:
        zeros = (0.0,) * m
        return lambda t, q, qd: zeros
    if _elementwise(controller):
        return controller.inputs

    def call(t, q, qd):
        try:
            value = controller(t, np.array(q), np.array(qd))
        except TypeError as exc:  # its signature was checked: the law's own failure
            raise LawFailed(f"controller raised TypeError: {exc}") from None
        return _real_inputs(value, m)
    return call


def _check_state(t, q, qd, limit):
    """Raise Diverged for a non-finite state or one whose norm exceeds ``limit``.

    One dot product per call (NaN fails the comparison): this runs every step.
    """
    size = q.dot(q) + qd.dot(qd)
    if not size <= limit * limit:
        if not math.isfinite(size):
            raise Diverged(f"non-finite state at t = {t:.6g}")
        raise Diverged(f"state beyond {limit:g} (unbounded)")


def simulate(system: System, *, form: str = "full", engine: str = "mujoco",
             variant: str = "joint", controller=None, q0=None, qd0=None,
             duration: float = 5.0, timestep: float | None = None,
             integrator: str | None = None, sample: float | None = None,
             family: str | None = None, rtol: float | None = None, atol: float | None = None,
             state_limit: float = STATE_LIMIT, plant: System | None = None,
             hold: float | None = None, stages: bool = False) -> Trajectory:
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
    hold MuJoCo applies per step (``None``: the law acts continuously). ``stages``
    (MuJoCo with RK4 only): the law is evaluated at each of RK4's four stages through
    MuJoCo's control callback (``mjcb_control``) rather than once per step and held,
    so that the closed loop is RK4 of the continuous law; the callback is process-wide,
    so nothing may step MuJoCo in another thread meanwhile. ``integrator`` (default
    RK4), ``timestep``, ``variant`` other than joint and ``stages`` are MuJoCo's;
    ``sample``, ``rtol`` (default 1e-11), ``atol`` (1e-12) and ``hold`` the analytic
    engine's: an option given to the engine it does not belong to is refused, never
    ignored. Every argument is checked (``errors.InputError``); a law that cannot be
    called as u(t, q, qd) is refused, one that fails or gives what is not its inputs'
    real numbers during the run (at t = 0 too) ends it ``diverged`` with the cause.
    """
    if not isinstance(system, System):
        raise E.InputError("system", f"must be a System, got {type(system).__name__}")
    E.choice("form", form, FORMS)
    system.check_form(form)
    E.choice("engine", engine, ENGINES)
    E.choice("variant", variant, system.behind(form, family).variants)
    if controller is not None:
        E.law("controller", controller)
    if plant is not None and type(plant) is not type(system):
        raise E.InputError("plant", f"must be a {type(system).__name__} like the system, "
                           f"got {type(plant).__name__}")
    state_limit = E.real("state_limit", state_limit, lo=0, hi=1e12, lo_open=True)
    coords = system.form_coordinates(form)
    q0 = np.zeros(len(coords)) if q0 is None else E.vector("q0", q0, len(coords), limit=state_limit)
    qd0 = (np.zeros(len(coords)) if qd0 is None
           else E.vector("qd0", qd0, len(coords), limit=state_limit))
    duration = E.real("duration", duration, lo=MIN_DURATION)
    if not isinstance(stages, (bool, np.bool_)):
        raise E.InputError("stages", f"must be True or False, got {stages!r}")
    _check_engine_options(engine, integrator=integrator, timestep=timestep, stages=stages or None,
                          sample=sample, rtol=rtol, atol=atol, hold=hold)
    if engine == "analytic":
        if variant != "joint":
            raise E.InputError("variant", "the analytic engine has only the joint variant")
        rtol = ODE_RTOL if rtol is None else E.real("rtol", rtol, lo=1e-14, hi=1e-2)
        atol = ODE_ATOL if atol is None else E.real("atol", atol, lo=1e-300, hi=1.0)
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
        integrator = "RK4" if integrator is None else E.choice("integrator", integrator,
                                                               INTEGRATORS)
        if stages and integrator != "RK4":
            raise E.InputError("stages", f"needs the RK4 integrator (its stages are what the "
                               f"law is evaluated at), got {integrator}")
        if timestep is not None:
            timestep = E.real("timestep", timestep, lo=1e-7, hi=0.1)
        run = _run_mujoco(system, form, variant, controller, q0, qd0, duration, timestep,
                          integrator, family, state_limit, plant, stages)
        settings = run.pop("settings")
    return Trajectory(system, form, engine, variant,
                      getattr(controller, "name", None) if controller else None,
                      family=system.family(family) if form == "morphed" else None,
                      settings=settings, **run)


#: each option one engine alone reads, and why the other refuses it
ENGINE_OPTIONS = {
    "integrator": ("mujoco", "the analytic engine integrates with DOP853 to rtol and atol"),
    "timestep": ("mujoco", "the analytic engine steps as its tolerances (rtol, atol) allow "
                           "and reports every sample"),
    "stages": ("mujoco", "the analytic engine's law acts continuously unless it holds (hold)"),
    "sample": ("analytic", "MuJoCo reports every step (timestep)"),
    "rtol": ("analytic", "MuJoCo's accuracy is its integrator and timestep"),
    "atol": ("analytic", "MuJoCo's accuracy is its integrator and timestep"),
    "hold": ("analytic", "MuJoCo holds the input over each step already"),
}


def _check_engine_options(engine: str, **given) -> None:
    """Refuse an option given (not None) to the engine that would ignore it."""
    for name, value in given.items():
        owner, why = ENGINE_OPTIONS[name]
        if owner != engine and value is not None:
            raise E.InputError(name, f"is for the {ENGINE_NAMES[owner]} engine, not the "
                               f"{ENGINE_NAMES[engine]} engine: {why}")


def _check_steps(steps: float, what: str) -> None:
    if steps > MAX_STEPS:
        raise E.InputError("duration", f"{what} = {steps:.3g} steps exceeds the limit of "
                           f"{MAX_STEPS:g} per rollout")


# --------------------------------------------------------------------------
def _model_systems(system, form, family, plant):
    """(nominal, true) dimensional systems behind a form (``System.behind``)."""
    return system.behind(form, family), (plant or system).behind(form, family)


def _ode_field(system, form, family, plant):
    """q'' = f(q, q', u) in the form's coordinates, on lists of floats."""
    if plant is None:
        equations = system.equations(form, family=family)
        fast = equations.scalar()
        if fast is not None:
            return fast
        return lambda q, qd, u: equations.accelerations_of(
            np.array(q), np.array(qd), np.array(u, dtype=float)).tolist()
    nominal, true = _model_systems(system, form, family, plant)
    full = true.equations("full").accelerations_of
    if form == "full":
        return lambda q, qd, u: full(np.array(q), np.array(qd), np.array(u, dtype=float)).tolist()
    sc = nominal.scaling()

    def accelerations(qn, qnd, un):
        q, qd = sc.state_back(qn, qnd)
        return sc.acceleration(full(q, qd, sc.input_back(un))).tolist()
    return accelerations


def _dimensional(nominal: System, form: str):
    """(q, qd, u) of the form -> dimensional, through the nominal scaling."""
    if form == "full":
        return lambda q, qd, u: (q, qd, u)
    sc = nominal.scaling()
    return lambda q, qd, u: (*sc.state_back(q, qd), sc.input_back(u))


def _equations_failed(t, state, exc, limit) -> Exception:
    """The equations of motion raised at a state: at a finite one within ``limit`` they
    have no solution there (M(q) singular, or its products overflowing: parameters
    that make the model degenerate), which is the run's cause; beyond it, the state's
    own divergence is (``exc`` as it was)."""
    if not all(abs(x) <= limit for x in state):
        return exc
    return Diverged(f"the equations of motion have no solution at t = {t:.6g}: M(q) is "
                    f"singular or overflows there ({str(exc) or type(exc).__name__}; "
                    f"check the parameters)")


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
    law = _fast_law(controller, m)
    times = np.arange(0.0, duration + sample / 2, sample)

    held = []  # under a zero-order hold: the input of the current interval

    def inputs(t, q, qd):
        """The input at one state (q, qd lists of floats), checked finite."""
        if held:
            return held[-1]
        u = law(t, q, qd)
        if not all(map(math.isfinite, u)):
            raise Diverged(f"controller gave a non-finite or misshapen input {u} at t = {t:.6g}")
        return u

    failed_at = []

    def rhs(t, y):
        state = y.tolist()
        q, qd = state[:n], state[n:]
        try:
            monitors.check_law(t, q, qd)  # at every stage: the solver stalls at the pole
            u = inputs(t, q, qd)
            try:
                return np.array(qd + field(q, qd, u))
            except LAW_ERRORS as exc:
                raise _equations_failed(t, q + qd, exc, limit) from None
        except (Diverged,) + LAW_ERRORS:
            failed_at.append(float(t))
            raise

    samples = _Samples(n, m, limit, monitors, to_dimensional, controller, held)

    def integrate(t0, y0, k, max_step, end=duration, first_step=None):
        """Step from (t0, y0) to ``end``, keeping the samples from index k; returns the
        solver and the next sample's index."""
        solver = DOP853(rhs, t0, y0, end, rtol=rtol, atol=atol, max_step=max_step,
                        first_step=first_step)
        while solver.status == "running":
            try:
                message = solver.step()
            except (Diverged,) + LAW_ERRORS as exc:
                raise _Failed(solver.t, solver.y, k, exc) from exc
            if solver.status == "failed":
                raise Diverged(f"integrator failed: {message}")
            j = k + int(np.searchsorted(times[k:], solver.t + 1e-12, side="right"))
            if j > k:   # the samples this step passed, from DOP853's dense output at once
                samples.keep(times[k:j], solver.dense_output()(times[k:j]))
                k = j
            _check_state(solver.t, solver.y[:n], solver.y[n:], limit)
        return solver, k

    def held_law():
        """The law sampled every ``hold`` and held between (MuJoCo's ctrl per step); each
        interval's first step is tried at the interval's length, sparing DOP853's
        initial-step search (at a 1 ms hold it then takes one step per interval)."""
        k, y = 1, samples.last()
        for t0 in np.arange(0.0, duration, hold):
            held[:] = []
            state = y.tolist()
            held[:] = [inputs(t0, state[:n], state[n:])]
            end = min(t0 + hold, duration)
            try:
                solver, k = integrate(t0, y, k, np.inf, end, end - t0)
            except _Failed as failed:
                raise failed.cause from None
            y = solver.y

    status, at, cause = "ok", None, None
    try:
        samples.keep(np.zeros(1), np.concatenate([q0, qd0])[:, None])
        if hold is not None:
            held_law()
            raise _Done
        try:  # steps as long as the tolerances allow (DOP853's dense output gives the samples)
            integrate(0.0, samples.last(), 1, np.inf)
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
    except (Diverged,) + LAW_ERRORS as exc:
        # the time of the failing evaluation: within one sample after the last kept one
        status, at = "diverged", failed_at[0] if failed_at else samples.last_time()
        cause = monitors.singular_cause() or str(exc)
        if monitors.first.get("singular_law") is not None:
            at = monitors.first["singular_law"]
    return dict(**samples.arrays(), status=status, diverged_at=at, cause=cause,
                monitors=monitors.first)


class _Samples:
    """The analytic engine's output samples, checked as they are kept: all the samples
    one DOP853 step passed at once, with the law evaluated on them elementwise, and
    kept up to the first that fails (its state, then its input, then the monitors)."""

    def __init__(self, n, m, limit, monitors, to_dimensional, law, held):
        self.n, self.m, self.limit, self.monitors = n, m, limit, monitors
        self.to_dimensional, self.law, self.held = to_dimensional, law, held
        self.t, self.y, self.u = [], [], []

    def _inputs(self, ts, Y):
        """(inputs at the samples (rows), the law's failure at the first one it failed
        on (None: none)): the held input, or the law's."""
        n, K = self.n, len(ts)
        if self.held:
            return np.tile(np.asarray(self.held[-1], float), (K, 1)), None
        if _elementwise(self.law):
            u = self.law.inputs(ts, tuple(Y[:, :n].T), tuple(Y[:, n:].T))
            return np.column_stack([np.broadcast_to(np.asarray(x, float), (K,)) for x in u]), None
        fast, U = _fast_law(self.law, self.m), np.full((K, self.m), np.nan)
        for i in range(K):
            try:
                U[i] = fast(ts[i], Y[i, :n].tolist(), Y[i, n:].tolist())
            except LAW_ERRORS as exc:
                return U, (i, exc)
        return U, None

    def keep(self, ts, Y):
        """Keep samples (ts, Y of shape (2n, K)) up to the first that fails, then raise."""
        Y, n = np.asarray(Y).T, self.n
        with np.errstate(all="ignore"):
            U, law_failed = self._inputs(ts, Y)
        size = np.einsum("ij,ij->i", Y, Y)
        good = (size <= self.limit ** 2) & np.isfinite(U).all(axis=1)
        end = len(ts) if law_failed is None else law_failed[0]
        end = min(end, int(np.argmin(good)) if not good.all() else len(ts))
        if self.monitors.per_state():
            for i in range(end):
                self.monitors.check(ts[i], *self.to_dimensional(Y[i, :n], Y[i, n:], U[i]))
                self._append(ts[i:i + 1], Y[i:i + 1], U[i:i + 1])
        else:
            self._append(ts[:end], Y[:end], U[:end])
        if end < len(ts):
            t, q, qd = ts[end], Y[end, :n], Y[end, n:]
            _check_state(t, q, qd, self.limit)
            if law_failed is not None and law_failed[0] == end:
                raise law_failed[1]
            if not self.held and _elementwise(self.law):  # its guards give NaN on arrays, on
                self.law.inputs(t, q.tolist(), qd.tolist())  # floats they raise: the cause
            raise Diverged(f"controller gave a non-finite or misshapen input {U[end]} at "
                           f"t = {t:.6g}")

    def _append(self, ts, Y, U):
        if len(ts):   # none kept where the first sample fails (t = 0 included)
            self.t.append(np.asarray(ts, float)), self.y.append(Y), self.u.append(U)

    def last(self):
        return self.y[-1][-1]

    def last_time(self) -> float:
        return float(self.t[-1][-1]) if self.t else 0.0

    def arrays(self) -> dict:
        n, m = self.n, self.m
        y = np.concatenate(self.y) if self.y else np.empty((0, 2 * n))
        return dict(t=np.concatenate(self.t) if self.t else np.empty(0), q=y[:, :n],
                    qd=y[:, n:], u=np.concatenate(self.u) if self.u else np.empty((0, m)))


# --------------------------------------------------------------------------
class _MujocoRun:
    """A compiled model with the map between its state and the form's coordinates."""

    def __init__(self, system, form, variant, timestep, integrator, family, plant):
        nominal, self.plant_system = _model_systems(system, form, family, plant)
        self.model = compiled(self.plant_system, variant, timestep, integrator)
        self.data = mujoco.MjData(self.model)
        self.variant, self.n = variant, len(system.coordinates)
        self.scaling = None if form == "full" else nominal.scaling()
        self.J = reduction(self.model, self.n) if variant == "joint" else None
        if self.J is not None:
            warn_if_inaccurate(self.plant_system, self.model, self.J)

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
def mujoco_warnings_as_results():
    """MuJoCo's warnings are read off ``data.warning`` and reported as the run's status;
    its own log line ("The simulation is unstable") would only repeat them on stderr."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda message: None)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)


def _run_mujoco(system, form, variant, controller, q0, qd0, duration, timestep,
                integrator, family, limit, plant, stages=False):
    # built first: the first PyMJCF use imports dm_control, which installs its own handler
    stepper = _Stepper(system, form, variant, controller, timestep, integrator, family, plant)
    with mujoco_warnings_as_results(), (stepper.at_stages() if stages else
                                         contextlib.nullcontext()):
        return stepper.run(q0, qd0, duration, limit)


#: MuJoCo steps between the run's checks. Each step only reads the state, evaluates the
#: law (on floats) and steps; the warnings, the state's size, the law's denominators and
#: the validity monitors are checked after every chunk over every sample in it, and the
#: run stops at the first sample that fails, exactly as a check at every step would.
CHUNK = 1000
#: at one sample the checks come in this order (the first failing one is reported)
RANKS = {"bad_warning": 0, "state": 1, "singular_law": 2, "law": 3, "on_track": 4,
         "rolling": 5, "contact": 6, "energy": 7, "mujoco_warnings": 8}


class _Failure(Exception):
    """The first failing check of a chunk: the first sample not kept, and why."""

    def __init__(self, index, check, status, cause, monitor=None, at=None):
        super().__init__(cause)
        self.index, self.check, self.status, self.cause = index, check, status, cause
        self.monitor, self.at = monitor, at

    def key(self):
        return self.index, RANKS[self.check]


class _Stepper(_MujocoRun):
    """One MuJoCo closed loop, stepped in chunks (``CHUNK``) into preallocated arrays."""

    def __init__(self, system, form, variant, controller, timestep, integrator, family, plant):
        super().__init__(system, form, variant, timestep, integrator, family, plant)
        self.system, self.form, self.integrator = system, form, integrator
        self.monitors = Monitors(self.plant_system, "mujoco", variant, controller,
                                 model=self.model if variant == "joint" else None, J=self.J)
        self.m = self.model.nu
        self.law = _fast_law(controller, self.m)
        self.warnings = self.data.warning.number      # a live view (read once per chunk)
        self.per_state = self.monitors.per_state()
        self.stages = False

    @contextlib.contextmanager
    def at_stages(self):
        """The law evaluated at every RK4 stage: MuJoCo's control callback, which each of
        ``mj_step``'s four evaluations of the dynamics calls at its stage's time and state,
        writes the law's input (the step's first stage gives the input the sample records;
        a law that raises at a later stage raises out of ``mj_step``)."""
        read, law, write = self._reader(), self.law, self._writer()
        clock = 1.0 / (1.0 if self.scaling is None else self.scaling.gamma)

        def control(model, data):
            q, qd = read()
            write(law(data.time * clock, q, qd))
        previous = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(control)
        self.stages = True
        try:
            yield
        finally:
            mujoco.set_mjcb_control(previous)
            self.stages = False

    def _reader(self):
        """() -> (q, q') of the form as lists of floats."""
        qpos, qvel, n = self.data.qpos, self.data.qvel, self.n   # live views, taken once
        if self.variant != "joint":
            def read_dimensional():
                q, qd = self.dimensional_state()
                return q.tolist(), qd.tolist()
        elif len(qpos) == n:
            def read_dimensional():
                return qpos.tolist(), qvel.tolist()
        else:
            def read_dimensional():
                return qpos.tolist()[:n], qvel.tolist()[:n]
        if self.scaling is None:
            return read_dimensional
        S, q0, gS = (self.scaling.S.tolist(), self.scaling.q0.tolist(),
                     (self.scaling.gamma * self.scaling.S).tolist())

        def read():
            q, qd = read_dimensional()
            return ([a * (x - b) for a, x, b in zip(S, q, q0)],
                    [a * v for a, v in zip(gS, qd)])
        return read

    def _writer(self):
        """u of the form -> the model's ctrl."""
        ctrl, m = self.data.ctrl, self.m
        if self.scaling is None and m == 1:
            def write(u):
                ctrl[0] = u[0]
            return write
        scale = [1.0] * m if self.scaling is None else (1.0 / self.scaling.s_u).tolist()

        def write(u):
            for i in range(m):
                ctrl[i] = u[i] * scale[i]
        return write

    def run(self, q0, qd0, duration, limit):
        model, n, m = self.model, self.n, self.m
        self.set_state(q0, qd0)
        dt_form = model.opt.timestep / (1.0 if self.scaling is None else self.scaling.gamma)
        _check_steps(duration / dt_form, "duration / timestep")
        steps = int(round(duration / dt_form))
        rows = np.empty((steps + 1, 1 + 2 * n + m))   # t, q, q', u of every sample
        kept, failure = 0, None
        if self.warnings.any():                        # from placing the state
            failure = _Failure(0, "mujoco_warnings", "invalid", self._warned(0.0),
                               "mujoco_warnings", at=0.0)
        bar = progress.bar(total=steps, desc=f"{self.system.name} ({self.form})", unit="step",
                           disable=steps < PROGRESS_STEPS or not progress.enabled())
        try:
            while failure is None and kept <= steps:
                end = min(kept + CHUNK, steps + 1)
                chunk, failure = self._chunk(kept, end, steps, limit)
                stop = end if failure is None else failure.index
                rows[kept:stop] = chunk[:stop - kept]
                bar.update(stop - kept)
                kept = stop
        finally:
            bar.close()
        rows = rows[:kept]
        status, at, cause = "ok", None, None
        if failure is not None:
            status, cause = failure.status, failure.cause
            at = float(failure.at)
            if failure.monitor is not None:
                self.monitors.first[failure.monitor] = at
        settings = {"integrator": self.integrator, "timestep": float(model.opt.timestep),
                    "variant": self.variant, "model": self.plant_system.name,
                    "law_at": "stages" if self.stages else "steps"}
        return dict(t=rows[:, 0], q=rows[:, 1:1 + n], qd=rows[:, 1 + n:1 + 2 * n],
                    u=rows[:, 1 + 2 * n:], status=status, diverged_at=at, cause=cause,
                    monitors=self.monitors.first, settings=settings)

    def _chunk(self, k0, k1, steps, limit):
        """Samples k0..k1-1: step, then check them all; (rows, first failure or None)."""
        model, data = self.model, self.data
        start = np.empty(mujoco.mj_stateSize(model, STATE))
        mujoco.mj_getState(model, data, start, STATE)
        read, law, write = self._reader(), self.law, self._writer()
        contact = "contact" in self.monitors.first
        clock = 1.0 / (1.0 if self.scaling is None else self.scaling.gamma)
        unused = (0.0,) * self.m     # the failing sample's input is never kept
        rows, failures = [], []
        for k in range(k0, k1):
            t = data.time * clock
            q, qd = read()
            try:
                u = law(t, q, qd)
            except LAW_ERRORS as exc:
                rows.append((t, *q, *qd, *unused))
                failures.append(_Failure(k, "law", "diverged", str(exc) or type(exc).__name__))
                break
            rows.append((t, *q, *qd, *u))
            write(u)
            if contact:
                try:
                    self.monitors.check_contact(t, model, data)
                except Stop as stop:
                    failures.append(_Failure(k, "contact", stop.status, stop.cause, "contact"))
                    break
            if k == steps:
                break
            try:
                mujoco.mj_step(model, data)
            except LAW_ERRORS as exc:  # the law at a later RK4 stage (``at_stages``)
                failures.append(_Failure(k, "law", "diverged", f"{str(exc) or type(exc).__name__}"
                                         f" (at an RK4 stage of the step from t = {t:.6g})"))
                break
        rows = np.array(rows)
        failures += self._checks(k0, rows, limit, start)
        failure = min(failures, key=_Failure.key, default=None)
        if failure is not None and failure.at is None:
            failure.at = rows[failure.index - k0, 0]
        return rows, failure

    def _checks(self, k0, rows, limit, start):
        """The failures of the checks run over a chunk's rows (each its first one)."""
        n = self.n
        q, qd, u = rows[:, 1:1 + n], rows[:, 1 + n:1 + 2 * n], rows[:, 1 + 2 * n:]
        found = []
        size = np.einsum("ij,ij->i", q, q) + np.einsum("ij,ij->i", qd, qd)
        bad = np.flatnonzero(~(size <= limit * limit))
        if len(bad):
            i = bad[0]
            found.append(_Failure(k0 + i, "state", "diverged",
                                  f"non-finite state at t = {rows[i, 0]:.6g}"
                                  if not math.isfinite(size[i])
                                  else f"state beyond {limit:g} (unbounded)"))
        changed = self.monitors.first_sign_change(rows[:, 0], q.T, qd.T)
        if changed is not None:
            i, name = changed
            found.append(_Failure(k0 + i, "singular_law", "diverged",
                                  f"control law singular: {name} changed sign (through zero) "
                                  f"at t = {rows[i, 0]:.6g}", "singular_law"))
        bad = np.flatnonzero(~np.isfinite(u).all(axis=1))
        if len(bad):
            i = bad[0]
            found.append(_Failure(k0 + i, "law", "diverged",
                                  f"controller gave a non-finite or misshapen input {u[i]} at "
                                  f"t = {rows[i, 0]:.6g}"))
        if self.warnings.any():
            found += self._replay(k0, rows, start)
        if self.per_state:  # up to the first failure so far (at one sample they rank after it)
            first = min((f.index for f in found), default=k0 + len(rows)) - k0
            found += self._state_monitors(k0, rows[:first + 1])
        return found

    def _state_monitors(self, k0, rows):
        """The per-state monitors (``Monitors.check``), in order, over dimensional rows."""
        n = self.n
        q, qd, u = rows[:, 1:1 + n], rows[:, 1 + n:1 + 2 * n], rows[:, 1 + 2 * n:]
        if self.scaling is not None:
            q, qd = self.scaling.state_back(q, qd)
            u = self.scaling.input_back(u)
        for i in range(len(rows)):
            try:
                self.monitors.check(rows[i, 0], q[i], qd[i], u[i])
            except Stop as stop:
                return [_Failure(k0 + i, stop.monitor, stop.status, stop.cause, stop.monitor)]
        return []

    def _replay(self, k0, rows, start) -> list:
        """MuJoCo warned during the chunk: step it again from its start with the same
        inputs (bit-identical) and find the step that warned (none, where the warning
        came from the step the law failed in at an RK4 stage: that failure is the run's)."""
        model, data = self.model, self.data
        mujoco.mj_setState(model, data, start, STATE)
        self.warnings[:] = 0
        write, n = self._writer(), self.n
        for i in range(len(rows)):
            write(rows[i, 1 + 2 * n:])
            try:
                mujoco.mj_step(model, data)
            except LAW_ERRORS:
                return []
            if self.warnings.any():
                t = data.time / (1.0 if self.scaling is None else self.scaling.gamma)
                bad = [w for w in BAD_WARNINGS if self.warnings[w]]
                if bad:  # the step from sample i diverged: it is the last sample kept
                    return [_Failure(k0 + i + 1, "bad_warning", "diverged",
                                     f"MuJoCo warning {bad[0].name} at t = {rows[i, 0]:.6g}",
                                     at=rows[i, 0])]
                return [_Failure(k0 + i + 1, "mujoco_warnings", "invalid", self._warned(t),
                                 "mujoco_warnings", at=t)]
        raise AssertionError("MuJoCo's replay of a chunk did not warn again")

    def _warned(self, t: float) -> str:
        name = mujoco.mjtWarning(int(np.flatnonzero(self.warnings)[0])).name
        return f"MuJoCo warning {name} at t = {t:.6g}"
