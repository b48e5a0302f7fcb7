"""dm_env environments of every system, seen in its target's dimensionless coordinates.

``load(system, task)`` returns a ``dm_control.rl.control.Environment`` whose physics is
the system's generated MJCF (the ``joint`` variant) and whose agent sees and acts in
the numbers the morph is about, so that one policy serves a system at every size:

* **observation**: an OrderedDict ``position`` (the target's dimensionless coordinates,
  e.g. (rho, theta) of the cart-pole, section 4.1.2: rho = x/l, theta from upright;
  for the pendubot theta = -q2, section 5.1.4) and ``velocity`` (their rates in
  dimensionless time t/gamma). A system without a target is seen in its own
  dimensionless coordinates (``Task.coordinates`` names them). The rotary pendulum at
  R = 10 km and the cart-pole in the same dimensionless state read the same numbers.
* **action**: the system's dimensionless inputs (tau_N = gamma^2 E B u of the thesis's
  dimensionless forms, e.g. tau_IPC_N = tau_IPC/(m_p g)), which are the target's
  inputs (the sign map D of ``System.to_target`` takes the original's B_n to the
  target's: tested); MuJoCo's ctrl is ``Scaling.input_back`` of it. The spec is an
  unbounded ``Array``, or a ``BoundedArray`` (the ctrlrange scaled) where the model
  limits a control.
* **time**: the physics step is PHYSICS_STEP gamma (the cart-pole's 0.74 ms, RK4), and
  the agent acts every N_SUB_STEPS of them, 0.05 t/gamma: every system and parameter
  set then integrates the same dimensionless equations with the same dimensionless
  steps, and an agent step means the same thing on all of them. An episode lasts
  EPISODE = 50 t/gamma (1000 agent steps, dm_control's cart-pole count); the
  ``time_limit`` of ``environment_kwargs`` (seconds, dm_control's convention)
  overrides it.
* **reward** (both tasks; dm_control's smooth cart-pole reward, in [0, 1]): the
  product of upright = the product over the angles a of (1 + cos a)/2 (1 only with
  every link upright, 0 hanging, relative angles or not), centred =
  (1 + tolerance(rho, margin 2))/2, small_control = (4 + mean tolerance(u_N, margin 1,
  quadratic))/5 and small_velocity = (1 + min tolerance(a', margin 5))/2, everything
  dimensionless (rho in reference lengths, u_N = 1 a force of the bob's weight).
  The goal is the dimensionless origin: every pendulum upright and the base centred,
  the beam level and the ball at its middle.
* **tasks**: ``balance`` (every system) starts near the goal, rho uniform in +-0.1,
  each angle in +-0.034 rad, rates 0.01 N(0, 1); ``swingup`` (every system whose
  target is a cart carrying pendulums, i.e. all but the balls) starts hanging: the
  target's stable equilibrium (first pendulum down, relative angles 0), 0.01 N(0, 1)
  on every coordinate and rate. For an arm that is link 1 upright and link 2 hanging
  from its tip, the state that morphs to the cart-pole's hanging pendulum.
"""
from __future__ import annotations

import collections
import inspect
import itertools

import numpy as np
from dm_control import mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_control.suite import base
from dm_control.utils import rewards
from dm_env import specs

from . import mechanism  # noqa: F401 - provides the described systems to systems.SYSTEMS
from .errors import InputError, choice, real
from .sim.plant import reduction
from .systems import System, get
from .systems import mjcf_util as mu

#: the physics step in t/gamma: with RK4 at 0.005 the cart-pole's free fall from
#: theta = 0.5 ends 10 t/gamma later 1.8e-11 from DOP853's (2.7e-10 at 0.01; measured)
PHYSICS_STEP = 0.005
#: physics steps per agent step: the agent acts every 0.05 t/gamma (7.4 ms for the
#: cart-pole, dm_control's cart-pole acts every 10 ms)
N_SUB_STEPS = 10
#: the episode in t/gamma: 1000 agent steps
EPISODE = 50.0
TASKS = ("balance", "swingup")
#: balance's start: rho uniform in +-0.1 and each angle in +-0.034 rad (dm_control's
#: cart-pole, in reference lengths), every rate 0.01 N(0, 1); swingup's: 0.01 N(0, 1)
BALANCE_RHO, BALANCE_ANGLE, START_NOISE = 0.1, 0.034, 0.01
#: the reward's margins (dm_control's cart-pole): rho in reference lengths, u_N, a'
RHO_MARGIN, CONTROL_MARGIN, RATE_MARGIN = 2.0, 1.0, 5.0


def load(system, task: str = "balance", *, growth: float | None = None,
         family: str | None = None, environment_kwargs: dict | None = None,
         random=None, **params) -> control.Environment:
    """The dm_env environment of ``system`` (a name or a System) doing ``task``.

    ``params`` set any parameter (SI units, the growth parameter R or L1 too);
    ``growth`` then sets the growth parameter by ``family``'s rule (``System.grow``:
    for the arms, Lc1 and I1 follow L1 as the morph needs). ``random`` seeds the
    starts (an int, a ``RandomState`` or None); ``environment_kwargs`` go to
    ``control.Environment`` (time_limit in seconds, n_sub_steps, flat_observation...).
    Bad names and values raise ``InputError``.
    """
    system = _system(system, params)
    if growth is not None:
        system = system.grow(real("growth", growth, lo=0, lo_open=True), family)
    physics = Physics.from_system(system)
    frame = _frame(system, family)
    start = hanging(frame)
    task = choice(f"task of {system.name}", task, _tasks(start))
    return _environment(physics, Task(frame.dimensionless_coordinates,
                                      start if task == "swingup" else None, random=random),
                        environment_kwargs)


def tasks(system) -> tuple[str, ...]:
    """The tasks ``system`` (a name or a System) offers: swingup where it can hang."""
    return _tasks(hanging(_frame(_system(system, {}))))


def _tasks(hanging_state) -> tuple[str, ...]:
    return TASKS if hanging_state is not None else TASKS[:1]


def _frame(system: System, family: str | None = None) -> System:
    """The system whose dimensionless coordinates the agent sees: the target at the
    limit of growth under ``family``, or ``system`` itself if it does not morph (a
    family named for it: InputError)."""
    if family is not None:
        system.family(family)
    return system.target_system(family) if system.target is not None else system


def hanging(frame: System) -> np.ndarray | None:
    """The hanging state of ``frame``'s dimensionless coordinates: rho = 0 and each angle
    0 or pi, the one such equilibrium where gravity's stiffness dG/dq is positive on the
    angles (stable) and zero along rho (a cart, free to move: the gravity of a ball on
    its beam depends on rho, and the balls have none: None)."""
    coords = frame.dimensionless_coordinates
    eq = frame.equations("dimensionless")
    angles = [i for i, c in enumerate(coords) if c != "rho"]
    d = 1e-6  # central differences: sin and cos, exact to ~1e-10
    for corner in itertools.product((0.0, np.pi), repeat=len(angles)):
        q = np.zeros(len(coords))
        q[angles] = corner
        K = np.array([(eq.gravity(q + h) - eq.gravity(q - h)) / (2 * d)
                      for h in d * np.eye(len(q))]).T
        free = np.allclose(np.delete(K, angles, axis=1), 0, atol=1e-9)
        if free and np.all(np.linalg.eigvalsh(K[np.ix_(angles, angles)]) > 0):
            return q
    return None


def _system(system, params: dict) -> System:
    """``system`` (a name, or a System whose parameters ``params`` replace) as a System."""
    if isinstance(system, System):
        return type(system)(system.params.replace(**params)) if params else system
    if not isinstance(system, str):
        raise InputError("system", f"must be a system name or a System, got {system!r}")
    return get(system, **params)


def _environment(physics, task, kwargs) -> control.Environment:
    """``control.Environment`` with the defaults of the module docstring; a bad keyword
    or value is an InputError."""
    kwargs = dict(kwargs or {})
    known = [n for n in inspect.signature(control.Environment).parameters
             if n not in ("physics", "task")]
    for name in kwargs:
        choice("environment_kwargs key", name, known)
    if "n_sub_steps" not in kwargs and "control_timestep" not in kwargs:
        kwargs["n_sub_steps"] = N_SUB_STEPS
    kwargs.setdefault("time_limit", EPISODE * physics.scaling.gamma)
    try:
        return control.Environment(physics, task, **kwargs)
    except (TypeError, ValueError) as exc:
        raise InputError("environment_kwargs", str(exc)) from None


class Physics(mujoco.Physics):
    """A system's MuJoCo model, read and set in its target's dimensionless coordinates.

    The model contract (``sim.plant``): the first n joints are the thesis's
    coordinates q, the rest tied to them, qpos = J q; the dimensionless state is
    ``Scaling.state`` of (q, q'), signed into the target's by ``System.to_target``.
    """

    @classmethod
    def from_system(cls, system: System) -> "Physics":
        """The physics of ``system``'s joint model, stepping PHYSICS_STEP gamma."""
        physics = cls.from_model(wrapper.MjModel(mu.compile_model(system.mjcf("joint"))))
        physics.set_system(system)
        physics.model.opt.timestep = PHYSICS_STEP * physics.scaling.gamma
        return physics

    def set_system(self, system: System) -> None:
        """Read and set this physics as ``system`` (its scaling and its reduction J)."""
        self.system, self.scaling = system, system.scaling()
        self.J = reduction(self.model.ptr, len(system.coordinates))

    def copy(self, share_model=False):
        new = super().copy(share_model)
        new.set_system(self.system)
        return new

    def dimensionless_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, q') in the target's dimensionless coordinates (their rates in t/gamma)."""
        n = self.J.shape[1]
        q, qd = self.scaling.state(self.data.qpos[:n], self.data.qvel[:n])
        return self.system.to_target(q, qd) if self.system.target is not None else (q, qd)

    def set_dimensionless_state(self, q, qd) -> None:
        """Set qpos = J q, qvel = J q' from the target's dimensionless (q, q')."""
        if self.system.target is not None:
            q, qd = self.system.from_target(q, qd)
        q, qd = self.scaling.state_back(q, qd)
        self.data.qpos[:] = self.J @ q
        self.data.qvel[:] = self.J @ qd

    def dimensionless_control(self) -> np.ndarray:
        """The inputs now applied, u_N = s_u ctrl."""
        return self.scaling.input(self.control())


class Task(base.Task):
    """Balance (``start`` None) or swing up from ``start``, in the coordinates ``coordinates``
    (the target's dimensionless ones); the reward of the module docstring."""

    def __init__(self, coordinates, start=None, random=None):
        self.coordinates = tuple(coordinates)
        self._angles = np.array([c != "rho" for c in self.coordinates])
        self._start = start
        super().__init__(random=random)

    def initialize_episode(self, physics):
        n = len(self.coordinates)
        if self._start is None:
            spread = np.where(self._angles, BALANCE_ANGLE, BALANCE_RHO)
            q = self.random.uniform(-spread, spread)
        else:
            q = self._start + START_NOISE * self.random.randn(n)
        physics.set_dimensionless_state(q, START_NOISE * self.random.randn(n))
        super().initialize_episode(physics)

    def action_spec(self, physics):
        """The dimensionless inputs: unbounded, or MuJoCo's ctrlrange times s_u."""
        m, s_u = physics.model, physics.scaling.s_u
        if not m.actuator_ctrllimited.any():
            return specs.Array((m.nu,), float, name="u_N")
        limited = m.actuator_ctrllimited.astype(bool)
        bounds = np.where(limited[:, None], m.actuator_ctrlrange * s_u[:, None], [-np.inf, np.inf])
        return specs.BoundedArray((m.nu,), float, bounds.min(axis=1), bounds.max(axis=1),
                                  name="u_N")

    def before_step(self, action, physics):
        physics.set_control(physics.scaling.input_back(action))

    def get_observation(self, physics):
        q, qd = physics.dimensionless_state()
        return collections.OrderedDict(position=q, velocity=qd)

    def get_reward(self, physics):
        q, qd = physics.dimensionless_state()
        a = self._angles
        upright = np.prod((1 + np.cos(q[a])) / 2)
        centred = np.prod((1 + rewards.tolerance(q[~a], margin=RHO_MARGIN)) / 2)
        small_control = (4 + np.mean(rewards.tolerance(
            physics.dimensionless_control(), margin=CONTROL_MARGIN, value_at_margin=0,
            sigmoid="quadratic"))) / 5
        small_velocity = (1 + np.min(rewards.tolerance(qd[a], margin=RATE_MARGIN))) / 2
        return float(upright * centred * small_control * small_velocity)
