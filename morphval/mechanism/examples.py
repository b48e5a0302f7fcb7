"""The thesis's systems, and the systems beyond it, written as descriptions.

Each thesis system's description has its parameters (names, units, defaults,
lower bounds: its ``Params``), coordinates and inputs, so that the equations
compare entry by entry (``tests/test_mechanism_thesis.py`` holds them to the
hand-written full forms and to each system's ``lagrangian``):

* ``BALL_BEAM`` (section 3.1, eqs 3.1.5-3.1.6, 3.1.15, 3.1.26-3.1.28): the
  beam a link on the hinge theta, its centroidal inertia J_beam - m_B l_beam^2
  and its mass centre l_beam across it; the ball rolls on its surface H above
  the pivot, r along it;
* ``BALL_ARC`` (section 3.2, eqs 3.2.1-3.2.2, 3.2.16, 3.2.26-3.2.28): the
  same with a circular track of radius R whose top is H above the pivot, phi
  clockwise about its centre;
* ``CART_POLE`` (section 4.1, eqs 4.1.1-4.1.8): a point-mass cart on a slide x
  and a massless rod with a bob, theta from upright, clockwise;
  ``CART_POLE_FA`` (section 6.4) adds the torque tau_theta on theta;
* ``ROTARY_PENDULUM`` (section 4.2, eqs 4.2.1-4.2.8): a turntable arm R with
  its mass m_a at the tip, the pendulum in the tip's plane, theta from upright
  toward increasing phi;
* ``PENDUBOT`` (section 5.1, eqs 5.1.1-5.1.16): two rigid links, q1
  counterclockwise from down, the shoulder actuated, the second link general
  (Lc2, I2); ``TWO_LINK`` (section 6.1, eqs 6.1.1-6.1.20 with the point-mass
  second link): q1 from +X, both joints actuated.

Each declares the system it ``restates``.

Four systems the thesis does not treat, with thesis-like defaults:
``ACROBOT`` (the pendubot actuated at the elbow, ``systems/described/acrobot.py``),
``THREE_LINK`` (a shoulder-driven three-link arm, whose L1 grows toward a
double inverted pendulum on a cart), ``ROTARY_DOUBLE_PENDULUM`` (a Furuta
pendulum with two links, whose R grows toward the same) and that target,
``CART_DOUBLE_POLE``.

Three in three dimensions (spatial descriptions: hinges about the vertical, a load or
pendulum on two hinges, full inertia tensors), each with its limit: ``TOWER_CRANE``
(``BRIDGE_CRANE``), ``ROTARY_SPHERICAL_PENDULUM`` (``CART_SPHERICAL_PENDULUM``) and
``FURUTA``, the rotary pendulum with a tensor per body (``CART_FURUTA_POLE``).
"""
from __future__ import annotations

import math

from .description import (Actuator, Hinge, Link, Mechanism, Parameter, PointMass, Roll, Slide,
                          Turntable)

G = Parameter("g", "m/s^2", 9.81, doc="acceleration of gravity")


# ---- chapter 3: the ball on a beam and on an arc ---------------------------
def _ball():
    """The ball's parameters (``ball_beam``'s defaults: a 30 mm steel ball)."""
    return (Parameter("m", "kg", 0.11, doc="mass of the ball"),
            Parameter("R_o", "m", 0.015, doc="radius of the ball"),
            Parameter("J_B", "kg m^2", 1.0e-5, doc="centroidal inertia of the ball"),
            Parameter("H", "m", 0.01, minimum=None,
                      doc="rotation point to track surface (may be negative)"))


def _track(name: str, J: str, m: str, l: str):
    """A track on the hinge theta at the origin: inertia J about the pivot, mass m with
    its centre l above the pivot (V = m g l cos(theta), eqs 3.1.28 and 3.2.28)."""
    return Link(name, length=0, mass=m, com=(0, l), inertia=f"{J} - {m}*{l}**2")


BALL_BEAM = Mechanism(
    "ball_beam_described", title="ball and beam, described", restates="ball_beam",
    parameters=_ball() + (
        Parameter("J_beam", "kg m^2", 0.05, doc="inertia of the beam about its rotation point"),
        Parameter("m_B", "kg", 0.6, doc="mass of the beam"),
        Parameter("l_beam", "m", 0.01, minimum=None,
                  doc="rotation point to the beam's centre of mass (up +)"), G),
    bodies=(_track("beam", "J_beam", "m_B", "l_beam"),
            Link("ball", length=0, mass="m", com=0, inertia="J_B")),
    joints=(Hinge("theta", parent="world", child="beam"),
            Roll("r", parent="beam", child="ball", radius="R_o", surface="H")),
    actuators=(Actuator("tau_BB", joint="theta"),))

BALL_ARC = Mechanism(
    "ball_arc_described", title="ball and arc, described", restates="ball_arc",
    parameters=_ball() + (
        Parameter("R", "m", 0.5, doc="radius of the arc"),
        Parameter("J_arc", "kg m^2", 0.05, doc="inertia of the arc about its rotation point"),
        Parameter("m_a", "kg", 0.6, doc="mass of the arc"),
        Parameter("l_arc", "m", 0.01, minimum=None,
                  doc="rotation point to the arc's centre of mass (up +)"), G),
    bodies=(_track("arc", "J_arc", "m_a", "l_arc"),
            Link("ball", length=0, mass="m", com=0, inertia="J_B")),
    joints=(Hinge("theta", parent="world", child="arc"),
            Roll("phi", parent="arc", child="ball", radius="R_o", surface="H", track="R",
                 range=(-math.pi / 2, math.pi / 2))),
    actuators=(Actuator("tau_BA", joint="theta"),))


# ---- chapter 4: carts and the rotary pendulum ------------------------------
def _cart_pole(name: str, title: str, actuators: tuple, restates: str) -> Mechanism:
    return Mechanism(
        name, title=title, restates=restates,
        parameters=(Parameter("m_c", "kg", 0.44, doc="mass of the cart"),
                    Parameter("m_p", "kg", 0.14, doc="mass of the pendulum bob"),
                    Parameter("l", "m", 0.215, doc="length of the pendulum"), G),
        bodies=(PointMass("cart", mass="m_c"),
                Link("pole", length="l", mass="m_p", com="l")),
        joints=(Slide("x", parent="world", child="cart", direction="right"),
                Hinge("theta", parent="cart", child="pole", zero="up", sense="cw")),
        actuators=actuators)


CART_POLE = _cart_pole("cart_pole_described", "inverted pendulum cart, described",
                       (Actuator("tau_IPC", joint="x"),), "cart_pole")
CART_POLE_FA = _cart_pole("cart_pole_fa_described",
                          "fully actuated inverted pendulum cart, described",
                          (Actuator("F", joint="x"), Actuator("tau_theta", joint="theta")),
                          "cart_pole_fa")

ROTARY_PENDULUM = Mechanism(
    "rotary_pendulum_described", title="rotary pendulum, described", restates="rotary_pendulum",
    parameters=(Parameter("m_a", "kg", 0.44, doc="mass of the arm, a point mass at its tip"),
                Parameter("m_p", "kg", 0.14, doc="mass of the pendulum bob"),
                Parameter("R", "m", 1.0, doc="radius of the arm"),
                Parameter("l", "m", 0.215, doc="length of the pendulum"), G),
    bodies=(Link("arm", length="R", mass="m_a", com="R"),
            Link("pole", length="l", mass="m_p", com="l")),
    joints=(Turntable("phi", parent="world", child="arm"),
            Hinge("theta", parent="arm", child="pole", zero="up", sense="cw")),
    actuators=(Actuator("tau_RP", joint="phi"),))


# ---- chapters 5 and 6: the arms --------------------------------------------
def _arm_parameters(m1, L1, Lc1, I1, m2, L2, *second):
    return (Parameter("m1", "kg", m1, doc="mass of link 1"),
            Parameter("L1", "m", L1, doc="length of link 1"),
            Parameter("Lc1", "m", Lc1, minimum=0, inclusive=True,
                      doc="shoulder to the centre of mass of link 1"),
            Parameter("I1", "kg m^2", I1, minimum=0, inclusive=True,
                      doc="centroidal inertia of link 1"),
            Parameter("m2", "kg", m2, doc="mass of link 2"),
            Parameter("L2", "m", L2, doc="length of link 2"), *second, G)


def _two_links(name: str, title: str, actuated: tuple, restates: str = "") -> Mechanism:
    """The pendubot's arm (Appendix E), driven at the joints ``actuated``."""
    return Mechanism(
        name, title=title, restates=restates,
        parameters=_arm_parameters(
            2.0, 2.0, 1.0, 0.667, 1.0, 0.5,
            Parameter("Lc2", "m", 0.5, doc="elbow to the centre of mass of link 2"),
            Parameter("I2", "kg m^2", 0.0, minimum=0, inclusive=True,
                      doc="centroidal inertia of link 2")),
        bodies=(Link("link1", length="L1", mass="m1", com="Lc1", inertia="I1"),
                Link("link2", length="L2", mass="m2", com="Lc2", inertia="I2")),
        joints=(Hinge("q1", parent="world", child="link1", zero="down"),
                Hinge("q2", parent="link1", child="link2")),
        actuators=tuple(Actuator("u", joint=q) for q in actuated))


PENDUBOT = _two_links("pendubot_described", "pendubot, described", ("q1",), "pendubot")

TWO_LINK = Mechanism(
    "two_link_described", title="two-link manipulator, described", restates="two_link",
    parameters=_arm_parameters(10.0, 1.0, 0.5, 10.0 / 12.0, 5.0, 1.0),
    bodies=(Link("link1", length="L1", mass="m1", com="Lc1", inertia="I1"),
            Link("link2", length="L2", mass="m2", com="L2")),
    joints=(Hinge("q1", parent="world", child="link1", zero="right"),
            Hinge("q2", parent="link1", child="link2")),
    actuators=(Actuator("u1", joint="q1"), Actuator("u2", joint="q2")))


# ---- beyond the thesis -----------------------------------------------------
#: The acrobot: the pendubot's arm, parameters and defaults, with the elbow torque u
#: (on the relative q2, so B = [0, 1]^T) as its only input.
ACROBOT = _two_links("acrobot_described", "acrobot, described", ("q2",))


def _pole_links(first: str, m1: str, l1: str, m2: str, l2: str, **first_joint) -> tuple:
    """Two massless rods with bobs m1 at l1 and m2 at l2: theta1 from upright, clockwise
    (toward +X, as the cart-pole's theta), theta2 relative to it, clockwise."""
    bodies = (Link("pole1", length=l1, mass=m1, com=l1), Link("pole2", length=l2, mass=m2, com=l2))
    joints = (Hinge("theta1", parent=first, child="pole1", zero="up", sense="cw", **first_joint),
              Hinge("theta2", parent="pole1", child="pole2", sense="cw"))
    return bodies, joints


def _double_pole_parameters(first: tuple) -> tuple:
    """The cart-pole's bob and rod (Appendix C) for both links, after ``first``."""
    return first + (Parameter("m1", "kg", 0.14, doc="mass of the first bob"),
                    Parameter("l1", "m", 0.215, doc="length of the first rod"),
                    Parameter("m2", "kg", 0.14, doc="mass of the second bob"),
                    Parameter("l2", "m", 0.215, doc="length of the second rod"), G)


_CART_POLES = _pole_links("cart", "m1", "l1", "m2", "l2")
#: A double inverted pendulum on a cart (no thesis counterpart): the cart m_c on the
#: slide x and two point-mass links, theta1 from upright and theta2 relative, both
#: clockwise as the cart-pole's theta; the cart force F. Defaults: the cart-pole's cart,
#: and its bob and rod for each link (Appendix C). The limit of ``THREE_LINK`` (L1 ->
#: infinity) and of ``ROTARY_DOUBLE_PENDULUM`` (R -> infinity).
CART_DOUBLE_POLE = Mechanism(
    "cart_double_pole_described", title="double inverted pendulum cart, described",
    parameters=_double_pole_parameters((Parameter("m_c", "kg", 0.44, doc="mass of the cart"),)),
    bodies=(PointMass("cart", mass="m_c"),) + _CART_POLES[0],
    joints=(Slide("x", parent="world", child="cart", direction="right"),) + _CART_POLES[1],
    actuators=(Actuator("F", joint="x"),))

_ARM_POLES = _pole_links("arm", "m1", "l1", "m2", "l2")
#: A rotary double pendulum (a Furuta pendulum with two links; no thesis counterpart):
#: the rotary pendulum's arm R with its tip mass m_a on a turntable phi, and in the
#: tip's plane two point-mass links, theta1 from upright toward increasing phi (the
#: rotary pendulum's theta) and theta2 relative; the arm torque tau. Defaults: the
#: rotary pendulum's arm (Appendix D.5, m_a the cart-pole's cart) and the cart-pole's
#: bob and rod for each link.
ROTARY_DOUBLE_PENDULUM = Mechanism(
    "rotary_double_pendulum_described", title="rotary double pendulum, described",
    parameters=_double_pole_parameters((
        Parameter("m_a", "kg", 0.44, doc="mass of the arm, a point mass at its tip"),
        Parameter("R", "m", 1.0, doc="radius of the arm"))),
    bodies=(Link("arm", length="R", mass="m_a", com="R"),) + _ARM_POLES[0],
    joints=(Turntable("phi", parent="world", child="arm"),) + _ARM_POLES[1],
    actuators=(Actuator("tau", joint="phi"),))

#: A three-link arm driven at the shoulder (no thesis counterpart): q1 counterclockwise
#: from down (the pendubot's), q2 and q3 relative, counterclockwise; link 1 general
#: (m1, L1, Lc1, I1), links 2 and 3 massless rods with tip masses (m2 at L2, m3 at L3);
#: the shoulder torque u. Defaults: the pendubot's (Appendix E), its second link repeated
#: as the third. As L1 grows, as the pendubot's (section 5.1.4), it tends to a double
#: inverted pendulum on a cart (``CART_DOUBLE_POLE``, theta_i = -q_(i+1)).
THREE_LINK = Mechanism(
    "three_link_described", title="three-link arm driven at the shoulder, described",
    parameters=_arm_parameters(2.0, 2.0, 1.0, 0.667, 1.0, 0.5,
                               Parameter("m3", "kg", 1.0, doc="mass of link 3"),
                               Parameter("L3", "m", 0.5, doc="length of link 3")),
    bodies=(Link("link1", length="L1", mass="m1", com="Lc1", inertia="I1"),
            Link("link2", length="L2", mass="m2", com="L2"),
            Link("link3", length="L3", mass="m3", com="L3")),
    joints=(Hinge("q1", parent="world", child="link1", zero="down"),
            Hinge("q2", parent="link1", child="link2"),
            Hinge("q3", parent="link2", child="link3")),
    actuators=(Actuator("u", joint="q1"),))

def cart_chain(n: int) -> Mechanism:
    """A cart carrying a chain of ``n`` links (no thesis counterpart; ``morphval bench``'s
    ``derive`` entry times its derivation): the cart m_c on the slide x pushed by F, link 1
    hinged on it at q1 from upright, link i on link i-1's tip at q_i relative to it, all
    counterclockwise; link i a rigid rod of mass m_i, length L_i, its centre at L_i/2 and
    its centroidal inertia I_i."""
    params = [Parameter("m_c", "kg", 1.0, doc="mass of the cart"), G]
    bodies, joints, parent = [PointMass("cart", mass="m_c")], [Slide("x", "world", "cart")], "cart"
    for i in range(1, n + 1):
        params += [Parameter(f"m{i}", "kg", 0.5, doc=f"mass of link {i}"),
                   Parameter(f"L{i}", "m", 0.5, doc=f"length of link {i}"),
                   Parameter(f"I{i}", "kg m^2", 0.01, doc=f"centroidal inertia of link {i}")]
        bodies.append(Link(f"link{i}", length=f"L{i}", mass=f"m{i}", com=f"L{i}/2",
                           inertia=f"I{i}"))
        joints.append(Hinge(f"q{i}", parent, f"link{i}", zero="up" if i == 1 else 0.0))
        parent = f"link{i}"
    return Mechanism(f"cart_chain_{n}", title=f"a cart carrying {n} links",
                     parameters=tuple(params), bodies=tuple(bodies), joints=tuple(joints),
                     actuators=(Actuator("F", joint="x"),))




# ---- in three dimensions (issue 18) -----------------------------------------
#: the vertical, the axis a slewing jib or a rotary arm turns about (in the world's frame)
VERTICAL = (0, 0, 1)
#: a body's own x (along it: for a hinge on a jib or an arm, the radial axis) and y (the
#: horizontal normal to it: the tangent of the jib's travel at its tip)
ALONG, ACROSS = (1, 0, 0), (0, 1, 0)


def _two_angles(parent: str, child: str, zero: str, **joint) -> tuple:
    """A load or pendulum on two hinges at ``parent``'s origin or tip: theta about the
    parent's x (for a jib or an arm, the radial axis: a swing along the tangent), then
    psi about its y as theta turned it (a swing out along the radius): a spherical
    pendulum in two angles, singular only at psi = +-pi/2 (gimbal lock, outside the
    ranges)."""
    return (Hinge("theta", parent, child, zero=zero, axis=ALONG, range=(-1.2, 1.2), **joint),
            Hinge("psi", parent, child, axis=ACROSS, range=(-1.2, 1.2), **joint))


def _crane_parameters(first: tuple) -> tuple:
    return first + (Parameter("m_t", "kg", 0.22, doc="mass of the trolley"),
                    Parameter("m_p", "kg", 0.14, doc="mass of the load"),
                    Parameter("l", "m", 0.215, doc="length of the cable"), G)


_TROLLEY_AND_LOAD = (PointMass("trolley", mass="m_t"),
                     Link("load", length="l", mass="m_p", com="l"))

#: A tower crane (no thesis counterpart): the jib slews about the vertical at phi (its
#: mass m_j at radius R, where the trolley's track is centred), the trolley m_t runs r
#: along it, and the load m_p hangs from it on a cable l as a spherical pendulum, theta
#: about the jib's radial axis (a sway along the jib's travel) and psi as turned (a sway
#: along the jib); the slewing torque tau and the trolley's force F. Defaults: the
#: rotary pendulum's arm and bob (Appendix D.5), a trolley of half the arm's mass.
TOWER_CRANE = Mechanism(
    "tower_crane_described", title="tower crane, described",
    parameters=_crane_parameters((Parameter("m_j", "kg", 0.44, doc="mass of the jib, at R"),
                                  Parameter("R", "m", 1.0, doc="radius of the trolley's track"))),
    bodies=(Link("jib", length="R", mass="m_j", com="R"),) + _TROLLEY_AND_LOAD,
    joints=(Hinge("phi", "world", "jib", axis=VERTICAL),
            Slide("r", "jib", "trolley", axis=ALONG, range=(-0.5, 0.5)))
    + _two_angles("trolley", "load", "down"),
    actuators=(Actuator("tau", joint="phi"), Actuator("F", joint="r")))

#: A bridge crane (no thesis counterpart): the bridge m_c runs x along the world's y,
#: the trolley m_t runs r along the world's x on it, the load hangs from the trolley as
#: ``TOWER_CRANE``'s; the bridge's force u and the trolley's F. The limit of the tower
#: crane as R grows (the jib's mass its bridge).
BRIDGE_CRANE = Mechanism(
    "bridge_crane_described", title="bridge crane, described",
    parameters=_crane_parameters((Parameter("m_c", "kg", 0.44, doc="mass of the bridge"),)),
    bodies=(PointMass("cart", mass="m_c"),) + _TROLLEY_AND_LOAD,
    joints=(Slide("x", "world", "cart", axis=ACROSS),
            Slide("r", "cart", "trolley", axis=ALONG, range=(-0.5, 0.5)))
    + _two_angles("trolley", "load", "down"),
    actuators=(Actuator("tau", joint="x"), Actuator("F", joint="r")))


def _spherical(first: tuple, bodies: tuple, joints: tuple, actuator: str, name: str,
               title: str, parent: str) -> Mechanism:
    """A two-angle pendulum (a massless rod l with its bob m_p, each hinge damped by d_p)
    hanging from ``parent``'s tip, after ``first`` parameters, ``bodies`` and ``joints``."""
    return Mechanism(
        name, title=title,
        parameters=first + (Parameter("m_p", "kg", 0.14, doc="mass of the pendulum bob"),
                            Parameter("l", "m", 0.215, doc="length of the pendulum"),
                            Parameter("d_p", "N m s", 0.01,
                                      doc="damping of each of the pendulum's hinges"), G),
        bodies=bodies + (Link("pole", length="l", mass="m_p", com="l"),),
        joints=joints + _two_angles(parent, "pole", "down", damping="d_p"),
        actuators=(Actuator("tau", joint=actuator),))


#: A rotary pendulum whose pendulum swings in two axes (no thesis counterpart): the
#: rotary pendulum's arm (R, its mass m_a at the tip) turned by tau about the vertical at
#: phi, and at its tip a spherical pendulum in two angles (``_two_angles``), hanging,
#: each hinge damped. Defaults: the rotary pendulum's (Appendix D.5), a light damping.
ROTARY_SPHERICAL_PENDULUM = _spherical(
    (Parameter("m_a", "kg", 0.44, doc="mass of the arm, a point mass at its tip"),
     Parameter("R", "m", 1.0, doc="radius of the arm")),
    (Link("arm", length="R", mass="m_a", com="R"),), (Hinge("phi", "world", "arm", axis=VERTICAL),),
    "phi", "rotary_spherical_pendulum_described", "rotary spherical pendulum, described", "arm")

#: A cart carrying a spherical pendulum (no thesis counterpart): the cart m_c on a slide x
#: along the world's y pushed by tau, the pendulum of ``ROTARY_SPHERICAL_PENDULUM`` on
#: it; its limit as R grows.
CART_SPHERICAL_PENDULUM = _spherical(
    (Parameter("m_c", "kg", 0.44, doc="mass of the cart"),), (PointMass("cart", mass="m_c"),),
    (Slide("x", "world", "cart", axis=ACROSS),), "x", "cart_spherical_pendulum_described",
    "cart with a spherical pendulum, described", "cart")


def _moments(s1: str, s2: str, s3: str) -> tuple:
    """A body's centroidal principal moments about its x, y, z from its mass's second
    moments s_i = sum m x_i^2 along them: (s2 + s3, s1 + s3, s1 + s2), so that any
    nonnegative s_i give moments a rigid body can have (A + B >= C: MuJoCo's check)."""
    return (f"{s2} + {s3}", f"{s1} + {s3}", f"{s1} + {s2}")


def _furuta_pole(parent: str) -> tuple:
    return (Link("pole", length="l", mass="m_p", com="l",
                 inertia=_moments("S_p1", "S_p2", "S_p3")),), \
        (Hinge("theta", parent, "pole", zero="up", sense="cw", axis=ALONG),)


def _furuta_parameters(first: tuple) -> tuple:
    return first + (
        Parameter("m_p", "kg", 0.14, doc="mass of the pendulum"),
        Parameter("l", "m", 0.215, doc="hinge to the pendulum's mass centre"),
        Parameter("S_p1", "kg m^2", 1.0e-3, doc="pendulum's second moment along its length"),
        Parameter("S_p2", "kg m^2", 2.0e-5, doc="pendulum's second moment along the "
                                                "horizontal across its swing"),
        Parameter("S_p3", "kg m^2", 1.0e-5, doc="pendulum's second moment along its swing"), G)


#: The thesis's rotary pendulum (section 4.2) with full inertia tensors (a real Furuta
#: pendulum, no thesis counterpart): the arm's mass m_a at radius R with its centroidal
#: tensor, principal along the arm, from its mass's second moments (``_moments``: S_a1
#: along its length, S_a2 along each axis across it), the pendulum's mass m_p at l from
#: its hinge with its tensor principal along its own axes (S_p1 along its length, S_p2
#: along the horizontal across its swing, the hinge's axis, S_p3 along the swing);
#: theta from upright toward increasing phi, as the thesis's. Defaults: the thesis's
#: masses and lengths (Appendix D.5), a slender arm and pendulum.
FURUTA = Mechanism(
    "furuta_described", title="rotary pendulum with full inertia tensors, described",
    parameters=_furuta_parameters((
        Parameter("m_a", "kg", 0.44, doc="mass of the arm, at R"),
        Parameter("R", "m", 1.0, doc="radius of the arm"),
        Parameter("S_a1", "kg m^2", 4.0e-3, doc="arm's second moment along its length"),
        Parameter("S_a2", "kg m^2", 5.0e-5, doc="arm's second moment along each axis "
                                                "across it"))),
    bodies=(Link("arm", length="R", mass="m_a", com="R",
                 inertia=_moments("S_a1", "S_a2", "S_a2")),) + _furuta_pole("arm")[0],
    joints=(Hinge("phi", "world", "arm", axis=VERTICAL),) + _furuta_pole("arm")[1],
    actuators=(Actuator("tau", joint="phi"),))

#: A cart-pole whose pole is ``FURUTA``'s rigid pendulum, full tensor and all (no thesis
#: counterpart): the cart m_c on a slide x along the world's y, the pendulum hinged on it;
#: the limit of the Furuta pendulum as R grows.
CART_FURUTA_POLE = Mechanism(
    "cart_furuta_pole_described", title="cart-pole with a rigid pendulum, described",
    parameters=_furuta_parameters((Parameter("m_c", "kg", 0.44, doc="mass of the cart"),)),
    bodies=(PointMass("cart", mass="m_c"),) + _furuta_pole("cart")[0],
    joints=(Slide("x", "world", "cart", axis=ACROSS),) + _furuta_pole("cart")[1],
    actuators=(Actuator("tau", joint="x"),))


#: every description of this module, by name (a thesis system's declares the system it
#: ``restates``)
EXAMPLES = {m.name: m for m in list(globals().values()) if isinstance(m, Mechanism)}
