"""Three-link arm driven at the shoulder (beyond the thesis: section 7.2's "more
degrees of freedom"); morphs to a double inverted pendulum on a cart.

The pendubot (section 5.1) with a third link: q1 counterclockwise from the
downward vertical, q2 and q3 relative, counterclockwise; link 1 general (m1,
L1, Lc1, I1), links 2 and 3 massless rods with tip masses (m2 at L2, m3 at
L3); the shoulder torque u (``mechanism.examples.THREE_LINK``). Everything is
derived from the description (``mechanism.system``). As L1 grows under the
pendubot's families, the shoulder's lever becomes rho = -(q1 - pi) L1/L2 and
link 1 a cart of mass m1 (``tip``) or m1/3 (``uniform_rod``), which carries
links 2 and 3 upright: ``ThreeLinkTarget``, the shoulder torque over L1 the
force on the cart. It is ``mechanism.examples.CART_DOUBLE_POLE`` with
theta_i = -q_(i+1) (tested).
"""
from __future__ import annotations

from .. import examples
from ..description import Actuator, Hinge, Link, Mechanism, Parameter, PointMass, Slide
from ..system import described, growth
from ...systems.planar_arm import TIP, UNIFORM_ROD

_P = {p.name: p for p in examples.THREE_LINK.parameters}

#: the limit the morph finds: the cart m_c on the rail x, links 2 and 3 hinged on it,
#: q2 counterclockwise from upright and q3 relative, the cart force u
THREE_LINK_TARGET = Mechanism(
    "three_link_target", title="double inverted pendulum on a cart (three-link arm's limit)",
    parameters=(Parameter("m_c", "kg", 2.0, doc="mass of the cart (the limit of link 1)"),
                *(_P[n] for n in ("m2", "L2", "m3", "L3", "g"))),
    bodies=(PointMass("cart", mass="m_c"), Link("link2", length="L2", mass="m2", com="L2"),
            Link("link3", length="L3", mass="m3", com="L3")),
    joints=(Slide("x", parent="world", child="cart", direction="right"),
            Hinge("q2", parent="cart", child="link2", zero="up"),
            Hinge("q3", parent="link2", child="link3")),
    actuators=(Actuator("u", joint="x"),))

ThreeLinkTarget = described(THREE_LINK_TARGET, section="7.2.2", reference_length="L2",
                            reference_mass="m2")


def _family(f):
    return growth(f.name, "L1", f.doc, 1, f.rules, f.held)


ThreeLink = described(examples.THREE_LINK, name="three_link", title="three-link arm",
                      section="7.2.2", reference_length="L2", reference_mass="m2", grow="L1",
                      families=(_family(TIP), _family(UNIFORM_ROD)), target=ThreeLinkTarget)
ThreeLinkParams, ThreeLinkTargetParams = ThreeLink.Params, ThreeLinkTarget.Params
