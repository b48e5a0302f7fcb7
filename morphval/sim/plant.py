"""MuJoCo as the third source of truth: a system's M, bias and input map read off
its compiled model, reduced to the thesis's coordinates.

The model contract (docs/contracts.md) makes the first n joints the thesis's
coordinates; any further joint is tied to one of them by a linear
``<equality><joint>`` constraint, joint1 = c * joint2. So the full MuJoCo
velocity is qvel = J q' with a constant J (n_v x n), and Lagrange's equations
of the constrained system are

    (J^T M_mj J) q'' + J^T (qfrc_bias - qfrc_passive) = J^T qfrc_actuator,

evaluated at the consistent state qpos = J q, qvel = J q' (joint equalities are soft
constraints, so only a consistent state reads the reduced model). This is
exactly the reduced-coordinate model the thesis writes, computed by MuJoCo
from nothing but the generated geometry, masses and inertias.
"""
from __future__ import annotations

import collections
import copy

import mujoco
import numpy as np

from ..errors import AccuracyWarning
from ..systems import mjcf_util as mu
from ..systems.base import System

#: The bar for MuJoCo's M and bias against the analytic ones (``checks.crosscheck``).
#: Measured worst cases are ~1e-12, set by the 1e-12 relative inertia given to point
#: masses (mjcf_util.POINT_INERTIA_REL); anything near 1e-9 would be a modelling error.
MUJOCO_TOLERANCE = 1e-9
#: the state at which a compiled model's mass matrix is held to the analytic one: every
#: coordinate 0.3 (rad or m), off the symmetric configurations where terms vanish
PROBE_STATE = 0.3
#: (class, params, variant, timestep, integrator) -> its compiled model, the most recently
#: used ``MODELS_KEPT`` of them
_COMPILED: "collections.OrderedDict[tuple, mujoco.MjModel]" = collections.OrderedDict()
#: a compiled model is ~0.1 MB (the three-link); a study's sweep keeps its last values' only
MODELS_KEPT = 64


def compiled(system: System, variant: str = "joint", timestep: float | None = None,
             integrator: str | None = None) -> mujoco.MjModel:
    """A fresh copy of ``system``'s compiled MuJoCo model (``variant``; ``timestep`` and
    ``integrator`` set in its MJCF where given). Building the MJCF and compiling it costs
    ~35 ms (the cart-pole), a copy ~0.3 ms: each system compiles each setting once, and
    every run steps its own copy (callers may write ``opt``), the very model a fresh
    compile would give, bit for bit. Keyed on the system's class and ``params``, which
    are all a system is (``System.__init__``; its MJCF is its class's method of them), so
    every object of one system (``systems.get`` makes a new one per call) shares it."""
    key = (type(system), system.params, variant, timestep, integrator)
    if key not in _COMPILED:
        root = system.mjcf(variant)
        if timestep is not None:
            root.option.timestep = timestep
        if integrator is not None:
            root.option.integrator = integrator
        _COMPILED[key] = _without_idle_collision(mu.compile_model(root))
        while len(_COMPILED) > MODELS_KEPT:
            _COMPILED.popitem(last=False)
    _COMPILED.move_to_end(key)
    return copy.copy(_COMPILED[key])


def _without_idle_collision(model: mujoco.MjModel) -> mujoco.MjModel:
    """``model`` with collision detection off where no two of its geoms can touch (every
    ``contype`` 0, no explicit pair, no flex: MuJoCo's filter passes no pair), as in the
    joint variants: the contact list is empty either way, so every step is the same, bit
    for bit, ~10% sooner (measured on the cart-pole, pendubot and two-link: 8.4 against
    9.3 us per RK4 step)."""
    if model.npair == 0 and model.nflex == 0 and not np.any(model.geom_contype):
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return model


def reduction(model: mujoco.MjModel, n: int) -> np.ndarray:
    """J with qvel = J q' for a model whose first n joints are the coordinates."""
    if model.nq != model.nv:
        raise ValueError("reduction needs hinge and slide joints only")
    J = np.zeros((model.nv, n))
    J[:n, :n] = np.eye(n)
    for i in range(model.neq):
        if model.eq_type[i] != mujoco.mjtEq.mjEQ_JOINT:
            continue
        dependent, independent = model.eq_obj1id[i], model.eq_obj2id[i]
        coef = model.eq_data[i][:5]
        if independent >= n or dependent < n or coef[0] != 0 or np.any(coef[2:] != 0):
            raise ValueError(f"equality {i} is not joint{dependent} = c * coordinate")
        J[model.jnt_dofadr[dependent], :] = coef[1] * J[model.jnt_dofadr[independent], :]
    tied = np.count_nonzero(np.any(J[n:] != 0, axis=1))
    if tied != model.nv - n:
        raise ValueError(f"{model.nv - n - tied} joints beyond the first {n} are not tied")
    return J


def warn_if_inaccurate(system: System, model: mujoco.MjModel, J: np.ndarray) -> float:
    """MuJoCo's reduced mass matrix at ``PROBE_STATE`` against the analytic M(q): where the
    relative error (the cross-check's, max|dM| / max|M|) misses ``MUJOCO_TOLERANCE`` (an
    extreme legal model: MuJoCo's inertia floors, rounding of masses 1e24 apart), an
    ``AccuracyWarning`` says so before any result is trusted. Returns the error."""
    import warnings

    q = np.full(J.shape[1], PROBE_STATE)
    data = mujoco.MjData(model)
    data.qpos[:] = J @ q
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    with np.errstate(all="ignore"):
        M = np.asarray(system.equations("full").mass_matrix(q), float)
        error = float(np.max(np.abs(J.T @ full @ J - M)) / np.max(np.abs(M)))
    if not error <= MUJOCO_TOLERANCE:
        warnings.warn(f"{system.name}: MuJoCo's mass matrix misses the analytic M(q) by {error:.3g} "
                      f"(relative, at q = {PROBE_STATE} each) > the cross-check's bar "
                      f"{MUJOCO_TOLERANCE:g}: its runs are not to be trusted to that bar at "
                      f"{system.params}", AccuracyWarning, stacklevel=3)
    return error


class MujocoPlant:
    """A system's joint-variant MuJoCo model, read as M(q), C q' + G and B."""

    def __init__(self, system: System):
        self.system = system
        self.n = len(system.coordinates)
        self.model = mu.compile_model(system.mjcf("joint"))
        self.data = mujoco.MjData(self.model)
        self.J = reduction(self.model, self.n)
        warn_if_inaccurate(system, self.model, self.J)
        self._M = np.zeros((self.model.nv, self.model.nv))
        self._B = None

    def _set(self, q, qd, u=None):
        d = self.data
        d.qpos[:] = self.J @ np.asarray(q, float)
        d.qvel[:] = self.J @ np.asarray(qd, float)
        d.ctrl[:] = 0 if u is None else u
        mujoco.mj_forward(self.model, d)

    def mass_matrix(self, q) -> np.ndarray:
        """J^T M_mj J at q (mj_fullM)."""
        self._set(q, np.zeros(self.n))
        mujoco.mj_fullM(self.model, self.data, self._M)
        return self.J.T @ self._M @ self.J

    def mass_matrix_and_bias(self, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """(``mass_matrix(q)``, ``bias(q, qd)``) from one ``mj_forward`` at (q, q')."""
        self._set(q, qd)
        mujoco.mj_fullM(self.model, self.data, self._M)
        return self.J.T @ self._M @ self.J, self.J.T @ (self.data.qfrc_bias - self.data.qfrc_passive)

    def stacked(self, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """``mass_matrix_and_bias`` at each of N states, q and q' as (N, n) arrays: M as
        (N, n, n) and the bias as (N, n), one ``mj_forward`` per state and the reduction
        applied to all at once."""
        m, d = self.model, self.data
        qpos, qvel = np.asarray(q, float) @ self.J.T, np.asarray(qd, float) @ self.J.T
        M, bias = np.zeros((len(qpos), m.nv, m.nv)), np.empty((len(qpos), m.nv))
        d.ctrl[:] = 0
        for i in range(len(qpos)):
            d.qpos[:], d.qvel[:] = qpos[i], qvel[i]
            mujoco.mj_forward(m, d)
            mujoco.mj_fullM(m, d, M[i])
            np.subtract(d.qfrc_bias, d.qfrc_passive, out=bias[i])
        return self.J.T @ M @ self.J, bias @ self.J

    def stacked_accelerations(self, q, qd, u) -> np.ndarray:
        """``accelerations`` at each of N states ((N, n) and (N, m) arrays)."""
        M, bias = self.stacked(q, qd)
        rhs = np.asarray(u, float) @ self.input_matrix().T - bias
        return np.linalg.solve(M, rhs[..., None])[..., 0]

    def bias(self, q, qd) -> np.ndarray:
        """J^T (qfrc_bias - qfrc_passive): the thesis's C(q, q') q' + G(q), plus the
        joints' damping D q' where a model has any (zero for the thesis's)."""
        self._set(q, qd)
        return self.J.T @ (self.data.qfrc_bias - self.data.qfrc_passive)

    def input_matrix(self) -> np.ndarray:
        """J^T qfrc_actuator per unit control: the thesis's B (constant: computed once,
        with control and force limits lifted, as a file's ``ctrlrange`` would clip it)."""
        if self._B is not None:
            return self._B
        m = self.model
        limits = [m.actuator_ctrllimited, m.actuator_forcelimited, m.jnt_actfrclimited]
        saved = [a.copy() for a in limits]
        for a in limits:  # a limit clips u, not B: read B with every limit lifted
            a[:] = False
        columns = []
        try:
            for j in range(m.nu):
                self._set(np.zeros(self.n), np.zeros(self.n), np.eye(m.nu)[j])
                columns.append(self.J.T @ self.data.qfrc_actuator)
        finally:
            for a, s in zip(limits, saved):
                a[:] = s
        self._B = np.array(columns).T
        return self._B

    def accelerations(self, q, qd, u) -> np.ndarray:
        """q'' = M^-1 (B u - C q' - G), every term from MuJoCo."""
        rhs = self.input_matrix() @ np.asarray(u, float) - self.bias(q, qd)
        return np.linalg.solve(self.mass_matrix(q), rhs)
