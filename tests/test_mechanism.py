"""Described mechanisms (morphval.mechanism): from a description to MuJoCo and Lagrange.

(a) the generated MuJoCo model agrees with the derived M, C q' + G and B at random
states (``crosscheck.check_system``), and places every mass centre where the
derivation does, for trees that exercise every option of every joint kind (numbers
with a unit are parameters, so that the automatic dimensional analysis sees them);
(b) the derived equations of the described cart-pole, pendubot and two-link arm are
the thesis's (symbolically and numerically); (c) bad descriptions are InputErrors
that name the fault.
"""
import dataclasses

import mujoco
import numpy as np
import pytest
import sympy as sp

from morphval import systems as S
from morphval.checks import derivation
from morphval.checks.crosscheck import (MUJOCO_TOLERANCE, RESCALE_TOLERANCE, check_system,
                                        rescale_error)
from morphval.errors import InputError
from morphval.mechanism import (Actuator, Hinge, Link, Mechanism, Parameter, PointMass, Roll,
                                Slide, Turntable, as_system)
from morphval.mechanism.derive import mass_centres
from morphval.mechanism.examples import CART_POLE, PENDUBOT, TWO_LINK
from morphval.sim.plant import reduction
from morphval.systems import mjcf_util as mu
from morphval.systems.lagrange import coordinates

#: a branched tree exercising what the thesis's systems do not: a tilted slide, an
#: offset attachment, a slide on a turning link, a clockwise hinge at a stated zero,
#: a mass centre behind its joint and off its axis, distributed inertias, damped
#: joints with armature and a geared actuator
TREE = Mechanism(
    "tree_demo",
    parameters=(Parameter("m0", "kg", 1.5), Parameter("a", "m", 0.8), Parameter("b", "m", 0.5),
                Parameter("m1", "kg", 0.7), Parameter("m2", "kg", 0.4),
                Parameter("m3", "kg", 0.3), Parameter("d1", "N m s", 0.3),
                Parameter("d2", "N s/m", 0.5), Parameter("g", "m/s^2", 9.81)),
    bodies=(PointMass("base", "m0"),
            Link("arm", length="a", mass="m1", com="a/3", inertia="m1*a**2/12"),
            Link("tip", length="b", mass="m2", com="b/2", inertia="m2*b^2/12"),
            Link("side", length="b", mass="m3", com=("-b/4", "b/10"), inertia="m3*b**2/20")),
    joints=(Slide("s", "world", "base", direction="pi/6"),
            Hinge("q1", "base", "arm", zero="down", at=("a/4", "b/5"), damping="d1",
                  armature="m1*a**2/40"),
            Slide("r", "arm", "tip", direction="pi/2", at="a/2", damping="d2", armature="m2/4"),
            Hinge("q3", "base", "side", zero="pi/3", sense="cw")),
    actuators=(Actuator("F", "s", gear=2.5), Actuator("tau3", "q3")))

#: a ball with an off-centre mass rolling inside a bowl (a circular track, its zero down,
#: counterclockwise; a damped, geared coordinate with armature) on a tilting link hinged
#: off the origin
BOWL = Mechanism(
    "bowl_demo",
    parameters=(Parameter("m1", "kg", 0.8), Parameter("a", "m", 0.6), Parameter("R", "m", 0.4),
                Parameter("r_b", "m", 0.05), Parameter("m_b", "kg", 0.3),
                Parameter("h", "m", 0.05, minimum=None), Parameter("d", "N m s", 0.05),
                Parameter("g", "m/s^2", 9.81)),
    bodies=(Link("bowl", length="a", mass="m1", com=("a/2", "-h"), inertia="m1*a**2/12"),
            Link("ball", length=0, mass="m_b", com=("r_b/3", "r_b/4"), inertia="m_b*r_b**2/4")),
    joints=(Hinge("tilt", "world", "bowl", zero="-pi/4", at=("a/5", "h")),
            Roll("psi", "bowl", "ball", radius="r_b", surface="-h", track="R", zero="down",
                 sense="ccw", side="inside", range=(-1.2, 1.2), damping="d",
                 armature="m_b*r_b**2/5")),
    actuators=(Actuator("T", "tilt"), Actuator("tau", "psi", gear=1.5)))

#: a turntable (clockwise, at a stated zero, damped, with armature) whose arm has an
#: off-axis mass centre and inertia; in its tip's plane a pendulum hinged off the tip,
#: and a tilted slide carrying a link that carries a beam with a ball rolling under it
CAROUSEL = Mechanism(
    "carousel_demo",
    parameters=(Parameter("m0", "kg", 0.9), Parameter("a", "m", 0.7), Parameter("b", "m", 0.3),
                Parameter("m1", "kg", 0.2), Parameter("m2", "kg", 0.5), Parameter("m3", "kg", 0.4),
                Parameter("m_b", "kg", 0.1), Parameter("r_b", "m", 0.03),
                Parameter("d", "N m s", 0.2), Parameter("c", "N s/m", 0.4),
                Parameter("g", "m/s^2", 9.81)),
    bodies=(Link("arm", length="a", mass="m0", com=("a/2", "b/3"), inertia="m0*a**2/12"),
            Link("bob", length="b/2", mass="m1", com="b/2"),
            Link("carriage", length="b", mass="m2", com=("b/2", "b/10"), inertia="m2*b**2/10"),
            Link("beam", length="b", mass="m3", com="b/2", inertia="m3*b**2/12"),
            Link("ball", length=0, mass="m_b", com=0, inertia="2*m_b*r_b**2/5")),
    joints=(Turntable("phi", "world", "arm", zero="pi/5", sense="cw", damping="d",
                      armature="m0*a**2/20"),
            Hinge("p", "arm", "bob", zero="down", at=("b/4", 0)),
            Slide("s", "arm", "carriage", direction="pi/3", at=("-b/4", "b/5"), damping="c"),
            Hinge("q", "carriage", "beam", zero="up", sense="cw", at=("b/3", "b/4")),
            Roll("x", "beam", "ball", radius="r_b", surface="-b/20", side="inside",
                 range=(0, 0.3))),
    actuators=(Actuator("tau", "phi"), Actuator("f", "s", gear=2.0)))

#: described mechanism -> (thesis system, thesis parameter -> description expression)
THESIS = {"cart_pole_described": ("cart_pole", {}),
          "pendubot_described": ("pendubot", {}),
          "two_link_described": ("two_link", {"Lc2": "L2", "I2": 0})}
MECHANISMS = {m.name: m for m in (CART_POLE, PENDUBOT, TWO_LINK, TREE, BOWL, CAROUSEL)}


@pytest.fixture(scope="module")
def classes():
    return {name: as_system(m) for name, m in MECHANISMS.items()}


# ---- (a) MuJoCo against the derivation ------------------------------------
@pytest.mark.parametrize("name", list(MECHANISMS))
def test_mujoco_agrees_with_derivation(registered, name):
    result = check_system(name, states=50, n_random=3, seed=1)
    assert result.passed, result
    assert result.mass_matrix_rel_err <= MUJOCO_TOLERANCE
    assert result.bias_rel_err <= MUJOCO_TOLERANCE
    assert result.input_map_err == 0
    assert name in S.SYSTEMS


def test_registration_is_restored(registered):
    assert "tree_demo" in S.SYSTEMS


def test_systems_untouched_outside_fixture():
    assert "tree_demo" not in S.SYSTEMS and "pendubot_described" not in S.SYSTEMS


@pytest.mark.parametrize("name", list(MECHANISMS))
def test_model_contract_and_mass_centres(classes, name, rng):
    cls, mech = classes[name], MECHANISMS[name]
    system = cls(cls.Params.sample(rng))
    model = mu.compile_model(system.mjcf())
    n = len(cls.coordinates)
    spins = [j.spin_joint for j in mech.joints if isinstance(j, Roll)]
    assert model.nq == model.nv == model.njnt == n + len(spins)
    assert [model.joint(i).name for i in range(model.njnt)] == list(mech.coordinates) + spins
    assert [model.actuator(i).name for i in range(model.nu)] == list(mech.inputs)
    gears = [float(mech.expression(a.gear)) for a in mech.actuators]
    assert list(model.actuator_gear[:, 0]) == gears and not np.any(model.actuator_ctrllimited)
    for i, a in enumerate(mech.actuators):
        assert model.actuator_trnid[i, 0] == mech.coordinates.index(a.joint)
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET
    q, _ = coordinates(*mech.coordinates)
    p = mech.symbols()
    values = {p[k]: v for k, v in system.params.asdict().items()}
    centres = {b: sp.lambdify(q, sp.Matrix(c).xreplace(values)) for b, c in mass_centres(mech, q).items()}
    data = mujoco.MjData(model)
    J = reduction(model, n)
    for _ in range(20):
        q, _qd = system.random_state(rng)
        data.qpos[:] = J @ q
        mujoco.mj_kinematics(model, data)
        for body, centre in centres.items():
            assert np.allclose(data.body(body).xipos, np.ravel(centre(*q)), atol=1e-12)


# ---- (b) the thesis's equations ------------------------------------------
def _thesis(name):
    thesis, rename = THESIS[name]
    return S.SYSTEMS[thesis], rename


@pytest.mark.parametrize("name", list(THESIS))
def test_derivation_is_the_thesis_symbolically(classes, name):
    cls, mech = classes[name], MECHANISMS[name]
    ref, rename = _thesis(name)
    p = ref.Params.symbols()
    swap = {getattr(p, k): mech.expression(v) for k, v in rename.items()}
    q, qd = coordinates(*cls.coordinates)
    mine, theirs = cls().equations(symbolic=True), ref().equations(symbolic=True)
    for f, args in (("mass_matrix", (q,)), ("bias", (q, qd)), ("gravity", (q,)),
                    ("coriolis_matrix", (q, qd))):
        assert derivation.is_zero(getattr(mine, f)(*args) - getattr(theirs, f)(*args).xreplace(swap)), f
    assert mine.input_matrix() == theirs.input_matrix()
    assert all(derivation.check_full(cls()).values())


@pytest.mark.parametrize("name", list(THESIS))
def test_derivation_is_the_thesis_numerically(classes, name, rng):
    cls = classes[name]
    ref, rename = _thesis(name)
    sets = [ref.Params.sample(rng) for _ in range(4)]
    if not rename:  # the pendubot's distributed second link too
        sets += ref().extra_parameter_sets()
    worst = 0.0
    for params in sets:
        theirs = ref(params).equations()
        mine = cls(**{k: v for k, v in params.asdict().items() if k in cls.Params.names()}).equations()
        for _ in range(20):
            q, qd = ref().random_state(rng)
            M, b = theirs.mass_matrix(q), theirs.bias(q, qd)
            worst = max(worst, np.max(np.abs(mine.mass_matrix(q) - M)) / np.max(np.abs(M)),
                        np.max(np.abs(mine.bias(q, qd) - b)) / np.max(np.abs(b)))
    assert worst < 1e-13


def test_lagrangian_follows_the_given_symbols(classes):
    cls = classes["pendubot_described"]
    k = sp.Symbol("k", positive=True)
    p = cls.Params.symbols()
    p.L1 = k
    lag = cls.lagrangian(p)
    assert k in lag.T.free_symbols and sp.Symbol("L1", positive=True) not in lag.T.free_symbols


def test_dimensionless_form_is_the_full_form_rescaled(classes, rng):
    """Without growth the automatic dimensionless form is in plain dimensionless coordinates;
    its accelerations are the full form's rescaled (the bar of ``crosscheck``)."""
    system = classes["pendubot_described"]()
    assert system.dimensionless_applies()
    assert system.dimensionless_coordinates == ("q1", "q2")
    for _ in range(10):
        q, qd = system.random_state(rng)
        assert rescale_error(system, q, qd, rng.uniform(-1, 1, 1)) <= RESCALE_TOLERANCE


# ---- (c) bad descriptions -------------------------------------------------
def _pendubot(**changes):
    parts = {f.name: getattr(PENDUBOT, f.name) for f in dataclasses.fields(PENDUBOT)}
    return Mechanism(**{**parts, **changes})


def _with(items, index, **changes):
    items = list(items)
    items[index] = dataclasses.replace(items[index], **changes)
    return tuple(items)


J, B, P, A = PENDUBOT.joints, PENDUBOT.bodies, PENDUBOT.parameters, PENDUBOT.actuators
BAD = [
    (dict(joints=_with(J, 1, parent="lnk1")), r"joint 'q2': parent: .*did you mean 'link1'"),
    (dict(joints=_with(J, 1, child="link3")), r"joint 'q2': child: must be one of link1, link2"),
    (dict(bodies=_with(B, 1, name="link1")), r"bodies: duplicate name 'link1'"),
    (dict(joints=_with(J, 1, coordinate="q1")), r"already hangs|duplicate name 'q1'"),
    (dict(parameters=P + (Parameter("m1", "kg", 1.0),)), r"parameters: duplicate name 'm1'"),
    (dict(bodies=_with(B, 0, length="m1")), r"body 'link1': length: must be a length .* \[mass\]"),
    (dict(bodies=_with(B, 0, mass="L1")), r"body 'link1': mass: must be a mass"),
    (dict(bodies=_with(B, 0, inertia="m1*L1")), r"inertia: must be an inertia"),
    (dict(bodies=_with(B, 0, com="L1 + m1")), r"com: 'L1 \+ m1' is not dimensionally consistent"),
    (dict(bodies=_with(B, 0, com="Lc3/2")), r"unknown parameter 'Lc3'.*did you mean 'Lc[12]'"),
    (dict(bodies=_with(B, 0, mass="-m1")), r"mass: must be >= 0"),
    (dict(bodies=_with(B, 0, mass="__import__('os')")), r"must be a number, a parameter"),
    (dict(parameters=_with(P, 1, unit="meterz")), r"parameter 'L1': unknown unit 'meterz'"),
    (dict(parameters=_with(P, 1, unit="cm")), r"not coherent SI \(1 cm = 0.01 m\)"),
    (dict(parameters=_with(P, 0, default=-1.0)), r"parameter 'm1': default must be .* > 0"),
    (dict(parameters=_with(P, 0, name="pi")), r"parameter 'pi': the name is reserved"),
    (dict(bodies=_with(B, 0, name="link 1")), r"must be a Python identifier"),
    (dict(joints=_with(J, 0, sense="clockwise")), r"sense: must be one of ccw, cw"),
    (dict(joints=_with(J, 0, zero="sideways")), r"zero: unknown parameter 'sideways'"),
    (dict(joints=_with(J, 0, zero="L1")), r"zero: must be an angle"),
    (dict(joints=_with(J, 0, coordinate="L1")), r"clash with parameter 'L1'"),
    (dict(joints=_with(J, 0, range=(1, -1))), r"range: must be \(low, high\)"),
    (dict(joints=J[:1]), r"body 'link2': no joint joins it"),
    (dict(joints=(J[0], dataclasses.replace(J[1], parent="link2"))), r"not connected to the world"),
    (dict(actuators=_with(A, 0, joint="q_1")), r"actuator 'u': joint: .*did you mean 'q1'"),
    (dict(gravity="L1"), r"gravity: must be an acceleration"),
    (dict(joints=()), r"at least one joint"),
    (dict(bodies=(B[0], PointMass("link2", "m2"))),
     r"joint 'q2': turns the point mass 'link2' about itself"),
]


@pytest.mark.parametrize("changes, message", BAD, ids=[m for _, m in BAD])
def test_bad_description_is_input_error(changes, message):
    with pytest.raises(InputError, match=message):
        _pendubot(**changes)


def test_joints_must_be_depth_first():
    j = TREE.joints
    parts = {f.name: getattr(TREE, f.name) for f in dataclasses.fields(TREE)}
    with pytest.raises(InputError, match=r"listed depth first.*s, q1, r, q3, got s, q1, q3, r"):
        Mechanism(**{**parts, "joints": (j[0], j[1], j[3], j[2])})


def test_bad_parameter_values_are_input_errors(classes):
    cls = classes["pendubot_described"]
    with pytest.raises(InputError, match="parameter L1"):
        cls(L1=-1.0)
    with pytest.raises(InputError, match="must be a Mechanism"):
        as_system("pendubot")
