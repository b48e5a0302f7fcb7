"""Morphs in three dimensions (issue 18, section 4): the grown lever any link length or
body offset, the spatial camera, and the spatial morphs.

The conftest-driven tests hold every registered system to what a thesis system is
held to; here: what each limit is, physically, and the pieces that make it found.
"""
import numpy as np
import pytest
import sympy as sp

from morphval.checks import derivation as dv
from morphval.mechanism import limit
from morphval.mechanism.derive import derive
from morphval.mechanism.description import (Actuator, Hinge, Link, Mechanism, Parameter,
                                            PointMass, Slide)
from morphval.mechanism.examples import G
from morphval.mechanism.system import described, growth


def _elbow_out():
    """A pendubot whose elbow sits D out along link 1 (link 1 drawn L1 long, its mass m1 at
    the elbow): the lever is a body offset, not a link length."""
    return Mechanism(
        "elbow_out", parameters=(Parameter("m1", "kg", 1.0), Parameter("L1", "m", 0.3),
                                 Parameter("D", "m", 2.0), Parameter("m2", "kg", 0.5),
                                 Parameter("L2", "m", 0.5), G),
        bodies=(Link("link1", length="L1", mass="m1", com="D"),
                Link("link2", length="L2", mass="m2", com="L2")),
        joints=(Hinge("q1", "world", "link1", zero="down"),
                Hinge("q2", "link1", "link2", at="D")),
        actuators=(Actuator("u", joint="q1"),))


def test_a_grown_body_offset_is_a_lever_and_its_target_a_cart_pole():
    """D grows: the shoulder's lever is the elbow's offset, not link 1's length. The limit
    morphs at q1* = pi with order 1 (the pendubot's tip family's), leaves the elbow's mass
    m1 as the cart, and the proposed target is the cart-pole: the same M, C q' + G, B as a
    cart-pole written by hand with m_c = m1 (before, ``target_mechanism`` refused a lever
    that is not a link of length D)."""
    mech = _elbow_out()
    lim = limit.morph_mechanism(mech, limit.Family.hold("D"), ("L2", "m2", "g"))
    assert lim.morphs and lim.order == 1 and lim.star == {"q1": sp.pi}
    assert [sp.sstr(c.mass) for c in lim.cart_masses] == ["m1"]
    generated = derive(limit.target_mechanism(mech, lim))
    by_hand = derive(Mechanism(
        "cart_pole_by_hand", parameters=tuple(p for p in mech.parameters
                                              if p.name in ("m1", "m2", "L2", "g")),
        bodies=(PointMass("cart", mass="m1"), Link("link2", length="L2", mass="m2", com="L2")),
        joints=(Slide("x", "world", "cart"), Hinge("q2", "cart", "link2", zero="up")),
        actuators=(Actuator("u", joint="x"),)))
    for part in ("mass_matrix", "bias", "B"):
        assert dv.is_zero(getattr(by_hand, part) - getattr(generated, part)), part


def test_the_grown_offset_names_its_coordinate_rho():
    """A described system grown by a body offset calls the lever's coordinate rho (its
    dimensionless coordinate and the framing follow the bodies it carries)."""
    cls = described(_elbow_out(), reference_length="L2", reference_mass="m2", module=__name__)
    assert cls.dimensionless_coordinates == ("q1", "q2")
    grown = described(_elbow_out(), reference_length="L2", reference_mass="m2", grow="D",
                      families=(growth("fixed", "D", "D grows", 1),), target=cls, module=__name__)
    assert grown.dimensionless_coordinates == ("rho", "q2")
    assert ("geom", "link2_com") in grown.framing.moving
    assert ("geom", "link1_com") not in grown.framing.moving



@pytest.mark.parametrize("rotary", [False, True])
def test_a_spatial_framing_shows_both_sway_axes(rotary):
    """Face on (the planar view) a sway along the line of sight does not move the load on
    screen; a spatial framing's oblique view moves it by at least half its length for a
    sway along either horizontal axis, in screen directions at least 40 degrees apart
    (measured: 0.70 and 0.87 of the sway, 55 degrees)."""
    import dataclasses

    from morphval import systems as S
    from morphval.output.camera import SystemView, sway_view

    base = S.get("rotary_pendulum" if rotary else "cart_pole")
    for spatial in (False, True):
        framing = dataclasses.replace(base.framing, spatial=spatial, front=())
        system = type("Swung", (type(base),), {"framing": framing})(base.params)
        view = SystemView(system, width=64, height=48)
        view.set_state(np.zeros(len(system.coordinates)))
        P = view.moving_points()[None]
        az, el, _ = view._angles(P)
        heading = np.arctan2(P[0, 0, 1], P[0, 0, 0]) if rotary else 0.0
        axes = [(np.cos(heading), np.sin(heading), 0), (-np.sin(heading), np.cos(heading), 0)]
        shown, apart = sway_view(az[0], el, axes)
        least = min(np.linalg.norm(s) for s in shown)
        if spatial:
            assert least >= 0.5 and apart >= 40.0, (least, apart)
        else:
            assert least < 0.5 or apart < 40.0, (least, apart)
        view.close()
