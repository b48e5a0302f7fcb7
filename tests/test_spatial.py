"""Descriptions in three dimensions (``mechanism.spatial``): any hinge axis and slide axis,
bodies with several joints, full inertia tensors, joint springs.

(a) each kind against MuJoCo (``crosscheck.check_system``: M, C q' + G with the springs
and dampers, B, and the dimensionless form, at the defaults and random parameters) and
against the numeric rigid-body tree (``numeric.check``: M, bias, spring and damper
forces, B); (b) the planar special case: every registered described system, its axes
written out, has the very T and V (``srepr``) it has without them, and the spatial
derivation of it equals the planar one; (c) bad input is one-line InputErrors naming the
part; (d) a hypothesis property over random spatial descriptions, each cross-checked.
"""
import dataclasses
import math

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from morphval import systems as S
from morphval.checks.crosscheck import MUJOCO_TOLERANCE, check_system, relative_errors
from morphval.errors import InputError
from morphval.mechanism import (Actuator, Hinge, Link, Mechanism, Parameter, PointMass, Roll,
                                Slide, Turntable, as_system, examples, numeric)
from morphval.mechanism.derive import derive, mass_centres, planar_energies
from morphval.mechanism.spatial import energies
from morphval.mechanism.system import DescribedSystem
from morphval.sim.plant import MujocoPlant
from morphval.systems.lagrange import coordinates

G = Parameter("g", "m/s^2", 9.81)

#: a Furuta pendulum: an arm about the vertical with principal moments in a turned frame,
#: a pendulum hanging from its tip, swinging about a tilted axis, with six tensor
#: components, an off-axis mass centre and armature; the arm's joint sprung, damped, geared
FURUTA_PARTS = dict(
    name="furuta_demo", parameters=(G,),
    bodies=(Link("arm", length=0.3, mass=0.4, com=0.15, inertia=(0.001, 0.004, 0.0045),
                 inertia_frame=(0.9, 0.1, 0.3, -0.2)),
            Link("pole", length=0.4, mass=0.2, com=(0.2, 0.01),
                 inertia=(0.0002, 0.003, 0.0031, 0.0001, -0.0002, 0.00005))),
    joints=(Hinge("phi", "world", "arm", axis=(0, 0, 1), damping=0.1, stiffness=0.5,
                  springref=0.2),
            Hinge("theta", "arm", "pole", zero="down", axis=(1, 0, 0.2), armature=0.01)),
    actuators=(Actuator("tau", "phi", gear=2.0),))
FURUTA = Mechanism(**FURUTA_PARTS)

#: a trolley on a sprung slide along a horizontal axis off the plane, carrying a load that
#: swings in two axes (one body, two hinges: MuJoCo's order within the body), the second
#: clockwise and damped
SPHERICAL = Mechanism(
    "spherical_demo", parameters=(G,),
    bodies=(PointMass("trolley", mass=1.0),
            Link("load", length=1.0, mass=0.5, com=1.0, inertia=0.001)),
    joints=(Slide("x", "world", "trolley", axis=(1, 0.3, 0), stiffness=2.0, springref=0.1),
            Hinge("a", "trolley", "load", zero="down", axis=(1, 0, 0)),
            Hinge("b", "trolley", "load", axis=(0, 1, 1), sense="cw", damping=0.05)),
    actuators=(Actuator("F", "x"),))

#: a body carried by a slide then a hinge (a later slide and hinge after a zero turn),
#: under a planar hinge with a spring toward a nonzero reference: every path of the
#: placement at once
MIXED = Mechanism(
    "mixed_demo", parameters=(G,),
    bodies=(Link("base", length=0.5, mass=0.8, com=0.25, inertia=0.02),
            Link("tip", length=0.3, mass=0.3, com=(0.1, 0.05), inertia=(0.002, 0.003, 0.004))),
    joints=(Hinge("q1", "world", "base", zero="pi/3", stiffness=1.5, springref=-0.4),
            Hinge("q2", "base", "tip", zero="pi/4", axis=(2, 3, 6)),
            Slide("s", "base", "tip", axis=(0, 0.6, 0.8), damping=0.2, stiffness=3.0,
                  springref=0.05)),
    actuators=(Actuator("u1", "q1"), Actuator("u2", "s", gear=0.5)))

KINDS = {m.name: m for m in (FURUTA, SPHERICAL, MIXED)}


@pytest.fixture(scope="module")
def classes():
    return {name: as_system(m) for name, m in KINDS.items()}


# ---- (a) each kind against MuJoCo and the numeric tree -------------------------
@pytest.mark.parametrize("name", list(KINDS))
def test_each_kind_crosschecks_against_mujoco(name):
    """M, C q' + G (springs, dampers), B at random states, at the defaults and a random
    parameter set (measured worst 1.5e-15; the bar is the cross-check's 1e-9)."""
    assert KINDS[name].spatial
    crosschecks(KINDS[name], seed=3, sampled=1)


def test_the_whole_crosscheck_of_a_spatial_system(registered):
    """``check_system`` as ``morphval crosscheck`` runs it, the dimensionless form
    included (measured worst 1e-15 for M and bias, 1.1e-15 dimensionless)."""
    result = check_system("furuta_demo", states=15, n_random=2, seed=3)
    assert result.passed, result
    assert result.mass_matrix_rel_err <= MUJOCO_TOLERANCE
    assert result.bias_rel_err <= MUJOCO_TOLERANCE
    assert result.input_map_err <= MUJOCO_TOLERANCE


@pytest.mark.parametrize("name", list(KINDS))
def test_each_kind_agrees_with_the_numeric_tree(classes, name):
    """The generated model read by our rigid-body tree: M, bias, springs, dampers, B
    (measured worst 7e-16)."""
    doc = numeric.check(MujocoPlant(classes[name]()).model, states=5, seed=0)
    assert doc["passed"] is True, doc
    for key in ("mass_matrix_rel_err", "bias_rel_err", "input_map_err"):
        assert doc[key] <= MUJOCO_TOLERANCE
    assert doc["spring_rel_err"] is not None and doc["spring_rel_err"] <= MUJOCO_TOLERANCE


def test_the_model_carries_the_springs_axes_and_tensors(classes):
    """What MuJoCo is given: stiffness and springref, the axes in the child's frame, the
    tensors as compiled (principal moments of the stated ones)."""
    model = MujocoPlant(classes["furuta_demo"]()).model
    assert model.jnt_stiffness[0] == 0.5 and model.qpos_spring[0] == 0.2
    assert np.allclose(model.jnt_axis[0], (0, 0, 1))
    # the pole's zero turned it by -pi/2 about -y: the parent's (1, 0, 0.2) is (-0.2, 0, 1)
    assert np.allclose(model.jnt_axis[1], np.array([-0.2, 0, 1]) / math.hypot(1, 0.2))
    assert np.allclose(sorted(model.body_inertia[1]), (0.001, 0.004, 0.0045))
    full = np.array([[2e-4, 1e-4, -2e-4], [1e-4, 3e-3, 5e-5], [-2e-4, 5e-5, 3.1e-3]])
    assert np.allclose(sorted(model.body_inertia[2]), np.linalg.eigvalsh(full))


def test_a_spring_is_potential_energy(classes):
    """k (q - q_ref)^2 / 2 in V: G at q = q_ref is gravity's alone, and G's slope in q is k
    (the arm's hinge is vertical: gravity does no work on it)."""
    lag = derive(FURUTA)
    phi, k = lag.q[0], FURUTA.symbols()["k_phi"]
    G0 = lag.gravity[0]
    assert sp.simplify(sp.diff(G0, phi) - k) == 0
    assert sp.simplify(G0.subs(phi, sp.Rational(1, 5))) == 0
    assert {p.name: p.default for p in FURUTA.parameters}["k_phi"] == 0.5


# ---- (b) the planar special case --------------------------------------------
def _described():
    """Every registered described system's mechanism and every shipped example that is
    planar (the spatial ones, the cranes and the pendulums of ``tests/test_morphs3d.py``,
    have no planar derivation to compare with)."""
    found = [S.lookup(n).mechanism for n in S.SYSTEMS if issubclass(S.lookup(n), DescribedSystem)]
    found += [v for v in vars(examples).values() if isinstance(v, Mechanism)]
    return {m.name: m for m in found if not m.spatial}


DESCRIBED = _described()


def _axes_written_out(mech: Mechanism) -> Mechanism:
    """``mech`` with every hinge's and every undirected slide's axis stated: (0, -1, 0)
    (the plane's normal) for a counterclockwise hinge, (0, 1, 0) with the sense turned for
    a clockwise one, (1, 0, 0) for a slide along its parent's axis."""
    joints = []
    for j in mech.joints:
        if isinstance(j, Hinge):
            j = dataclasses.replace(j, axis=(0, -1, 0)) if j.sense == "ccw" else \
                dataclasses.replace(j, axis=(0, 1, 0), sense="ccw")
        elif isinstance(j, Slide) and j.direction == 0:
            j = dataclasses.replace(j, axis=(1, 0, 0))
        joints.append(j)
    return dataclasses.replace(mech, joints=tuple(joints))


@pytest.mark.parametrize("name", list(DESCRIBED))
def test_planar_axes_written_out_give_the_very_same_equations(name):
    """Written the planar way (``description.planar_axis``), derived afresh (not from
    ``derive``'s cache) and modelled as before."""
    mech = DESCRIBED[name]
    stated = _axes_written_out(mech)
    assert stated == mech and not stated.spatial
    ours, theirs = derive.__wrapped__(stated), derive(mech)
    assert sp.srepr(ours.T) == sp.srepr(theirs.T)
    assert sp.srepr(ours.V) == sp.srepr(theirs.V)


PLANAR_ONLY = [n for n, m in DESCRIBED.items()
               if not any(isinstance(j, (Roll, Turntable)) for j in m.joints)]


@pytest.mark.parametrize("name", PLANAR_ONLY)
def test_the_spatial_derivation_of_a_planar_description_is_the_planar_one(name):
    """The two derivations at random states and parameters (rounding only: measured
    worst 3e-16 relative; 1e-12 is a margin of a thousand)."""
    mech = DESCRIBED[name]
    q, qd = coordinates(*mech.coordinates)
    rng = np.random.default_rng(5)
    symbols = list(mech.symbols().values())
    for ours, theirs in zip(energies(mech, q, qd), planar_energies(mech, q, qd)):
        f, g = (sp.lambdify(symbols + q + qd, e, "numpy") for e in (ours, theirs))
        for _ in range(5):
            x = list(rng.uniform(0.3, 2.0, len(symbols))) + list(rng.uniform(-2, 2, 2 * len(q)))
            a, b = f(*x), g(*x)
            assert abs(a - b) <= 1e-12 * max(1.0, abs(b))


# ---- (c) bad input ---------------------------------------------------------
def _furuta(**changes):
    """FURUTA described afresh with its pole's joint (``joint``) or pole (``pole``) changed."""
    joints, bodies = list(FURUTA_PARTS["joints"]), list(FURUTA_PARTS["bodies"])
    if "joint" in changes:
        joints[1] = dataclasses.replace(joints[1], **changes.pop("joint"))
    if "pole" in changes:
        bodies[1] = dataclasses.replace(bodies[1], **changes.pop("pole"))
    return Mechanism(**(FURUTA_PARTS | dict(joints=tuple(joints), bodies=tuple(bodies)) | changes))


BAD = {
    "zero axis": (dict(joint=dict(axis=(0, 0, 0))), "joint 'theta': axis"),
    "short axis": (dict(joint=dict(axis=(1, 0))), "joint 'theta': axis"),
    "non-PD tensor": (dict(pole=dict(inertia=(0.001, 0.002, -0.001))), "body 'pole': inertia"),
    "triangle": (dict(pole=dict(inertia=(0.001, 0.001, 0.003))), "triangle inequality"),
    "six non-PD": (dict(pole=dict(inertia=(1e-3, 1e-3, 1e-3, 2e-3, 0, 0))), "positive definite"),
    "frame on isotropic": (dict(pole=dict(inertia=0.001, inertia_frame=(1, 0, 0, 0))),
                           "body 'pole': inertia_frame"),
    "frame on six": (dict(pole=dict(inertia_frame=(1, 0, 0, 0))), "body 'pole': inertia_frame"),
    "five components": (dict(pole=dict(inertia=(1, 1, 1, 0, 0))), "body 'pole': inertia"),
    "zero quaternion": (dict(pole=dict(inertia=(1e-3, 1e-3, 1e-3), inertia_frame=(0, 0, 0, 0))),
                        "body 'pole': inertia_frame"),
    "negative stiffness": (dict(joint=dict(stiffness="-k"),
                                parameters=(G, Parameter("k", "N m", 1.0))),
                           "joint 'theta': stiffness"),
    "springref of a length on a hinge": (dict(joint=dict(springref="L"),
                                              parameters=(G, Parameter("L", "m", 1.0))),
                                         "joint 'theta': springref"),
    "unknown body": (dict(joint=dict(child="pendulum")), "joint 'theta': child"),
}


@pytest.mark.parametrize("case", list(BAD))
def test_bad_spatial_input_is_one_line(case):
    changes, named = BAD[case]
    with pytest.raises(InputError) as err:
        _furuta(**changes)
    assert named in str(err.value) and "\n" not in str(err.value)


def _spherical(*joints):
    return dataclasses.replace(SPHERICAL, joints=joints)


x, a, b = SPHERICAL.joints
LATER = {
    "a later joint with at": (_spherical, (x, a, dataclasses.replace(b, at=0.1)), "at and zero"),
    "a later joint with zero": (_spherical, (x, a, dataclasses.replace(b, zero=0.3)),
                                "at and zero"),
    "another parent": (_spherical, (x, a, dataclasses.replace(b, parent="world")),
                       "joint 'b': parent"),
    "axis and direction": (_spherical, (dataclasses.replace(x, direction=0.5), a, b),
                           "direction (in the plane) or an axis"),
    "parallel axes": (_spherical, (x, a, dataclasses.replace(b, axis=(-2, 0, 0))),
                      "parallel to joint 'a'"),
}


@pytest.mark.parametrize("case", list(LATER))
def test_bad_multi_joint_bodies_are_one_line(case):
    make, joints, named = LATER[case]
    with pytest.raises(InputError) as err:
        make(*joints)
    assert named in str(err.value) and "\n" not in str(err.value)


def test_the_joints_of_a_body_are_listed_together():
    extra = Link("side", length=0.2, mass=0.1, com=0.1)
    with pytest.raises(InputError, match="one after the other"):
        dataclasses.replace(SPHERICAL, bodies=SPHERICAL.bodies + (extra,),
                            joints=(x, a, Hinge("c", "trolley", "side"), b))


def test_a_planar_only_joint_does_not_mix_with_3d_features():
    tilted = dataclasses.replace(examples.ROTARY_PENDULUM.joints[1], axis=(1, 0, 0))
    with pytest.raises(InputError, match="lives in a plane") as err:
        dataclasses.replace(examples.ROTARY_PENDULUM,
                            joints=(examples.ROTARY_PENDULUM.joints[0], tilted))
    assert "\n" not in str(err.value)


def test_a_sampled_tensor_stays_a_rigid_bodys():
    """A tensor of numbers is one parameter times its shape (``constants``): every sampled
    parameter set builds (MuJoCo accepts its tensors)."""
    names = [p.name for p in FURUTA.parameters]
    assert "I_arm" in names and "I_pole" in names and not any(n.startswith("Ixx") for n in names)
    cls = as_system(FURUTA)
    rng = np.random.default_rng(0)
    for _ in range(10):
        MujocoPlant(cls(cls.Params.sample(rng)))


# ---- (d) random spatial descriptions -----------------------------------------
def _axis():
    return st.tuples(*[st.integers(-3, 3)] * 3).filter(any)


def _number(lo: float, hi: float):
    """A number in [lo, hi] on a grid of 1/100 (no subnormal lengths: a parameter's
    magnitude must lie in [1e-9, 1e15])."""
    return st.integers(round(100 * lo), round(100 * hi)).map(lambda k: k / 100)


@st.composite
def descriptions(draw, most: int = 4):
    """2 to ``most`` bodies, each on a hinge or slide about a random axis (or, for
    ``most`` > 2 and four joints at most in all, two joints on one body), links with
    isotropic, principal (turned) or six-component tensors, springs, dampers, armatures,
    and a geared actuator. Four joints about arbitrary axes take minutes to derive."""
    n = draw(st.integers(2, most))
    bodies, joints = [], []
    for i in range(n):
        name = f"b{i}"
        kind = draw(st.sampled_from(["iso", "principal", "six"]))
        A, B = draw(_number(0.01, 0.1)), draw(_number(0.01, 0.1))
        C = draw(_number(abs(A - B) + 0.01, 0.99 * (A + B)))  # inside MuJoCo's A + B >= C
        inertia = {"iso": A, "principal": (A, B, C), "six": (A + B, A + C, B + C,
                                                             0.2 * A, -0.1 * B, 0.05 * C)}[kind]
        frame = draw(st.tuples(*[st.integers(-3, 3)] * 4).filter(any)) if kind == "principal" \
            else None
        bodies.append(Link(name, length=draw(_number(0.2, 1.0)), mass=draw(_number(0.1, 2.0)),
                           com=(draw(_number(0.05, 0.5)), draw(_number(-0.1, 0.1))),
                           inertia=inertia, inertia_frame=frame))
        parent = "world" if i == 0 else f"b{draw(st.integers(0, i - 1))}"
        room = most > 2 and len(joints) + 2 + (n - i - 1) <= 4  # four joints at most
        count = draw(st.integers(1, 2 if room else 1))
        axes = []
        for k in range(count):
            spring = draw(st.sampled_from([0.0, 0.7]))
            axes.append(draw(_axis().filter(lambda v: not axes or any(np.cross(v, axes[0])))))
            common = dict(axis=axes[-1], damping=draw(st.sampled_from([0.0, 0.1])),
                          armature=draw(st.sampled_from([0.0, 0.01])), stiffness=spring,
                          springref=0.2 if spring else 0.0)
            if draw(st.booleans()):
                joints.append(Hinge(f"q{i}{k}", parent, name, sense=draw(st.sampled_from(
                    ["ccw", "cw"])), zero=draw(st.sampled_from([0.0, "pi/3"])) if k == 0 else 0.0,
                    **common))
            else:
                joints.append(Slide(f"q{i}{k}", parent, name, **common))
    order = _depth_first(joints)
    actuated = draw(st.sampled_from(order)).coordinate
    return Mechanism("random_spatial", parameters=(G,), bodies=tuple(bodies), joints=order,
                     actuators=(Actuator("u", actuated, gear=1.5),))


def _depth_first(joints) -> tuple:
    out, stack = [], ["world"]
    while stack:
        body = stack.pop()
        out += [j for j in joints if j.child == body]
        firsts = {j.child: j for j in reversed(joints) if j.parent == body}
        stack += [c for c in reversed([j.child for j in joints if j.parent == body
                                       and firsts[j.child] is j])]
    return tuple(out)


def crosschecks(mech: Mechanism, seed: int, sampled: int = 0) -> None:
    """MuJoCo's M and C q' + G (springs and dampers in) and B against the derivation at
    random states, and the numeric tree against MuJoCo, at the defaults and ``sampled``
    random parameter sets."""
    cls = as_system(mech)
    rng = np.random.default_rng(seed)
    for system in [cls()] + [cls(cls.Params.sample(rng)) for _ in range(sampled)]:
        plant = MujocoPlant(system)
        full = system.equations("full")
        q, qd, _ = system.random_states(rng, 10, 1)
        eom = full.stacked()
        m, b = relative_errors(*plant.stacked(q, qd), eom.mass_matrix(q),
                               eom.coriolis_forces(q, qd), eom.gravity(q))
        assert m.max() <= MUJOCO_TOLERANCE and b.max() <= MUJOCO_TOLERANCE, (m.max(), b.max())
        assert np.abs(plant.input_matrix() - full.input_matrix()).max() <= MUJOCO_TOLERANCE
        assert numeric.check(plant.model, states=3, seed=seed)["passed"] is True


@pytest.mark.slow  # 150 s for two draws on two cores: spatial derivations of random axes
@settings(max_examples=2, deadline=None, suppress_health_check=list(HealthCheck))
@given(mech=descriptions(most=2), seed=st.integers(0, 100))
def test_random_spatial_descriptions_crosscheck(mech, seed):
    """Two bodies on one joint each in the default run, for its time (a derivation of two
    spatial bodies on four joints takes a minute: the slow test below draws those)."""
    crosschecks(mech, seed)


@pytest.mark.slow
@settings(max_examples=5, deadline=None, suppress_health_check=list(HealthCheck))
@given(mech=descriptions(), seed=st.integers(0, 100))
def test_many_random_spatial_descriptions_crosscheck(mech, seed):
    crosschecks(mech, seed)


@pytest.mark.parametrize("name", list(KINDS))
def test_mass_centres_are_mujocos(classes, name):
    """``derive.mass_centres`` (by ``spatial`` here) against MuJoCo's ``xipos`` at random
    coordinates (rounding only: measured 2e-16 m; the bar 1e-12 m)."""
    import mujoco

    mech, model = KINDS[name], MujocoPlant(classes[name]()).model
    q, _ = coordinates(*mech.coordinates)
    defaults = {mech.symbols()[p.name]: p.default for p in mech.parameters}
    centres = {b: sp.lambdify(q, sp.Matrix(c).xreplace(defaults))
               for b, c in mass_centres(mech, q).items()}
    data, rng = mujoco.MjData(model), np.random.default_rng(2)
    for _ in range(10):
        data.qpos[:] = rng.uniform(-2, 2, model.nq)
        mujoco.mj_kinematics(model, data)
        for body, centre in centres.items():
            ours = np.ravel(centre(*data.qpos))
            assert np.abs(ours - data.xipos[model.body(body).id]).max() <= 1e-12


# ---- (e) ball and free joints: Kane's method in MuJoCo's velocity coordinates ----
from morphval.mechanism import Ball, Free, kane  # noqa: E402

#: a top on a ball joint (principal moments in a turned frame, mass centre off the axis),
#: damped, with armature
TOP = Mechanism(
    "top_demo", parameters=(G,),
    bodies=(Link("top", length=0.3, mass=0.5, com=(0.2, 0.03), inertia=(0.002, 0.003, 0.004),
                 inertia_frame=(1, 1, 0, 2)),),
    joints=(Ball("s", "world", "top", damping=0.05, armature=0.01),))

#: a free-floating body with a six-component tensor
BASE = Link("base", length=0.3, mass=1.0, com=(0.1, 0.05),
            inertia=(0.01, 0.02, 0.025, 0.001, 0, 0.002))
FLOATING = Mechanism("floating_demo", parameters=(G,), bodies=(BASE,),
                     joints=(Free("root", "base"),))

#: a sprung, damped hinge about the vertical carrying a ball joint (a spherical pendulum
#: on a rotary arm), and a free base carrying a hinged leg
TREES = {
    "ball_on_arm": Mechanism(
        "ball_on_arm", parameters=(G,),
        bodies=(Link("arm", length=0.4, mass=0.5, com=0.2, inertia=0.004),
                Link("bob", length=0.5, mass=0.3, com=(0.25, 0.02), inertia=(0.002, 0.003, 0.004),
                     inertia_frame=(1, 1, 0, 2))),
        joints=(Hinge("phi", "world", "arm", axis=(0, 0, 1), damping=0.1, stiffness=0.3,
                      springref=0.1),
                Ball("s", "arm", "bob", damping=0.05, armature=0.01)),
        actuators=(Actuator("tau", "phi"),)),
    "free_with_leg": Mechanism(
        "free_with_leg", parameters=(G,),
        bodies=(BASE, Link("leg", length=0.4, mass=0.4, com=0.2, inertia=0.003)),
        joints=(Free("root", "base"), Hinge("k", "base", "leg", axis=(0, 1, 1), damping=0.2,
                                            armature=0.01)),
        actuators=(Actuator("u", "k"),)),
}


def _agrees(doc: dict) -> None:
    """Kane against MuJoCo and the numeric tree against MuJoCo (measured worst 8e-16; the
    bar is the cross-check's 1e-9)."""
    assert doc["passed"] is True, doc
    assert doc["mass_matrix_rel_err"] <= MUJOCO_TOLERANCE
    assert doc["bias_rel_err"] <= MUJOCO_TOLERANCE
    assert doc["numeric"]["passed"] is True


@pytest.mark.parametrize("mech", [TOP, FLOATING], ids=lambda m: m.name)
def test_ball_and_free_joints_crosscheck_in_mujocos_velocities(mech):
    doc = kane.crosscheck(mech, states=10, seed=1)
    _agrees(doc)
    assert (doc["positions"], doc["dofs"]) == ((4, 3) if mech is TOP else (7, 6))


@pytest.mark.slow
@pytest.mark.parametrize("name", list(TREES))
def test_ball_and_free_joints_in_trees_crosscheck(name):
    _agrees(kane.crosscheck(TREES[name], states=10, seed=2))


def test_the_commands_refuse_ball_and_free_joints_in_one_line(tmp_path, capsys):
    """The derivation, the model a command would simulate, and ``morphval crosscheck`` of
    a system file describing a top: one line, exit 2."""
    from morphval.cli import main
    from morphval.mechanism import mjcf

    for call in (lambda: derive(TOP), lambda: mjcf.build(TOP, {"g": 9.81})):
        with pytest.raises(InputError, match="more positions than velocities") as err:
            call()
        assert "joint 's'" in str(err.value) and "\n" not in str(err.value)
    path = tmp_path / "top.py"
    path.write_text("from morphval.mechanism import Ball, Link, Mechanism, Parameter, described\n"
                    "TOP = described(Mechanism('top_file', parameters=(Parameter('g', "
                    "'m/s^2', 9.81),), bodies=(Link('top', length=0.3, mass=0.5, com=0.2, "
                    "inertia=0.002),), joints=(Ball('s', 'world', 'top'),)))\n")
    saved = dict(S.SYSTEMS)
    try:
        code = main(["crosscheck", "top_file", "--system-file", str(path)])
    finally:
        S.SYSTEMS.clear()
        S.SYSTEMS.update(saved)
    err = capsys.readouterr().err.strip()
    assert code == 2 and "more positions than velocities" in err and "\n" not in err


BAD_BALLS = {
    "springref on a ball": (lambda: dataclasses.replace(TOP.joints[0], springref=0.3),
                            "joint 's': springref"),
    "stiffness on a ball": (lambda: dataclasses.replace(TOP.joints[0], stiffness=0.3),
                            "joint 's': stiffness"),
    "a ball on a point mass": (lambda: Ball("s", "world", "p"), "joint 's': child"),
}


@pytest.mark.parametrize("case", list(BAD_BALLS))
def test_bad_ball_input_is_one_line(case):
    make, named = BAD_BALLS[case]
    bodies = (PointMass("p", mass=1.0),) if "point" in case else TOP.bodies
    with pytest.raises(InputError) as err:
        Mechanism("bad", parameters=TOP.parameters, bodies=bodies, joints=(make(),))
    assert named in str(err.value) and "\n" not in str(err.value)


def test_a_free_joint_hangs_from_the_world_and_is_not_driven():
    leg = Link("leg", length=0.4, mass=0.4, com=0.2, inertia=0.003)
    with pytest.raises(InputError, match="joint 'f': parent"):
        Mechanism("bad", parameters=(G,), bodies=(BASE, leg),
                  joints=(Hinge("k", "world", "leg"), Free("f", "base", parent="leg")))
    with pytest.raises(InputError, match="actuator 'u': joint"):
        dataclasses.replace(FLOATING, actuators=(Actuator("u", "root"),))
