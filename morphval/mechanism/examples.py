"""Three thesis systems written as descriptions (the tests hold them to the thesis).

``CART_POLE`` (section 4.1, eqs 4.1.1-4.1.8): a point-mass cart on a slide x and
a massless rod with a bob, theta from upright, clockwise. ``PENDUBOT`` (section
5.1, eqs 5.1.1-5.1.16): two rigid links, q1 counterclockwise from down, the
shoulder actuated; the second link general (Lc2, I2). ``TWO_LINK`` (section 6.1,
eqs 6.1.1-6.1.20 with the point-mass second link): q1 from +X, both joints
actuated. Parameter names and defaults are the thesis's (Appendices C, E, F).
"""
from __future__ import annotations

from .description import Actuator, Hinge, Link, Mechanism, Parameter, PointMass, Slide

G = Parameter("g", "m/s^2", 9.81, doc="acceleration of gravity")

CART_POLE = Mechanism(
    "cart_pole_described", title="inverted pendulum cart, described",
    parameters=(Parameter("m_c", "kg", 0.44, doc="mass of the cart"),
                Parameter("m_p", "kg", 0.14, doc="mass of the pendulum bob"),
                Parameter("l", "m", 0.215, doc="length of the pendulum"), G),
    bodies=(PointMass("cart", mass="m_c"),
            Link("pole", length="l", mass="m_p", com="l")),
    joints=(Slide("x", parent="world", child="cart", direction="right"),
            Hinge("theta", parent="cart", child="pole", zero="up", sense="cw")),
    actuators=(Actuator("tau_IPC", joint="x"),))


def _arm_parameters(m1, L1, Lc1, I1, m2, L2, *second):
    return (Parameter("m1", "kg", m1, doc="mass of link 1"),
            Parameter("L1", "m", L1, doc="length of link 1"),
            Parameter("Lc1", "m", Lc1, minimum=0, inclusive=True,
                      doc="shoulder to the centre of mass of link 1"),
            Parameter("I1", "kg m^2", I1, minimum=0, inclusive=True,
                      doc="centroidal inertia of link 1"),
            Parameter("m2", "kg", m2, doc="mass of link 2"),
            Parameter("L2", "m", L2, doc="length of link 2"), *second, G)


PENDUBOT = Mechanism(
    "pendubot_described", title="pendubot, described",
    parameters=_arm_parameters(
        2.0, 2.0, 1.0, 0.667, 1.0, 0.5,
        Parameter("Lc2", "m", 0.5, doc="elbow to the centre of mass of link 2"),
        Parameter("I2", "kg m^2", 0.0, minimum=0, inclusive=True,
                  doc="centroidal inertia of link 2")),
    bodies=(Link("link1", length="L1", mass="m1", com="Lc1", inertia="I1"),
            Link("link2", length="L2", mass="m2", com="Lc2", inertia="I2")),
    joints=(Hinge("q1", parent="world", child="link1", zero="down"),
            Hinge("q2", parent="link1", child="link2")),
    actuators=(Actuator("u", joint="q1"),))

TWO_LINK = Mechanism(
    "two_link_described", title="two-link manipulator, described",
    parameters=_arm_parameters(10.0, 1.0, 0.5, 10.0 / 12.0, 5.0, 1.0),
    bodies=(Link("link1", length="L1", mass="m1", com="Lc1", inertia="I1"),
            Link("link2", length="L2", mass="m2", com="L2")),
    joints=(Hinge("q1", parent="world", child="link1", zero="right"),
            Hinge("q2", parent="link1", child="link2")),
    actuators=(Actuator("u1", joint="q1"), Actuator("u2", joint="q2")))

EXAMPLES = {m.name: m for m in (CART_POLE, PENDUBOT, TWO_LINK)}
