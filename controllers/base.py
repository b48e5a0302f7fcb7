"""What every thesis control law shares: a callable u = f(t, q, q').

A controller is bound to one system and one form of its equations
(``morphval.systems.base.FORMS``): for ``full`` it reads the thesis's
dimensional coordinates and returns the dimensional inputs; for
``dimensionless`` it reads the dimensionless coordinates (derivatives with
respect to t/gamma) and returns tau_N; for ``morphed`` it reads the morphed
form's coordinates (the target's dimensionless ones). Controllers are pure
numpy and know nothing of MuJoCo.

A denominator of a control law that passes through zero raises
``ControllerSingularity``; the rollout reports it as the run's cause of
divergence, never as a silent inf.

Every thesis law is written once, elementwise (``Controller.inputs``): its
arithmetic takes the coordinates as Python floats, one state, or as numpy
arrays of one shape, a batch of states. ``sin`` and ``cos`` below
pick ``math`` for a float (a fifth of numpy's cost on a scalar, measured:
0.8 us for the cart-pole law against 6 us) and numpy for an array, so the one
expression is the rollout's per-step fast path and the batch's vectorized law.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def _elementwise(scalar, array):
    def f(x):
        return scalar(x) if isinstance(x, float) else array(x)
    f.__name__, f.__doc__ = scalar.__name__, f"math.{scalar.__name__} of a float, else numpy's."
    return f


sin, cos = _elementwise(math.sin, np.sin), _elementwise(math.cos, np.cos)


class ControllerSingularity(ArithmeticError):
    """A control law's denominator vanished (or the input is not finite)."""


#: a denominator smaller than this (relative to its scale) counts as zero
SINGULAR = 1e-9
#: ... as does one of at most SINGULAR of the smallest scale (1e-300)
_TINY = SINGULAR * 1e-300


def guard(value, scale, what: str):
    """``value`` if it is safely nonzero relative to ``scale``, else raise.

    On arrays (a batch of states) a singular entry becomes NaN instead, so that the
    batch marks that one state's input non-finite and goes on with the others.
    """
    if isinstance(value, float):
        size = abs(value)     # NaN fails every comparison: it is singular too
        if size > SINGULAR * abs(scale) and size > _TINY and size != math.inf:
            return value
        raise ControllerSingularity(f"{what} = {value:.3g} (singular)")
    bad = ~np.isfinite(value) | (np.abs(value) <= np.maximum(SINGULAR * np.abs(scale), _TINY))
    return np.where(bad, np.nan, value)


@dataclass(frozen=True)
class EnergyShaping:
    """Where an energy-shaping law's desired mass matrix M_d and potential V_d are read
    (section 7.2's conditions C1 and C2, ``morphval.studies.sufficient``): in the law's
    own ``coordinates``, at its ``equilibrium``, M_d's positive-definite interval along
    the coordinate ``angle``."""

    coordinates: tuple
    equilibrium: tuple
    angle: str


class Controller:
    """Base class: subclasses set ``name``, ``system``, ``form`` and implement ``inputs``.

    Declared hooks, each with a default, so that every caller may ask every law:
    ``gains`` (the law's gain object, which a growth study holds dimensionless as the
    system grows; None: a law without gains, rebuilt by its factory's defaults),
    ``denominators`` (none: a law that cannot pass through a singularity) and
    ``energy_shaping`` (None: a law that shapes no energy; an ``EnergyShaping`` law writes
    ``desired_mass``, ``desired_potential`` and ``symbolic_shaping``)."""

    name: str = ""
    system: str = ""
    form: str = "full"
    gains = None
    energy_shaping: EnergyShaping | None = None

    def denominators(self, q, qd) -> dict:
        """Name -> value of each denominator of the law at (q, q') (floats, or arrays as
        ``inputs`` takes them): the ``singular_law`` monitor stops a run where one changes
        sign. Default: none (``{}``)."""
        return {}

    def desired_mass(self, angle: float) -> np.ndarray:
        """An energy-shaping law's M_d at its equilibrium, ``energy_shaping.angle`` at
        ``angle`` [rad] (the other coordinates at the equilibrium)."""
        raise NotImplementedError(f"{self.name} shapes no energy")

    def desired_potential(self, q):
        """An energy-shaping law's V_d at the sympy coordinates ``q``."""
        raise NotImplementedError(f"{self.name} shapes no energy")

    def symbolic_shaping(self, base, family: str, epsilon):
        """(M_d, V_d, numbers) of this law on ``base`` (its gains held) as sympy, the
        groups written in epsilon ~ 1/P under ``family`` (``System.growth_substitution``):
        M_d a Matrix at the equilibrium, V_d a function of sympy q, ``numbers`` the
        substitution of the remaining groups' symbols by ``base``'s values."""
        raise NotImplementedError(f"{self.name} shapes no energy")

    @classmethod
    def has_denominators(cls) -> bool:
        """Whether the law declares denominators (overrides ``denominators``): only then
        does the ``singular_law`` monitor apply to its runs."""
        return cls.denominators is not Controller.denominators

    def inputs(self, t: float, q, qd) -> tuple:
        """The law's m inputs at (q, q'), unchecked: q and q' are sequences of floats
        (one state) or of equal-shaped arrays (a batch), and so is each input."""
        raise NotImplementedError

    def __call__(self, t: float, q, qd) -> np.ndarray:
        """The inputs at one state, as a checked array (``checked``)."""
        return self.checked(self.inputs(t, tuple(map(float, q)), tuple(map(float, qd))))

    def checked(self, u) -> np.ndarray:
        u = np.atleast_1d(np.asarray(u, dtype=float))
        if not np.all(np.isfinite(u)):
            raise ControllerSingularity(f"{self.name} gave a non-finite input {u}")
        return u
