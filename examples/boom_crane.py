"""A luffing boom crane, described from scratch: a user's own mechanism, outside the package.

A boom (a uniform rod of mass m_b and length L) hinged at its foot turns by the
luffing angle q1 from the horizontal, driven by the luffing torque u; from its
tip a load m_l hangs on a cable of length l (a massless rod), at the angle q2
relative to the boom, so that q2 = 0 is the load straight below the tip when
the boom stands upright (the cable's zero is pi from the boom's axis).

Give this file to any command (``--system-file examples/boom_crane.py``): it
defines the system ``boom_crane`` and its target. As the boom grows with its
mass held (``held_mass``), its tip's arc becomes a straight rail and the crane a
gantry crane: a trolley of mass m_b/3 with the load hanging from it, the torque
over L the force on the trolley; ``morphval derive boom_crane`` finds that limit,
its order (1) and the trolley's mass, and ``morphval study`` measures the order.
A boom whose mass grows with its length (``derive boom_crane --grow L --rule
"m_b=m_b*L/l"``) does not morph: its trolley's mass grows like L, and ``derive``
says which sufficient condition fails.

It also defines ``hanging_crane``: the same boom hanging from a pivot above
(q1 from the downward vertical), its load on the cable at the tip (q2 relative
to the boom, 0 the cable continuing it). Its natural operating point hangs: as
the boom grows, its tip's arc at the bottom becomes the same gantry crane's
rail. ``derive hanging_crane`` finds both equilibria of the grown boom, upright
(q1* = pi: the load would stand on the trolley, an inverted pendulum) and
hanging (q1* = 0), and verifies the stated gantry crane at the hanging one,
about which every command then morphs it.
"""
from morphval.mechanism import (Actuator, Hinge, Link, Mechanism, Parameter, PointMass, Slide,
                                described, growth)

PARAMETERS = (Parameter("m_b", "kg", 50.0, doc="mass of the boom"),
              Parameter("L", "m", 10.0, doc="length of the boom"),
              Parameter("m_l", "kg", 20.0, doc="mass of the load"),
              Parameter("l", "m", 2.0, doc="length of the cable"),
              Parameter("g", "m/s^2", 9.81, doc="acceleration of gravity"))

BOOM_CRANE = Mechanism(
    "boom_crane", title="luffing boom crane", parameters=PARAMETERS,
    bodies=(Link("boom", length="L", mass="m_b", com="L/2", inertia="m_b*L**2/12"),
            Link("cable", length="l", mass="m_l", com="l")),
    joints=(Hinge("q1", parent="world", child="boom", zero="right"),
            Hinge("q2", parent="boom", child="cable", zero="pi")),
    actuators=(Actuator("u", joint="q1"),))

#: the limit: a trolley m_c on a rail with the load hanging from it (a gantry crane)
GANTRY_CRANE = Mechanism(
    "gantry_crane", title="gantry crane (the boom crane's limit)",
    parameters=(Parameter("m_c", "kg", 50.0 / 3, doc="mass of the trolley"),) + PARAMETERS[2:],
    bodies=(PointMass("trolley", mass="m_c"), Link("cable", length="l", mass="m_l", com="l")),
    joints=(Slide("x", parent="world", child="trolley", direction="right"),
            Hinge("q2", parent="trolley", child="cable", zero="down")),
    actuators=(Actuator("u", joint="x"),))

#: the boom hanging from a pivot above it, the load hanging from its tip
HANGING_CRANE = Mechanism(
    "hanging_crane", title="hanging boom crane", parameters=PARAMETERS,
    bodies=BOOM_CRANE.bodies,
    joints=(Hinge("q1", parent="world", child="boom", zero="down"),
            Hinge("q2", parent="boom", child="cable")),
    actuators=(Actuator("u", joint="q1"),))

HELD_MASS = growth("held_mass", "L", "the boom grows, a uniform rod of its mass", 1)
GantryCrane = described(GANTRY_CRANE, reference_length="l", reference_mass="m_l")
BoomCrane = described(BOOM_CRANE, reference_length="l", reference_mass="m_l", grow="L",
                      target=GantryCrane, families=(HELD_MASS,))
HangingCrane = described(HANGING_CRANE, reference_length="l", reference_mass="m_l", grow="L",
                         target=GantryCrane, families=(HELD_MASS,))
