"""Oracles written by someone else: sympy's ``n_link_pendulum_on_cart`` (Kane's method,
``sympy.physics.mechanics.models``) against morphval's cart-pole (section 4.1) and its
described double inverted pendulum on a cart (``cart_double_pole``), both morphval's
analytic equations and its generated MuJoCo models.

sympy's model (read with ``inspect.getsource``): the cart a particle m0 at q0 on the x
axis, link i a massless rod of length l_{i-1} ending in a particle m_i, its angle q_i
*absolute*, counterclockwise from the upward vertical (``B_i.y``, the rod's direction,
is (-sin q_i, cos q_i)), the force F on the cart, generalized speeds u_i = q_i'. Kane's
equations are then M_s(q) u' = f_s(q, u, F), Lagrange's M u' = B F - C u - G.

morphval's angles are clockwise from upright (toward +x, eq 4.1.1), and the second link's
relative to the first: q_s = T q with T constant (``TRANSFORM``). With q_s' = T q' the
virtual work gives M = T^T M_s T and B F - (C q' + G) = T^T f_s.
"""
import functools

import numpy as np
import pytest
import sympy as sp
from sympy.physics.mechanics import dynamicsymbols, models

from morphval import systems as S
from morphval.checks.crosscheck import MUJOCO_TOLERANCE
from morphval.sim.plant import MujocoPlant

#: morphval's system for n links; its parameters for sympy's m_i, l_i, g
SYSTEMS = {1: "cart_pole", 2: "cart_double_pole"}
NAMES = {1: {"m0": "m_c", "m1": "m_p", "l0": "l", "g": "g"},
         2: {"m0": "m_c", "m1": "m1", "m2": "m2", "l0": "l1", "l1": "l2", "g": "g"}}
#: q_s = T q: x kept; each absolute counterclockwise angle minus the sum of morphval's
#: clockwise angles up to it (theta, or theta1 and theta1 + theta2)
TRANSFORM = {1: sp.ImmutableMatrix([[1, 0], [0, -1]]),
             2: sp.ImmutableMatrix([[1, 0, 0], [0, -1, 0], [0, -1, -1]])}
#: MuJoCo against the oracle, relative as ``crosscheck`` (M: max|dM| / max|M|; bias:
#: max|db| / (max|C q'| + max|G|)), over STATES random states at each of four parameter
#: sets: measured worst M 5.8e-14, bias 1.5e-13 (cart_pole), M 4.9e-14, bias 1.6e-14
#: (cart_double_pole): rounding, and the point masses' tiny legal inertia (contracts
#: section 3, item 3). The bar is the cross-check's own, 1e-9: over 6000x margin
MUJOCO_BAR = MUJOCO_TOLERANCE
STATES = 50


@functools.cache
def oracle(n, transform=None):
    """sympy's M and f, and B, in morphval's coordinates and parameter names (module
    docstring; ``transform`` in place of T): (q, q', M, bias = C q' + G, B), sympy."""
    kane = models.n_link_pendulum_on_cart(n=n)
    system = S.get(SYSTEMS[n])
    symbols = system.equations("full", symbolic=True).p
    q = sp.Matrix(sp.symbols(system.coordinates))
    qd = sp.Matrix(sp.symbols([f"{c}_dot" for c in system.coordinates]))
    T = TRANSFORM[n] if transform is None else transform
    qs, us = dynamicsymbols(f"q:{n + 1}"), dynamicsymbols(f"u:{n + 1}")
    F = dynamicsymbols("F")
    mapping = dict(zip(qs, T * q)) | dict(zip(us, T * qd))
    mapping |= {sp.Symbol(k): getattr(symbols, v) for k, v in NAMES[n].items()}
    M = (T.T * kane.mass_matrix * T).subs(mapping, simultaneous=True)  # l0 -> l1, l1 -> l2
    f = (T.T * kane.forcing).subs(mapping, simultaneous=True)
    B = f.jacobian([F])
    bias = -f.subs(F, 0)
    return q, qd, M, bias, B


def morphval_terms(n, q, qd):
    e = S.get(SYSTEMS[n]).equations("full", symbolic=True)
    return e.mass_matrix(list(q)), e.bias(list(q), list(qd)), e.input_matrix()


def vanishes(matrix):
    """Every entry zero: the angle sums expanded (sin(theta1 + theta2), ...) and each
    sin(a)^2 written 1 - cos(a)^2, a polynomial in the sines and cosines that is zero."""
    for x in matrix:
        x = sp.expand(sp.expand_trig(x))
        angles = {f.args[0] for f in x.atoms(sp.sin, sp.cos)}
        if sp.expand(x.subs({sp.sin(a) ** 2: 1 - sp.cos(a) ** 2 for a in angles})) != 0:
            return False
    return True


@pytest.mark.parametrize("n", sorted(SYSTEMS))
def test_analytic_equations_are_the_oracles(n):
    q, qd, M_s, bias_s, B_s = oracle(n)
    M, bias, B = morphval_terms(n, q, qd)
    assert vanishes(M - M_s), (M - M_s).applyfunc(sp.simplify)
    assert vanishes(bias - bias_s), (bias - bias_s).applyfunc(sp.simplify)
    assert vanishes(B - B_s)


def test_the_comparison_sees_a_wrong_sign():
    """The oracle read with sympy's angle as morphval's (T = I) is not the cart-pole."""
    q, qd, M_s, bias_s, _ = oracle(1, transform=sp.ImmutableMatrix(sp.eye(2)))
    M, bias, _ = morphval_terms(1, q, qd)
    assert not vanishes(M - M_s) and not vanishes(bias - bias_s)


@pytest.mark.parametrize("n", sorted(SYSTEMS))
def test_mujoco_is_the_oracle(n):
    """At random states of the defaults and of three random legal parameter sets."""
    q, qd, M_s, bias_s, B_s = oracle(n)
    cls = type(S.get(SYSTEMS[n]))
    symbols = cls.Params.symbols()
    rng = np.random.default_rng(20261219)
    worst_m = worst_b = 0.0
    for system in [cls()] + [cls(cls.Params.sample(rng)) for _ in range(3)]:
        values = {getattr(symbols, k): v for k, v in system.params.asdict().items()}
        G_s = bias_s.subs(dict.fromkeys(qd, 0))
        at = sp.lambdify([list(q), list(qd)], [x.subs(values) for x in (M_s, bias_s, G_s)])
        plant = MujocoPlant(system)
        assert np.array_equal(plant.input_matrix(), np.array(B_s.subs(values), float))
        for _ in range(STATES):
            x, v = rng.uniform(-np.pi, np.pi, n + 1), rng.uniform(-3, 3, n + 1)
            M, bias, G = (np.array(a, float).squeeze() for a in at(x, v))
            M_mj, bias_mj = plant.mass_matrix_and_bias(x, v)
            worst_m = max(worst_m, np.abs(M_mj - M).max() / np.abs(M).max())
            worst_b = max(worst_b, np.abs(bias_mj - bias).max()
                          / (np.abs(bias - G).max() + np.abs(G).max()))
    assert worst_m <= MUJOCO_BAR and worst_b <= MUJOCO_BAR, (worst_m, worst_b)
