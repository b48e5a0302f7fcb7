"""The thesis's rotary pendulum with full inertia tensors (beyond the thesis: issue 18's
morphs in three dimensions); morphs to a cart-pole whose pole is the rigid pendulum.

The rotary pendulum of section 4.2 (the arm's mass m_a at R, turned by tau about the
vertical at phi; the pendulum hinged at its tip, theta from upright toward increasing
phi) with a centroidal principal tensor per body: the arm's (J_a1 about its length,
J_a2 across), the pendulum's (J_p1 about its length, J_p2 about the horizontal across
its swing, J_p3 about its hinge's axis) (``mechanism.examples.FURUTA``). The morph
survives with its order: as R grows the tip's arc becomes rho = phi R / l, the arm a
cart of mass m_a, and every inertia that turns with the arm about the vertical
(J_a2, and J_p1 cos^2(theta) + J_p2 sin^2(theta) of the pendulum) enters rho's row
over R^2, order 2 as the point masses' terms do; J_p3 stays, about the pendulum's
hinge: ``cart_furuta_pole`` (``mechanism.examples.CART_FURUTA_POLE``), the cart-pole
with a rigid pendulum. A product of inertia between the pendulum's length and its
hinge's axis (a pendulum not symmetric about its swing plane) would couple phi' and
theta' at order 1 (``tests/test_morphs3d.py``).
"""
from __future__ import annotations

from .. import examples
from ..system import described, growth

CartFurutaPole = described(examples.CART_FURUTA_POLE, name="cart_furuta_pole",
                           title="cart-pole with a rigid pendulum", section="7.2.6",
                           reference_length="l", reference_mass="m_p",
                           default_controller="lqr", closed_loop_state=(0.0, 0.4))

Furuta = described(
    examples.FURUTA, name="furuta", title="rotary pendulum with full inertia tensors",
    section="7.2.6", reference_length="l", reference_mass="m_p", grow="R",
    families=(growth("fixed", "R", "R grows, every other parameter held", 2),),
    target=CartFurutaPole, default_controller="lqr",
    closed_loop_state=(0.0, 0.4))
FurutaParams, CartFurutaPoleParams = Furuta.Params, CartFurutaPole.Params
