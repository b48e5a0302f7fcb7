"""The morph at the level of the vector field: how fast the original's
dimensionless accelerations approach the target's as R or L1 grows.

At a growth value P the original system (``System.grow``) and its target (at
``System.target_params``) are evaluated at the same dimensionless state and
input, matched through the target's coordinates (q_original = D q_target, D =
diag(target_signs); accelerations map the same way). The error at P is the
largest difference of the dimensionless accelerations over the states; the
convergence order p is minus the least-squares slope of log error against
log P (``fit_order``: none, with the reason, from fewer than three distinct values or
values spanning less than a decade; no order fails the check). Both systems are
evaluated either from the analytic dimensionless forms (``engine="analytic"``) or from
their MuJoCo models, with the states mapped back to dimensional ones
(``engine="mujoco"``).
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import NamedTuple

import numpy as np

from ..sim.plant import MujocoPlant
from ..errors import InputError
from ..systems import System, lookup, morphing

#: default sweep: P = reference * 10^1 ... 10^4, three decades
DEFAULT_DECADES = (1.0, 4.0)
DEFAULT_POINTS = 7
#: the fitted order passes within this of the derived order. Measured fits sit
#: within 0.02 of it over 10^1-10^4 (the next-order term biases the first
#: point by ~1/10 of the leading one); 0.1 leaves a five-fold margin and still
#: tells order 1 from order 2.
ORDER_TOLERANCE = 0.1
#: an order is fitted only over values spanning at least this factor (one decade) ...
DECADE = 10.0
#: ... and at least this many distinct values (two points always lie on a line)
LEAST_VALUES = 3


@dataclass
class MorphResult:
    original: str
    target: str
    parameter: str
    family: str
    engine: str
    values: list = field(default_factory=list)
    errors: list = field(default_factory=list)
    order: float | None = None
    expected_order: int = 0
    passed: bool = False
    #: why ``order`` is None (``fit_order``); None where it was fitted
    order_reason: str | None = None

    def asdict(self):
        return asdict(self)


def default_values(system: System, decades=DEFAULT_DECADES, points=DEFAULT_POINTS):
    ref = system.reference()
    return list(ref * np.logspace(*decades, points))


def matched_states(system: System, n: int, seed: int):
    """n random dimensionless (q, q', u) in the target's coordinates, O(1) each, as
    (n, dim), (n, dim) and (n, m) arrays (drawn state by state: q, q', then u)."""
    rng = np.random.default_rng(seed)
    dim, m = len(system.coordinates), len(system.inputs)
    half = np.repeat([1.5, 1.5, 1.0], [dim, dim, m])
    x = -half + 2 * half * rng.random((n, 2 * dim + m))  # Generator.uniform's lo + (hi - lo) U
    return x[:, :dim], x[:, dim:2 * dim], x[:, 2 * dim:]


def _accelerations(system: System, engine: str):
    """qn'' as a function of stacked (qn, qn', un) for ``system`` on ``engine``."""
    if engine == "analytic":
        return system.equations("dimensionless").stacked().accelerations
    if engine != "mujoco":
        raise InputError("engine", f"must be analytic or mujoco, got {engine!r}")
    plant, sc = MujocoPlant(system), system.scaling()

    def accelerations(qn, qnd, un):
        q, qd = sc.state_back(qn, qnd)
        return sc.acceleration(plant.stacked_accelerations(q, qd, sc.input_back(un)))
    return accelerations


def vector_field_error(original: System, target, states, engine: str) -> float:
    """max over states of |qn''_original - qn''_target| at matched states, both in the
    target's coordinates (``System.from_target`` and ``to_target``); ``target``: the
    target System, or its accelerations on ``engine`` where a sweep holds them."""
    f_orig = _accelerations(original, engine)
    f_target = _accelerations(target, engine) if isinstance(target, System) else target
    q, qd, u = states
    a_orig, _ = original.to_target(f_orig(*original.from_target(q, qd), u), qd)
    return float(np.max(np.abs(a_orig - f_target(q, qd, u))))


class Order(NamedTuple):
    """A fitted order, or None with the reason it cannot be trusted."""

    order: float | None
    reason: str | None


def fit_order(values, errors, *, span: float = DECADE) -> Order:
    """p in error ~ P^-p, minus the least-squares log-log slope: the one fit of every
    order the package reports. No order (None, with the reason) from fewer than
    ``LEAST_VALUES`` distinct values, from values spanning less than ``span`` (default one
    decade: over 1 to 1.0000000000001 any rounding is a slope), or where an error is not
    positive and finite (no logarithm)."""
    values, errors = [float(v) for v in values], [float(e) for e in errors]
    bad = next(((v, e) for v, e in zip(values, errors) if not (np.isfinite(e) and e > 0)), None)
    if bad is not None:
        return Order(None, f"the error at {bad[0]:.6g} is {bad[1]!r}, not positive and "
                           f"finite: it has no logarithm")
    distinct = sorted(set(values))
    if len(distinct) < LEAST_VALUES:
        return Order(None, f"{len(distinct)} distinct value{'s' * (len(distinct) != 1)} "
                           f"({', '.join(f'{v:.15g}' for v in distinct) or 'none'}): an order "
                           f"needs at least {LEAST_VALUES}")
    if distinct[-1] < span * distinct[0]:
        return Order(None, f"the values span {distinct[0]:.6g} to {distinct[-1]:.6g}, a "
                           f"factor of {distinct[-1] / distinct[0]:.6g}: an order needs a "
                           f"factor of at least {span:g}")
    slope = np.polyfit(np.log(values), np.log(errors), 1)[0]
    return Order(float(-slope), None)


def order_passed(order: float | None, expected: int, tolerance: float) -> bool:
    """Whether a fitted ``order`` is within ``tolerance`` of the ``expected`` one; no
    order (``fit_order``'s None) never passes."""
    return order is not None and abs(order - expected) <= tolerance


def convergence(name: str, *, family: str | None = None, values=None, engine: str = "analytic",
                states: int = 20, seed: int = 0, base: System | None = None) -> MorphResult:
    """The vector-field error of the morph of ``name`` over ``values`` of its growth parameter."""
    cls = lookup(name)
    if cls.target is None:
        raise InputError("system", f"{name} does not morph; morphing systems: {', '.join(morphing())}")
    system = base or cls()
    growth = system.growth_family(family)
    values = default_values(system) if values is None else list(values)
    target = system.target_system(growth.name)
    samples = matched_states(target, states, seed)
    f_target = _accelerations(target, engine)
    errors = [vector_field_error(system.grow(v, growth.name), f_target, samples, engine)
              for v in values]
    fit = fit_order(values, errors)
    return MorphResult(name, cls.target.name, cls.growth_parameter, growth.name, engine,
                       [float(v) for v in values], errors, fit.order, growth.expected_order,
                       order_passed(fit.order, growth.expected_order, ORDER_TOLERANCE),
                       fit.reason)

