"""Linear-quadratic regulators at the upright, designed dimensionless: the thesis's
question of section 7.2, "What effect does the morphing process have on
non-energy-based controllers?", asked of the textbook non-energy-based law.

Equilibrium. Every study's goal is q_n = 0 in the target's dimensionless
coordinates (``System.from_target`` maps it to the original's: 0 again), so q* = 0
in the dimensionless and morphed forms and q* = the scaling's q0 in full form: the
beam or arc level with the ball at its centre, the pendulums upright, both links
of the two-link arm up.

Linearization (exact). With M(q) q'' + C(q, q') q' + G(q) = B u (eq 3.1.21) and
G(q*) = 0, C(q, q') q' is quadratic in q' but for a damping D q' (D = C(q*, 0),
zero in the thesis's systems), so to first order about (q*, 0, 0)

    x' = A x + B_x u,   A = [[0, I], [-M^-1 dG/dq, -M^-1 D]],   B_x = [[0], [M^-1 B]],

M, D and B at q*, dG/dq from sympy (the form's symbolic gravity, ``gravity_jacobian``).

Design. In the dimensionless form u_N = -K_n x_n, x_n = (q_n - q_n*, q_n'), minimizes
the integral of x_n^T Q x_n + u_N^T R u_N over dimensionless time t/gamma, Q and R
diagonal and dimensionless (``LQRWeights``, default I and I), K_n = R^-1 B_x^T P with
P from the continuous algebraic Riccati equation. Held weights are the morph of the
law: the original at P runs the LQR of its dimensionless linearization at P with
the base's Q and R, the target the LQR of the morphed equations (the target's
dimensionless ones at the limit). The full law is the dimensionless one in the
system's units (``systems.base.Scaling``): x_n = T (x - x*), T = diag(S, gamma S),
u = u_N / s_u, so K = s_u^-1 K_n T, which is also the LQR of the full linearization
with weights T^T Q T and s_u R s_u (the cost only gains the clock's factor 1/gamma).

Registered as ``lqr`` for every system (``controllers.ANY``: the package's and those a
system file loads) that declares itself ``stabilizable`` (``System.stabilizable``, true
unless a system says otherwise, as the acrobot does).
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from morphval.errors import GAIN_MAGNITUDE, InputError, real
from morphval.systems import System

from . import ANY, register
from .base import Controller

#: |G(q*)| above this, relative to |dG/dq| (one unit of displacement), is no equilibrium:
#: the thesis systems' upright leaves 1e-16 (sin(pi) in the arms' full forms)
EQUILIBRIUM_RTOL = 1e-9


def _diagonal(name: str, value) -> tuple | None:
    """``value`` (None, a number or a sequence of numbers) as a tuple of weights in
    (0, GAIN_MAGNITUDE], or None (ones)."""
    if value is None:
        return None
    entries = (value,) if np.ndim(value) == 0 and not isinstance(value, (str, bytes)) else value
    if isinstance(entries, (str, bytes)) or not hasattr(entries, "__iter__"):
        raise InputError(name, f"must be a positive number or a sequence of them, got {value!r}")
    out = tuple(real(f"{name}[{i}]", x, lo=0.0, hi=GAIN_MAGNITUDE, lo_open=True)
                for i, x in enumerate(entries))
    if not out:
        raise InputError(name, "must hold at least one weight, got none")
    return out


@dataclass(frozen=True)
class LQRWeights:
    """The dimensionless weights, held as the system grows: Q the diagonal on
    (q_n - q_n*, q_n') (2 n entries, coordinates then rates, in the coordinates of the
    form the law is designed in), R the diagonal on u_N (m entries). None: all ones;
    a single number is broadcast. Every weight in (0, GAIN_MAGNITUDE]."""

    Q: tuple | None = None
    R: tuple | None = None

    def __post_init__(self):
        object.__setattr__(self, "Q", _diagonal("gains.Q", self.Q))
        object.__setattr__(self, "R", _diagonal("gains.R", self.R))

    def matrices(self, n: int, m: int) -> tuple[np.ndarray, np.ndarray]:
        """(diag Q, diag R) for n coordinates and m inputs."""
        return _weight("gains.Q", self.Q, 2 * n), _weight("gains.R", self.R, m)


def _weight(name: str, diagonal, size: int) -> np.ndarray:
    if diagonal is None:
        return np.eye(size)
    if len(diagonal) not in (1, size):
        raise InputError(name, f"needs 1 or {size} weights here, got {len(diagonal)}")
    return np.diag(np.broadcast_to(np.array(diagonal), (size,)))


def equilibrium(system: System, form: str) -> np.ndarray:
    """q* of ``form``: the studies' goal q_n = 0, in full form the scaling's q0."""
    n = len(system.form_coordinates(form))
    return system.scaling().q0 if form == "full" else np.zeros(n)


@functools.lru_cache(maxsize=None)
def gravity_jacobian(cls: type[System], form: str):
    """(f, names): dG/dq of ``cls``'s ``form`` as f(values of the parameters (or groups)
    ``names``, q), from the symbolic equations (once per class and form)."""
    import sympy as sp

    eq = cls().equations(form, symbolic=True)
    q = sp.symbols(f"q0:{len(eq.coordinates)}", real=True)
    dG = eq.gravity(list(q)).jacobian(q)
    params = sorted(dG.free_symbols - set(q), key=str)
    return sp.lambdify([params, q], dG, "numpy"), tuple(str(s) for s in params)


def linearize(system: System, form: str, family: str | None = None):
    """(A, B_x) of ``form`` at (q*, 0, 0), continuous time (module docstring)."""
    eq = system.equations(form, family=family)
    q_star = equilibrium(system, form)
    n = len(q_star)
    f, names = gravity_jacobian(type(system), form)
    dG = np.array(f([getattr(eq.p, k) for k in names], q_star), dtype=float).reshape(n, n)
    G = eq.gravity(q_star)
    if np.max(np.abs(G)) > EQUILIBRIUM_RTOL * max(np.max(np.abs(dG)), 1e-300):
        raise InputError("system", f"{system.name} ({form}) is not at rest at q* = "
                                   f"{q_star.tolist()}: G(q*) = {G.tolist()}")
    M = eq.mass_matrix(q_star)
    D = eq.coriolis_matrix(q_star, np.zeros(n))
    B = eq.input_matrix()
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, dG), -np.linalg.solve(M, D)]])
    return A, np.vstack([np.zeros_like(B), np.linalg.solve(M, B)])


def design(A, B, Q, R, what: str) -> np.ndarray:
    """K = R^-1 B^T P of the continuous Riccati equation; an InputError naming ``what``
    where no solution stabilizes (A - B K Hurwitz)."""
    from scipy.linalg import solve_continuous_are

    try:
        P = solve_continuous_are(A, B, Q, R)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise InputError("system", f"{what}: no stabilizing LQR at the upright (controllability "
                                   f"rank {_rank(A, B)} of {len(A)}; {exc})") from None
    K = np.linalg.solve(R, B.T @ P)
    if not np.all(np.linalg.eigvals(A - B @ K).real < 0):
        raise InputError("system", f"{what}: the Riccati solution does not stabilize")
    return K


def _rank(A, B) -> int:
    """The rank of the controllability matrix [B, A B, ..., A^(2n-1) B]."""
    blocks = [B]
    for _ in range(len(A) - 1):
        blocks.append(A @ blocks[-1])
    return int(np.linalg.matrix_rank(np.hstack(blocks)))


def dimensionless_gains(system: System, form: str, weights: LQRWeights,
                        family: str | None = None) -> np.ndarray:
    """K_n of the dimensionless (or morphed) form with ``weights``."""
    A, B = linearize(system, form, family)
    Q, R = weights.matrices(len(A) // 2, B.shape[1])
    return design(A, B, Q, R, f"{system.name} ({form})")


def full_gains(system: System, weights: LQRWeights) -> np.ndarray:
    """K = s_u^-1 K_n diag(S, gamma S): the dimensionless LQR in the system's units."""
    sc = system.scaling()
    K_n = dimensionless_gains(system, "dimensionless", weights)
    return K_n * np.concatenate([sc.S, sc.gamma * sc.S]) / sc.s_u[:, None]


class LQR(Controller):
    """u = -K (x - x*), x = (q, q'), in ``form``; ``gains`` the held ``LQRWeights``.

    ``K`` (m x 2n) and ``goal`` (x*) are plain floats, so ``inputs`` is elementwise:
    one state of floats, or a batch of arrays."""

    name = "lqr"

    def __init__(self, system: System, form: str, gains: LQRWeights, family: str | None = None):
        system.check_form(form)
        if not isinstance(gains, LQRWeights):
            raise InputError("gains", f"the LQR's gains are LQRWeights, got {gains!r}")
        self.system, self.form, self.gains = system.name, form, gains
        K = (full_gains(system, gains) if form == "full"
             else dimensionless_gains(system, form, gains, family))
        goal = np.concatenate([equilibrium(system, form), np.zeros(K.shape[1] // 2)])
        self.K = tuple(tuple(float(k) for k in row) for row in K)
        self.goal = tuple(float(x) for x in goal)

    def inputs(self, t, q, qd):
        x = tuple(q) + tuple(qd)
        return tuple(-sum(k * (xj - gj) for k, xj, gj in zip(row, x, self.goal))
                     for row in self.K)


def _factory(system, form, gains=None, family=None):
    if system.target is not None or family is not None:
        family = system.family(family)
    return LQR(system, form, gains or LQRWeights(), family)


register(ANY, "lqr", serves=lambda cls: cls.stabilizable)(_factory)
