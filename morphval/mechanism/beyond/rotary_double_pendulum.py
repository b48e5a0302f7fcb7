"""Rotary double pendulum (beyond the thesis: section 7.2's "more degrees of freedom");
morphs to a double inverted pendulum on a cart.

The rotary pendulum (section 4.2) whose pendulum has two links: the arm R with
its tip mass m_a on a turntable phi, and in the plane through the tip normal
to the arm two massless rods with bobs, theta1 from upright toward increasing
phi and theta2 relative (``mechanism.examples.ROTARY_DOUBLE_PENDULUM``); the
arm torque tau. As R grows with everything else held, the tip's arc becomes
rho = phi R / l1 and the arm a cart of mass m_a: ``cart_double_pole``
(``mechanism.examples.CART_DOUBLE_POLE``), the arm torque over R the cart
force, as the rotary pendulum becomes the cart-pole (section 4.3).
"""
from __future__ import annotations

from .. import examples
from ..system import described, growth

CartDoublePole = described(examples.CART_DOUBLE_POLE, name="cart_double_pole",
                           title="double inverted pendulum on a cart", section="7.2.3",
                           reference_length="l1", reference_mass="m1")

RotaryDoublePendulum = described(
    examples.ROTARY_DOUBLE_PENDULUM, name="rotary_double_pendulum",
    title="rotary double pendulum", section="7.2.3", reference_length="l1", reference_mass="m1",
    grow="R", families=(growth("fixed", "R", "R grows, every other parameter held", 2),),
    target=CartDoublePole)
RotaryDoublePendulumParams, CartDoublePoleParams = RotaryDoublePendulum.Params, CartDoublePole.Params
