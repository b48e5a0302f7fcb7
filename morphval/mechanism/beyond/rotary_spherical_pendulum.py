"""Rotary pendulum whose pendulum swings in two axes (beyond the thesis: issue 18's morphs
in three dimensions); morphs to a cart carrying a spherical pendulum.

The rotary pendulum's arm (section 4.2: R, its mass m_a at the tip) turned by tau
about the vertical at phi, and at its tip a pendulum in two angles, theta about the
arm's radial axis (a swing along the tip's travel) and psi as turned (out along the
radius), each hinge damped by d_p (``mechanism.examples.ROTARY_SPHERICAL_PENDULUM``).
As R grows with everything else held, the tip's arc becomes rho = phi R / l and the
arm a cart of mass m_a carrying the pendulum: ``cart_spherical_pendulum``
(``mechanism.examples.CART_SPHERICAL_PENDULUM``), the torque over R the cart's force.
The order falls from the rotary pendulum's 2 to 1: swinging out along the radius, the
bob feels the centrifugal pull m_p R phi'^2, which in rho is m_p rho'^2 l / R
(T's -m_p R l sin(psi) phi'^2), where the planar pendulum's rod takes it.

It hangs at the state 0. Upright, no LQR of the one arm torque exists: at rest the
radial fall psi enters no row the torque reaches (M, and G's Jacobian, are block
diagonal in (phi, theta) and psi to first order), so the linearization's
controllability rank is 4 of 6 with an unstable uncontrolled pair; hanging, that pair
is damped by d_p, the linearization stabilizable, and the LQR damps the swing.
"""
from __future__ import annotations

from .. import examples
from ..system import described, growth

CartSphericalPendulum = described(
    examples.CART_SPHERICAL_PENDULUM, name="cart_spherical_pendulum",
    title="cart with a spherical pendulum", section="7.2.5", reference_length="l",
    reference_mass="m_p", default_controller="lqr", closed_loop_state=(0.0, 0.4, 0.3))

RotarySphericalPendulum = described(
    examples.ROTARY_SPHERICAL_PENDULUM, name="rotary_spherical_pendulum",
    title="rotary spherical pendulum", section="7.2.5", reference_length="l",
    reference_mass="m_p", grow="R",
    families=(growth("fixed", "R", "R grows, every other parameter held", 1),),
    target=CartSphericalPendulum, default_controller="lqr",
    closed_loop_state=(0.0, 0.4, 0.3))
RotarySphericalPendulumParams = RotarySphericalPendulum.Params
CartSphericalPendulumParams = CartSphericalPendulum.Params
