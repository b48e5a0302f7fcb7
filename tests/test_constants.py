"""A bare SI number in a description becomes a named parameter with its unit
(``mechanism.constants``), so the dimensional analysis sees it and every form of the
system holds against MuJoCo, as a description that names the value itself."""
import numpy as np
import pytest
import sympy as sp

from morphval.checks.crosscheck import (MUJOCO_TOLERANCE, RESCALE_TOLERANCE,
                                        mass_and_bias_errors, rescale_error)
from morphval.errors import InputError
from morphval.mechanism import (Actuator, Hinge, Link, Mechanism, Parameter, PointMass, Roll,
                                Slide, as_system, summary)
from morphval.sim.plant import MujocoPlant

BASE = (Parameter("m1", "kg", 1.0), Parameter("L1", "m", 1.0), Parameter("g", "m/s^2", 9.81))


def _pendulum(**numbers) -> Mechanism:
    """A hinged link carrying a point mass on a slide; ``numbers`` fill its values."""
    n = {"armature": 0.0, "damping": 0.0, "com": "L1", "at": None, "mass": "m1", **numbers}
    return Mechanism("pend", parameters=BASE,
                     bodies=(Link("link1", length="L1", mass="m1", com=n["com"]),
                             PointMass("bob", mass=n["mass"])),
                     joints=(Hinge("q1", "world", "link1", zero="down", armature=n["armature"],
                                   damping=n["damping"]),
                             Slide("x", "link1", "bob", at=n["at"])),
                     actuators=(Actuator("u", joint="q1"),))


NUMBERS = dict(armature=0.01, damping=0.2, com=("L1", -0.1), at=0.3, mass=0.5)
#: the names and units the reader's scheme gives them (``from_mjcf``: d_<joint>, a_<joint>,
#: l_<joint>, Hc_<body>, m_<body>), and the sign a negative number keeps
NAMED = {"a_q1": ("kg m^2", 0.01), "d_q1": ("N m s", 0.2), "Hc_link1": ("m", 0.1),
         "l_x": ("m", 0.3), "m_bob": ("kg", 0.5)}


def test_each_number_becomes_a_parameter_with_its_unit():
    mech = _pendulum(**NUMBERS)
    added = {p.name: (p.unit, p.default) for p in mech.parameters if p not in BASE}
    assert added == NAMED
    assert mech.parameters[-len(BASE):] == BASE  # the user's own last: their L1, m1 repeat
    hinge, slide = mech.joints
    assert (hinge.armature, hinge.damping, slide.at) == ("a_q1", "d_q1", "l_x")
    assert mech.body("link1").com == ("L1", "-Hc_link1") and mech.body("bob").mass == "m_bob"


def test_the_numbers_give_the_equations_of_the_named_twin():
    """The same mechanism with the values written as parameters by hand: same M, C q', G."""
    twin = Mechanism("pend", parameters=BASE + tuple(Parameter(n, u, v) for n, (u, v)
                                                      in NAMED.items()),
                     bodies=(Link("link1", length="L1", mass="m1", com=("L1", "-Hc_link1")),
                             PointMass("bob", mass="m_bob")),
                     joints=(Hinge("q1", "world", "link1", zero="down", armature="a_q1",
                                   damping="d_q1"),
                             Slide("x", "link1", "bob", at="l_x")),
                     actuators=(Actuator("u", joint="q1"),))
    mine, theirs = (as_system(m).lagrangian(as_system(m).Params.symbols()) for m in
                    (_pendulum(**NUMBERS), twin))
    assert sp.simplify(mine.T - theirs.T) == 0 and sp.simplify(mine.V - theirs.V) == 0
    assert sp.simplify(mine.damping - theirs.damping) == sp.zeros(2, 2)


def test_a_described_system_with_numbers_passes_the_crosscheck(rng):
    """Today refused ("kinetic energy T: is not dimensionless ... L1, m1 remain"): the
    dimensionless form exists, its groups name the constants, and MuJoCo agrees with
    the full form and the dimensionless one rescaled, to the cross-check's bars."""
    cls = as_system(_pendulum(**NUMBERS))
    doc = summary.document(cls)
    ratios = {g["name"]: g["expression"] for g in doc["pi_groups"]}
    assert ratios["pi_a_q1"] == "a_q1/(L1**2*m1)" and "pi_d_q1" in ratios, ratios
    system = cls()
    plant, eom = MujocoPlant(system), system.equations("full")
    for _ in range(20):
        q, qd = system.random_state(rng)
        assert max(mass_and_bias_errors(system, plant, q, qd, eom)) <= MUJOCO_TOLERANCE
    q, qd, u = system.random_states(rng, 20, 1)
    assert rescale_error(system, q, qd, u) <= RESCALE_TOLERANCE


def test_zeros_angles_and_a_root_joints_place_stay_numbers():
    """Zero is structure (no damping), an angle's unit is dimensionless, and a root
    joint's ``at`` enters no equation (V shifts by a constant), as in the MJCF reader."""
    mech = Mechanism("pend", parameters=BASE, bodies=(Link("link1", length="L1", mass="m1",
                                                           com="L1"),),
                     joints=(Hinge("q1", "world", "link1", zero=0.3, at=(0.2, 1.5)),))
    assert mech.parameters == BASE
    assert (mech.joints[0].zero, mech.joints[0].at, mech.joints[0].damping) == (0.3, (0.2, 1.5), 0.0)


def test_a_ball_s_numbers_and_gravity_are_named():
    mech = Mechanism("ball", parameters=(Parameter("m", "kg", 0.1),),
                     bodies=(Link("ball", length=0, mass="m", com=0, inertia=4e-6),),
                     joints=(Roll("r", "world", "ball", radius=0.02, surface=0.01, track=0.5),),
                     gravity=9.81)
    units = {p.name: p.unit for p in mech.parameters}
    assert units == {"m": "kg", "I_ball": "kg m^2", "radius_r": "m", "surface_r": "m",
                     "track_r": "m", "g": "m/s^2"}
    assert mech.gravity == "g" and mech.joints[0].track == "track_r"


def test_a_name_already_taken_is_refused():
    with pytest.raises(InputError, match=r"parameter 'a_q1'.*would be named 'a_q1', which a "
                                         r"parameter already has") as info:
        Mechanism("pend", parameters=BASE + (Parameter("a_q1", "kg m^2", 1.0),),
                  bodies=(Link("link1", length="L1", mass="m1", com="L1"),),
                  joints=(Hinge("q1", "world", "link1", armature=0.01),))
    assert "\n" not in str(info.value)


def test_point_masses_on_slides_only_are_told_they_need_a_length():
    """Today: "repeating variable: must be one of m1, m2, g, got ''"."""
    mech = Mechanism("slides", parameters=(Parameter("m1", "kg", 1.0), Parameter("m2", "kg", 1.0),
                                           Parameter("g", "m/s^2", 9.81)),
                     bodies=(PointMass("a", mass="m1"), PointMass("b", mass="m2")),
                     joints=(Slide("x", "world", "a"), Slide("y", "a", "b", direction="up")),
                     actuators=(Actuator("u", joint="x"),))
    cls = as_system(mech)
    with pytest.raises(InputError, match=r"repeating: the mechanism has no length parameter "
                                         r"\(m\) among m1, m2, g.*add a length Parameter"):
        cls().equations("dimensionless")
    assert np.isfinite(cls().equations("full").mass_matrix(np.zeros(2))).all()
