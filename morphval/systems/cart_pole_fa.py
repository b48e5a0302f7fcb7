"""Fully actuated inverted pendulum cart (thesis section 6.4): the two-link arm's target.

The cart-pole of ``cart_pole`` (same parameters, coordinates q = (x, theta)
and signs) with a second input: a torque tau_theta on the pendulum about its
hinge, in the direction of theta. Dimensionless inputs (Table 6.1 carried to
the cart): tau_N = gamma^2 F/(m_p l), tau_N2 = gamma^2 tau_theta/(m_p l^2), and
the dimensionless equations are eqs 6.4.3-6.4.6.
"""
from __future__ import annotations

from . import mjcf_util as mu
from .cart_pole import CartPole


class CartPoleFA(CartPole):
    name = "cart_pole_fa"
    title = "fully actuated inverted pendulum cart"
    section = "6.4"
    inputs = ("F", "tau_theta")
    default_controller = None
    closed_loop_state = ()

    @staticmethod
    def lagrangian(p):
        """The cart-pole's T and V; the pendulum torque does virtual work on theta."""
        return CartPole.lagrangian(p, B=((1, 0), (0, 1)))

    @staticmethod
    def input_matrix(p, xp):
        """Both coordinates actuated (eq 6.4.6 in dimensional form)."""
        return [[1, 0], [0, 1]]

    @staticmethod
    def input_matrix_n(k, xp):
        """Eq 6.4.6."""
        return [[1, 0], [0, 1]]

    @staticmethod
    def scaling_terms(p, xp):
        """As the cart-pole's, with tau_N2 = gamma^2 tau_theta / (m_p l^2)."""
        terms = CartPole.scaling_terms(p, xp)
        terms["s_u"] = terms["s_u"] + [p.l / p.g / (p.m_p * p.l ** 2)]
        return terms

    def add_motors(self, root, x, theta):
        mu.motor(root, "F", x)
        mu.motor(root, "tau_theta", theta)
