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
    (measured: 0.88 and 0.58 of the sway, 42 degrees)."""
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


# ---- the three spatial morphs -------------------------------------------------
from morphval import systems as S  # noqa: E402
from morphval.mechanism import examples  # noqa: E402
from morphval.mechanism.system import CART_MASS, _limit  # noqa: E402

#: the cart each lever leaves, by hand: the jib's and the arm's mass sits at R and rides
#: along the tangent whole; the trolley and the load ride on it
SPATIAL = {"tower_crane": "m_j", "rotary_spherical_pendulum": "m_a", "furuta": "m_a"}


def _target_is_generated(name):
    """``limit.target_mechanism`` of the limit derives the M, C q' + G, B of the stated
    target with its cart mass the limit's."""
    cls = S.lookup(name)
    lim = _limit(cls, "fixed")
    assert lim.morphs and lim.order == cls().growth_family("fixed").expected_order
    assert [sp.sstr(c.mass) for c in lim.cart_masses] == [SPATIAL[name]]
    generated = derive(limit.target_mechanism(cls.mechanism, lim))
    stated = derive(cls.target.mechanism)
    symbols = {str(s): s for s in generated.T.free_symbols | generated.V.free_symbols}
    swap = {s: symbols.get(str(s), s) for s in stated.T.free_symbols | stated.V.free_symbols}
    swap.update(dict(zip(stated.q, generated.q)) | dict(zip(stated.qd, generated.qd)))
    swap[next(s for s in swap if str(s) == CART_MASS)] = symbols[SPATIAL[name]]
    for part in ("mass_matrix", "bias", "B"):
        assert dv.is_zero(getattr(stated, part).xreplace(swap) - getattr(generated, part)), part
    return lim


def test_tower_crane_becomes_a_bridge_crane_with_order_1():
    """The slewing path straightens: the generated target is the stated bridge crane (a
    slide along the jib's tangent, +y at phi* = 0, carrying the jib's mass, the trolley's
    track across it along x, the load on its two hinges); the order is 1, not the rotary
    pendulum's 2, from the trolley's (R + r)^2 = R^2 (1 + r/R)^2."""
    lim = _target_is_generated("tower_crane")
    assert lim.order == 1 and lim.star == {"phi": 0}
    target = limit.target_mechanism(S.lookup("tower_crane").mechanism, lim)
    assert [(j.coordinate, j.parent) for j in target.joints] == [
        ("x", "world"), ("r", "cart"), ("theta", "trolley"), ("psi", "trolley")]
    assert target.joints[0].axis == (0, 1, 0)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rotary_spherical_pendulum", "furuta"])
def test_spatial_pendulums_become_their_stated_carts(name):
    _target_is_generated(name)


def _furuta_with(inertia):
    """``examples.FURUTA`` with the pendulum's inertia ``inertia`` (six components)."""
    import dataclasses

    mech = examples.FURUTA
    extra = (Parameter("J_pxz", "kg m^2", 1.0e-4, doc="product of inertia"),)
    bodies = tuple(dataclasses.replace(b, inertia=inertia) if b.name == "pole" else b
                   for b in mech.bodies)
    return dataclasses.replace(mech, name="furuta_product", parameters=mech.parameters + extra,
                               bodies=bodies)


@pytest.mark.slow
def test_a_product_of_inertia_of_the_pendulums_length_and_hinge_drops_the_order_to_1():
    """The Furuta pendulum's order 2 rests on its pendulum being principal about the hinge
    (symmetric about its swing plane): a product J_pxz of its length (x) and its hinge's
    axis (z in its own frame) couples phi' theta' in T as J_pxz cos(theta), which in rho
    is of order epsilon; the limit is the same cart-pole."""
    mech = _furuta_with(("S_p2 + S_p3", "S_p1 + S_p3", "S_p1 + S_p2", 0, "J_pxz", 0))
    lim = limit.morph_mechanism(mech, limit.Family.hold("R"), ("l", "m_p", "g"))
    assert lim.morphs and lim.order == 1
    principal = _limit(S.lookup("furuta"), "fixed")
    assert dv.is_zero(lim.mass_matrix - principal.mass_matrix)


@pytest.mark.slow
def test_the_upright_rotary_spherical_pendulum_has_no_lqr():
    """Why it hangs: upright, the one arm torque reaches (phi, theta) but not the radial fall
    psi at first order, so the linearization's controllability rank is 4 of 6 with psi's
    unstable pair outside it (hanging, d_p damps that pair: stabilizable)."""
    import dataclasses

    from controllers.lqr import _rank, linearize

    mech = examples.ROTARY_SPHERICAL_PENDULUM
    joints = tuple(dataclasses.replace(j, zero="up") if j.coordinate == "theta" else j
                   for j in mech.joints)
    upright = described(dataclasses.replace(mech, name="upright", joints=joints),
                        reference_length="l", reference_mass="m_p", module=__name__)
    for system, stabilizable in ((upright(), False), (S.get("rotary_spherical_pendulum"), True)):
        A, B = linearize(system, "full")
        assert _rank(A, B) == 4
        assert _stabilizable(A, B) is stabilizable


def _stabilizable(A, B) -> bool:
    """The Popov-Belevitch-Hautus test: rank [A - lambda I, B] = n at every eigenvalue
    lambda of A with Re lambda >= 0 (to 1e-9)."""
    n = len(A)
    return all(np.linalg.matrix_rank(np.hstack([A - lam * np.eye(n), B])) == n
               for lam in np.linalg.eigvals(A) if lam.real >= -1e-9)


def test_spatial_systems_are_framed_in_three_dimensions():
    """The cranes and the pendulums on a slewing arm get the oblique camera and, under the
    vertical hinge, the view that turns with the arm; no geom is shifted toward a camera
    that no longer looks along the plane's normal."""
    for name in ("tower_crane", "rotary_spherical_pendulum", "furuta"):
        framing = S.lookup(name).framing
        assert framing.spatial and framing.rotary and framing.front == (), name
    assert S.lookup("bridge_crane").framing.spatial and not S.lookup("bridge_crane").framing.rotary
    assert not S.lookup("rotary_double_pendulum").framing.spatial


def test_a_damped_unforced_run_is_not_called_inaccurate():
    """The energy monitor of an unforced run: with joint dampers the energy may only fall
    (they take q'^T D q' >= 0), so only a gain is drift. Before, the damped spherical
    pendulum's run was invalid within 0.2 t/gamma (drift 0.00101 > 1e-3), in both
    engines, for losing what its dampers took."""
    from morphval.sim.simulate import simulate

    for engine in ("analytic", "mujoco"):
        run = simulate(S.get("cart_spherical_pendulum"), form="dimensionless", engine=engine,
                       q0=[1.0, 0.1, 0.1], duration=2.0)
        assert run.status == "ok", (engine, run.cause)


# ---- a spatial MJCF file read and grown ----------------------------------------------
MODELS = __import__("os").path.join(__import__("os").path.dirname(__file__), "..", "models")


def test_a_spatial_file_reads_into_a_description_with_the_files_mass_matrix(rng):
    """The tower crane's MJCF (its hinges about three axes, the load's body on two
    hinges) is refused by the planar reader and read in 3-D: the model rebuilt from that
    description has the file's mass matrix at random states (to 1e-12 relative: the
    point masses' 1e-13 inertia floor, read as 0, is rebuilt)."""
    import os

    import mujoco

    from morphval.errors import InputError
    from morphval.mechanism import from_mjcf, mjcf
    from morphval.systems import mjcf_util as mu

    path = os.path.join(MODELS, "tower_crane.xml")
    with pytest.raises(InputError):
        from_mjcf.read(path)
    mech = from_mjcf.describe(path)
    assert mech.spatial and mech.coordinates == ("phi", "r", "theta", "psi")
    assert [j.parent for j in mech.joints] == ["world", "jib", "trolley", "trolley"]
    file = mujoco.MjModel.from_xml_path(path)
    rebuilt = mu.compile_model(mjcf.build(mech, {p.name: p.default for p in mech.parameters}))
    for _ in range(10):
        q = rng.uniform(-1, 1, 4)
        M = []
        for model in (file, rebuilt):
            data = mujoco.MjData(model)
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            full = np.zeros((model.nv, model.nv))
            mujoco.mj_fullM(model, data, full)
            M.append(full)
        assert np.max(np.abs(M[0] - M[1])) <= 1e-12 * np.max(np.abs(M[0]))


@pytest.mark.slow
def test_derive_grows_a_body_offset_of_a_spatial_file(capsys):
    """``derive --mjcf tower_crane.xml --grow L_trolley``: the trolley's offset on the jib
    grows, the jib's hinge about the vertical is the lever, and the proposed target is
    the bridge crane (a slide along +y carrying the trolley's slide and the load), order
    1; the jib's mass centre, held where it is, leaves no cart."""
    import json
    import os

    from morphval.cli import main

    code = main(["derive", "--mjcf", os.path.join(MODELS, "tower_crane.xml"),
                 "--grow", "L_trolley", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["morphs"] and doc["order"] == 1
    assert [c["mass"] for c in doc["cart_masses"]] == ["0"]
    joints = doc["target"]["description"]["joints"]
    assert [(j["type"], j["parent"]) for j in joints] == [
        ("Slide", "world"), ("Slide", "cart"), ("Hinge", "trolley"), ("Hinge", "trolley")]
    assert joints[0]["axis"] == [0, 1, 0]


def test_a_spatial_file_off_the_descriptions_reach_is_one_line(tmp_path, capsys):
    """A body offset out of its parent's x-z plane has no spatial description: exit 2,
    one line naming the body and both readers' reasons."""
    from morphval.cli import main

    path = tmp_path / "off.xml"
    path.write_text('<mujoco><worldbody><body name="a"><joint name="q1" axis="0 0 1"/>'
                    '<geom size="0.1" mass="1"/><body name="b" pos="1 0.5 0">'
                    '<joint name="q2" axis="1 0 0"/><geom size="0.1" mass="1"/></body></body>'
                    '</worldbody></mujoco>')
    assert main(["derive", "--mjcf", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "read in 3-D: body 'b'" in err and "x-z plane" in err
