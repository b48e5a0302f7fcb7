"""Random spatial trees (issue 18): every drawn MJCF tree cross-checks or is refused.

``strategies_mjcf.trees()`` draws spatial MJCF trees of 2-6 bodies (hinges and slides
about random axes, ball joints, several joints per body, free roots, full inertias,
springs, damping, armature, gears, fixed tendons with a motor; see that module). Here:

(a) the strategy itself: every draw compiles in MuJoCo, has the bodies it states, and
    the draws cover every feature and edge case they are meant to;
(b) an oracle for the generator, independent of the code under test: MuJoCo's mass
    matrix of a drawn tree is symmetric positive definite and 1/2 q'^T M q' equals the
    kinetic energy summed over the bodies from their own velocities
    (``mj_objectVelocity``: the mass centre's velocity and the angular velocity in
    the principal axes) and their compiled masses and principal moments, plus the
    armature's 1/2 a q'^2 (MuJoCo adds armature to M's diagonal);
(c) the property: ``crosscheck_file(path, states=3, seed=...)`` on every drawn file
    returns ``passed`` True with every error finite, or raises ``InputError`` whose
    message names one of ``REFUSALS``; anything else (a traceback, ``passed`` False,
    NaN) fails, and the failing (shrunk) file is left in the test's tmp dir, its path
    in the assertion message;
(d) the command line: ``morphval crosscheck --mjcf FILE`` on drawn files exits 0 or 2
    with one line on stderr, never a traceback.

Default run: 60 draws for (a), 50 for (b), 100 for (c), 20 for (d), about 5 s on one
core; the ``slow`` test runs (c) on 1,000 draws. Every case is the same on every run
(derandomized). What the property found is held by plain tests on its shrunk
counterexamples (below the property): MuJoCo's ``body_sameframe``, M's and the bias's
scales beside the terms they are formed from, the planar path's 0/0 bias, and the
description's inertia floor.
"""
import hashlib
import io
import json
import math
from contextlib import redirect_stderr, redirect_stdout

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from strategies_mjcf import BODIES, GYRATION, MASS, NEARLY_PARALLEL, TINY_GYRATION, trees

from morphval.cli import main
from morphval.errors import InputError
from morphval.mechanism.from_mjcf import crosscheck_file

#: what the cross-check may refuse in a drawn tree, and why it may: each is a part of a
#: message. None: a file the planar description cannot hold (an inertia below its 1e-9
#: kg m^2 floor included) is checked on the numeric path
REFUSALS = ()
#: the kinetic energy oracle, relative to 1/2 |q'|^T |M| |q'| (terms of opposite sign
#: cancel where two joints nearly undo each other, the nearly parallel axes): measured
#: worst 4.5e-14 over 300 draws; 1e-12 keeps a 20-fold margin, and leaving out the
#: armature (at least 1e-4 of the energy where there is any) shows far above it
ENERGY_TOLERANCE = 1e-12
#: a principal moment below this is one of the strategy's tiny ones: those are at most
#: 2 m r^2 = 1.8e-10 (m <= 10 kg, r <= 3e-6 m), the ordinary ones at least 8e-5
TINY = 1e-9
assert 2 * MASS[1] * TINY_GYRATION[1] ** 2 < TINY < 2 * MASS[0] * GYRATION[0] ** 2
#: seeds for the cross-check's random states
SEEDS = st.integers(0, 2 ** 32 - 1)


def draws(n):
    """n drawn trees, the same ones on every run, without a deadline (a draw's
    cross-check compiles its model and varies with the machine's load)."""
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow,
                                           HealthCheck.function_scoped_fixture])


def written(directory, xml: str) -> str:
    """The drawn tree as a file named by its content, so that the shrunk
    counterexample a failure names is the file left in ``directory``."""
    path = directory / f"tree_{hashlib.sha1(xml.encode()).hexdigest()[:12]}.xml"
    path.write_text(xml)
    return str(path)


# ---- (a) the strategy ------------------------------------------------------------
def features(model) -> set:
    """What a compiled tree contains, of what the strategy means to draw."""
    kinds = {mujoco.mjtJoint(t).name[6:].lower() for t in model.jnt_type}
    found = kinds | {"tendon"} if model.ntendon else set(kinds)
    if np.any(model.body_jntnum > 1):
        found.add("multi-joint body")
    if np.any(model.body_mass[1:] == 0):
        found.add("massless body")
    if np.any(model.body_inertia[1:][model.body_mass[1:] > 0] < TINY):
        found.add("tiny inertia")
    if np.any(np.all(model.body_pos[1:] == 0, axis=1)):
        found.add("zero offset")
    if np.any(model.jnt_stiffness) and np.any(model.dof_damping) and np.any(model.dof_armature):
        found.add("passive")
    if model.nu:
        found.add("gear")
    for b in range(1, model.nbody):
        axes = model.jnt_axis[model.jnt_bodyid == b]
        if len(axes) > 1 and np.any(np.abs(np.abs(axes @ axes.T) - np.cos(NEARLY_PARALLEL))
                                    < 1e-9):
            found.add("nearly parallel axes")
    return found


def test_every_draw_compiles_and_the_draws_cover_what_they_should():
    seen = set()

    @draws(60)
    @given(xml=trees())
    def compiles(xml):
        model = mujoco.MjModel.from_xml_string(xml)
        assert BODIES[0] <= model.nbody - 1 <= BODIES[1]
        assert model.nv >= 1
        seen.update(features(model))

    compiles()
    wanted = {"hinge", "slide", "ball", "free", "tendon", "multi-joint body",
              "massless body", "tiny inertia", "zero offset", "passive", "gear",
              "nearly parallel axes"}
    assert wanted <= seen, f"never drawn: {sorted(wanted - seen)}"


# ---- (b) the oracle ----------------------------------------------------------------
def random_state(model, rng) -> tuple:
    """qpos: hinges and slides moved up to 1 from qpos0, balls and free joints at random
    unit quaternions, free joints' positions within 1 m; qvel standard normal."""
    qpos = model.qpos0.copy()
    for j in range(model.njnt):
        a, kind = model.jnt_qposadr[j], model.jnt_type[j]
        if kind == mujoco.mjtJoint.mjJNT_FREE:
            qpos[a:a + 3] = rng.uniform(-1, 1, 3)
            a += 3
        if kind in (mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_BALL):
            q = rng.normal(size=4)
            qpos[a:a + 4] = q / np.linalg.norm(q)
        else:
            qpos[a] += rng.uniform(-1, 1)
    return qpos, rng.normal(size=model.nv)


def kinetic_energy(model, data) -> float:
    """sum over bodies of 1/2 m |v_c|^2 + 1/2 w^T diag(I) w, v_c the mass centre's
    velocity and w the angular velocity in the principal axes (``mj_objectVelocity`` of
    the body's inertial frame, local), plus 1/2 sum a q'^2 of the armature."""
    energy = 0.5 * float(model.dof_armature @ data.qvel ** 2)
    velocity = np.zeros(6)
    for b in range(1, model.nbody):
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, b, velocity, 1)
        w, v = velocity[:3], velocity[3:]
        energy += 0.5 * (model.body_mass[b] * v @ v + w @ (model.body_inertia[b] * w))
    return energy


@draws(50)
@given(xml=trees(), seed=SEEDS)
def test_mass_matrix_is_positive_definite_and_gives_the_kinetic_energy(xml, seed, tmp_path):
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qpos, data.qvel = random_state(model, np.random.default_rng(seed))
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    where = written(tmp_path, xml)
    assert np.array_equal(M, M.T), where
    d = 1 / np.sqrt(np.diag(M))  # scaled to a unit diagonal: tiny inertias stay visible
    np.linalg.cholesky(d[:, None] * M * d)  # raises LinAlgError unless positive definite
    # the terms both sides sum: M's entries, and the bodies' m d^2 about their tree's centre
    # of mass (MuJoCo forms velocities there), which cancel where a joint passes through a
    # body's centre (a drawn tiny-inertia body: M 2e-12, its roundoff 6e-18 of m d^2 ~ 1e-2)
    lever = data.xipos - data.subtree_com[model.body_rootid]
    moments = np.max(model.body_mass * np.sum(lever * lever, axis=1))
    scale = 0.5 * (np.abs(data.qvel) @ np.abs(M) @ np.abs(data.qvel) + moments * data.qvel @ data.qvel)
    assert abs(0.5 * data.qvel @ M @ data.qvel - kinetic_energy(model, data)) \
        <= ENERGY_TOLERANCE * scale, where


# ---- (c) the property ----------------------------------------------------------------
def crosschecks_or_is_refused(path: str, seed: int) -> None:
    """``crosscheck_file`` passes with every term compared and its error finite, or
    refuses with a stated reason. The spring's, damper's and B's errors are None exactly
    where the file has no spring, damper or actuator; nothing a drawn tree holds is
    left out (``not_compared`` empty: no geoms, limits or constraints are drawn). A file
    the planar reader takes keeps the planar keys at the top and the tree's errors as
    ``numeric``: both are held."""
    try:
        doc = crosscheck_file(path, states=3, seed=seed)
    except InputError as exc:
        assert any(reason in str(exc) for reason in REFUSALS), f"{path}: refused: {exc}"
        event("refused")
        return
    model = mujoco.MjModel.from_xml_path(path)
    event(doc["path"])
    absent = {"mass_matrix_rel_err": False, "bias_rel_err": False,
              "spring_rel_err": not np.any(model.jnt_stiffness),
              "damper_rel_err": not np.any(model.dof_damping), "input_map_err": not model.nu}
    numeric = doc.get("numeric", doc)
    for key, none in absent.items():
        value = numeric[key]
        assert (value is None) if none else isinstance(value, float) and math.isfinite(value), \
            f"{path}: {key} {value}"
    planar = {k: v for k, v in doc.items() if k.endswith("_err")} if "numeric" in doc else {}
    assert all(isinstance(v, float) and math.isfinite(v) for v in planar.values()), \
        f"{path}: planar errors {planar}"
    assert doc["not_compared"] == [], f"{path}: {doc['not_compared']}"
    assert doc["passed"] is True, f"{path}: failed: {numeric} {planar}"


def tree_file(tmp_path, body: str) -> str:
    """A one-body-on-a-carrier tree in the strategy's form (shrunk counterexamples)."""
    return written(tmp_path, f"""<mujoco model="random_tree">
  <compiler angle="radian"/>
  <option gravity="0 0 -9.81"/>
  <worldbody>
    <body name="b0" pos="0 0 1">
      {body}
    </body>
  </worldbody>
</mujoco>
""")


def test_an_inertial_frame_within_1e_6_of_the_body_frame(tmp_path):
    """MuJoCo's compiler marks an inertial frame within 1e-6 of the body's, component by
    component, as the body's own (``body_sameframe``) and ``mj_kinematics`` drops the
    offset and turn that ``body_ipos``/``body_iquat`` still hold; the tree reads the
    model as compiled (``tree.inertial_frames``). Found by the property: reading the
    7.2e-8 turn put M off by 2.2e-8 relative (FAILED); the two are now alike to roundoff."""
    path = tree_file(tmp_path, """<joint name="b0_ball0" type="ball"/>
      <inertial pos="0 0 0" mass="1" diaginertia="2 2 2"/>
      <body name="b1" pos="0 0 1">
        <inertial pos="0 0 0" mass="1" quat="1 0 0 7.19755081689e-08" diaginertia="1.25 2 1.25"/>
      </body>""")
    model = mujoco.MjModel.from_xml_path(path)
    assert model.body_sameframe[2] == mujoco.mjtSameFrame.mjSAMEFRAME_BODY
    assert model.body_iquat[2, 3] > 1e-8  # the turn MuJoCo drops is still in the model
    assert crosscheck_file(path, states=3, seed=0)["passed"] is True


def tiny_beside_its_terms(model) -> bool:
    """Whether MuJoCo's M is below 1e-6 of the m d^2 it forms it from (d a body's mass
    centre's distance from its tree's centre of mass, ``subtree_com``)."""
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    d = data.xipos - data.subtree_com[model.body_rootid]
    return np.abs(M).max() < 1e-6 * np.max(model.body_mass * np.sum(d * d, axis=1))


def test_a_hinge_through_the_centre_of_a_body_at_the_inertia_floor(tmp_path):
    """Found by the property: M = 2e-13 formed from m d^2 = 0.014 (``numeric.formed_from``);
    max|dM| / max|M| read MuJoCo's roundoff (4.4e-18) as 8.6e-6, FAILED; the scale with
    the terms' size reads it as 1e-16."""
    path = tree_file(tmp_path, """<inertial pos="0 0 0" mass="9" diaginertia="1 2 2"/>
      <body name="b1" pos="0 0 0.8">
        <inertial pos="0 0 0" mass="8" diaginertia="7 9 11"/>
      </body>
      <body name="b3" pos="0.05 0 0">
        <joint name="b3_hinge0" type="hinge" axis="1 0 1"/>
        <inertial pos="0 0 0" mass="0.1" diaginertia="2e-13 2e-13 2e-13"/>
      </body>""")
    assert tiny_beside_its_terms(mujoco.MjModel.from_xml_path(path))
    assert crosscheck_file(path, states=3, seed=0)["passed"] is True


def test_a_hinge_through_the_centre_of_a_body_far_from_its_tree_centre(tmp_path):
    """The bias vanishes identically (an isotropic body turning about its mass centre),
    and MuJoCo forms its gravity terms m g d about the tree's centre of mass, 9 m away:
    with a bias scale of max|C q'| + max|G| + max|M| max|q'|^2 alone (= 1e-4 |q'|^2)
    their roundoff read as 4.2e-8, FAILED; with m |g| d in the scale, 7e-17."""
    path = tree_file(tmp_path, """<inertial pos="0 0 0" mass="9" diaginertia="1 2 2"/>
      <body name="b1" pos="10 0 0">
        <joint name="b1_hinge0" type="hinge" axis="1 1 1"/>
        <inertial pos="0 0 0" mass="1" diaginertia="1e-4 1e-4 1e-4"/>
      </body>""")
    doc = crosscheck_file(path, states=10, seed=0)
    assert doc["path"] == "numeric" and doc["passed"] is True, doc


def test_a_planar_file_whose_bias_vanishes(tmp_path):
    """Found by the property: one hinge through its body's mass centre, C q' and G both
    0, and MuJoCo's bias exactly 0: the planar bias error was 0/0, None and FAILED; a
    vanishing bias matched exactly is agreement (``crosscheck.relative``)."""
    path = tree_file(tmp_path, """<inertial pos="0 0 0" mass="1" diaginertia="2 2 2"/>
      <body name="b1" pos="0 0 1" quat="0.707106781187 0 0.707106781187 0">
        <joint name="b1_hinge0" type="hinge" axis="0 0 1"/>
        <inertial pos="0 0 0" mass="1" diaginertia="2 2 2"/>
      </body>""")
    doc = crosscheck_file(path, states=3, seed=0)
    assert doc["path"] == "planar" and doc["passed"] is True, doc
    assert isinstance(doc["bias_rel_err"], float), doc  # measured 0.0: MuJoCo's is 0 too


def test_a_planar_file_below_the_inertia_floor_goes_to_the_numeric_path(tmp_path):
    """The planar reader takes the file but its description bounds an inertia to
    [1e-9, 1e15] kg m^2 (one that is not negligible, above 1e-11 of its m size^2): the
    description's refusal sends the file to the numeric path, as the reader's own do (it
    was an InputError, exit 2)."""
    path = tree_file(tmp_path, """<inertial pos="0 0 0" mass="1" diaginertia="2 2 2"/>
      <body name="b1" pos="0 0 1">
        <joint name="b1_hinge0" type="hinge" axis="0 1 0"/>
        <inertial pos="0 0 -0.5" mass="1" diaginertia="2e-10 2e-10 2e-10"/>
      </body>""")
    doc = crosscheck_file(path, states=3, seed=0)
    assert doc["path"] == "numeric" and doc["passed"] is True, doc
    assert "must be 0 or of magnitude in [1e-09, 1e+15] kg m^2" in doc["planar_refusal"]


@draws(100)
@given(xml=trees(), seed=SEEDS)
def test_every_random_tree_crosschecks_or_is_refused_with_a_reason(xml, seed, tmp_path):
    crosschecks_or_is_refused(written(tmp_path, xml), seed)


@pytest.mark.slow
@draws(1000)
@given(xml=trees(), seed=SEEDS)
def test_many_random_trees_crosscheck_or_are_refused_with_a_reason(xml, seed, tmp_path):
    crosschecks_or_is_refused(written(tmp_path, xml), seed)


# ---- (d) the command line ----------------------------------------------------------------
@draws(20)
@given(xml=trees(), seed=SEEDS)
def test_crosscheck_of_a_random_tree_on_the_command_line(xml, seed, tmp_path):
    """Exit 0 (or 2 with one line), never a FAILED document (exit 1)."""
    path = written(tmp_path, xml)
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        code = main(["crosscheck", "--mjcf", path, "--states", "3", "--seed", str(seed),
                     "--json"])
    text = err.getvalue()
    event(f"exit {code}")
    assert "Traceback" not in text, (path, text)
    assert text.strip().count("\n") == 0, (path, text)  # one line at most
    assert code in (0, 2), (path, code, text)
    assert code == 2 or json.loads(out.getvalue())["passed"] is True, path
