"""Acrobot (beyond the thesis: section 7.2's "more underactuated"); morphs to a free
cart-pole driven by a torque between cart and pole.

The pendubot's arm (section 5.1, ``mechanism.examples.ACROBOT``) actuated at
the elbow only: q1 counterclockwise from the downward vertical, q2 link 2's
angle counterclockwise relative to link 1, the elbow torque u on q2. Written
as a description, so that its equations, its groups and its morph are derived
(``mechanism.system``), not typed. As L1 grows (the pendubot's families: the
``tip`` of link 1 held, or link 1 a ``uniform_rod``) the shoulder's lever
becomes the arc length rho = -(q1 - pi) L1/L2 and the arm a cart of mass m1
(tip) or m1/3 (uniform rod) on a rail, free (no force on it: the elbow torque
is absent from the rho row at every L1, since q2 is relative), carrying link 2
on a hinge at q2 from upright: ``AcrobotTarget``, the torque u on the pole.
"""
from __future__ import annotations

from .. import examples
from ..description import Actuator, Hinge, Link, Mechanism, Parameter, PointMass, Slide
from ..system import described, growth
from ...systems.planar_arm import TIP, UNIFORM_ROD

_P = {p.name: p for p in examples.ACROBOT.parameters}

#: the limit the morph finds (``tests/test_described.py`` holds the two equal): the cart
#: m_c on the rail x, link 2 hinged on it at q2 counterclockwise from upright, the
#: elbow torque u on q2
ACROBOT_TARGET = Mechanism(
    "acrobot_target", title="free cart-pole driven at its hinge (acrobot's limit)",
    parameters=(Parameter("m_c", "kg", 2.0, doc="mass of the cart (the limit of link 1)"),
                *(_P[n] for n in ("m2", "L2", "Lc2", "I2", "g"))),
    bodies=(PointMass("cart", mass="m_c"),
            Link("link2", length="L2", mass="m2", com="Lc2", inertia="I2")),
    joints=(Slide("x", parent="world", child="cart", direction="right"),
            Hinge("q2", parent="cart", child="link2", zero="up")),
    actuators=(Actuator("u", joint="q2"),))

#: no LQR at the upright (``System.stabilizable``): the free cart, torque on the pole,
#: conserves its horizontal momentum; its linearization has controllability rank 2 of 4
#: (singular values 2.9, 2.9, 1.6e-16, 5.9e-17), so no Riccati solution stabilizes it
AcrobotTarget = described(ACROBOT_TARGET, section="7.2.1", reference_length="L2",
                          reference_mass="m2", stabilizable=False)


def _family(f):
    return growth(f.name, "L1", f.doc, 1, f.rules, f.held)


#: without a morphed LQR (its target has none) the acrobot's LQR would morph to nothing
Acrobot = described(examples.ACROBOT, name="acrobot", title="acrobot", section="7.2.1",
                    reference_length="L2", reference_mass="m2", grow="L1",
                    families=(_family(TIP), _family(UNIFORM_ROD)), target=AcrobotTarget,
                    stabilizable=False)
AcrobotParams, AcrobotTargetParams = Acrobot.Params, AcrobotTarget.Params
