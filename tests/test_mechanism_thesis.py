"""The thesis's seven systems, and four more, as descriptions (``mechanism.examples``).

(a) each thesis description has its system's parameters (names, units, defaults,
bounds), coordinates and inputs, and its derived full form is the system's:
symbolically (sympy simplifies every difference to zero; C only through C q') against
both the hand-written ``equations("full", symbolic=True)`` and the system's
``lagrangian``, and numerically at random parameters and states; (b) the acrobot
description is the pendubot's arm driven at the elbow; (c) all eleven descriptions
agree with their generated MuJoCo models to 1e-9 (``crosscheck.check_system``) under
the model contract; (d) bad rolls and turntables are one-line InputErrors naming the
part.
"""
import dataclasses
import functools

import mujoco
import numpy as np
import pytest

from morphval import systems as S
from morphval.checks import derivation
from morphval.checks.crosscheck import MUJOCO_TOLERANCE, check_system
from morphval.errors import InputError
from morphval.mechanism import Hinge, Link, Mechanism, PointMass, Roll, Slide, as_system
from morphval.mechanism import examples
from morphval.mechanism.examples import ACROBOT, BALL_ARC, BALL_BEAM, EXAMPLES, ROTARY_PENDULUM
from morphval.mechanism.system import DescribedSystem
from morphval.systems import mjcf_util as mu
from morphval.systems.lagrange import coordinates

#: thesis system -> its parameters the description fixes (two_link: the point-mass link)
FIXED = {"two_link": {"Lc2": "L2", "I2": 0}}
#: thesis system -> its description, as each description declares (``restates``)
THESIS = {m.restates: m for m in EXAMPLES.values() if m.restates}


def test_each_thesis_system_is_restated_by_one_declared_description():
    """The fact lives on the description (``Mechanism.restates``, default ""), not in a table
    keyed by system name: every hand-written system is restated exactly once."""
    restated = [m.restates for m in EXAMPLES.values() if m.restates]
    written = [n for n, cls in S.SYSTEMS.items() if not issubclass(cls, DescribedSystem)]
    assert sorted(restated) == sorted(written) and len(set(restated)) == len(restated)
    assert dataclasses.replace(ACROBOT).restates == ""  # the default: it restates none
    tables = [n for n, v in vars(examples).items() if isinstance(v, dict) and n[0] != "_"]
    assert tables == ["EXAMPLES"]  # keyed by description name, built from the module


@functools.lru_cache(maxsize=None)
def system_class(name: str):
    """The System class of the description called ``name`` (built once per process)."""
    return as_system(EXAMPLES[name])


@pytest.fixture
def registered():
    """All eleven described systems registered, ``SYSTEMS`` restored afterwards."""
    saved = dict(S.SYSTEMS)
    for name in EXAMPLES:
        S.register(system_class(name))
    yield
    S.SYSTEMS.clear()
    S.SYSTEMS.update(saved)


def _forms(e, q, qd) -> dict:
    return {"M": e.mass_matrix(q), "Cqd+G": e.bias(q, qd), "G": e.gravity(q), "B": e.input_matrix()}


def _assert_same(mine: dict, theirs: dict, swap: dict, what: str) -> None:
    for key, value in theirs.items():
        assert derivation.is_zero(mine[key] - value.xreplace(swap)), f"{what}: {key}"


# ---- (a) the thesis's systems --------------------------------------------
@pytest.mark.parametrize("thesis", list(THESIS))
def test_parameters_coordinates_and_inputs_are_the_thesis(thesis):
    ref, mech = S.SYSTEMS[thesis], THESIS[thesis]
    mine, defaults = {p.name: p for p in mech.parameters}, ref.Params()
    assert set(mine) == set(ref.Params.names()) - set(FIXED.get(thesis, {}))
    for f in dataclasses.fields(ref.Params):  # a derived default (Lc2 = L2) by its value
        if f.name in mine:
            p, meta = mine[f.name], f.metadata
            assert (p.unit, p.default, p.minimum, p.inclusive) == \
                (meta["unit"], getattr(defaults, f.name), meta["minimum"], meta["inclusive"]), f.name
    assert (mech.coordinates, mech.inputs) == (ref.coordinates, ref.inputs)


@pytest.mark.parametrize("thesis", list(THESIS))
def test_full_form_is_the_thesis_symbolically(thesis):
    """Equal to the hand-written M, C q' + G, G, B and to the system's lagrangian."""
    ref, cls = S.SYSTEMS[thesis], system_class(THESIS[thesis].name)
    p = ref.Params.symbols()
    swap = {getattr(p, k): THESIS[thesis].expression(v) for k, v in FIXED.get(thesis, {}).items()}
    q, qd = coordinates(*ref.coordinates)
    mine = _forms(cls().equations(symbolic=True), q, qd)
    _assert_same(mine, _forms(ref().equations("full", symbolic=True), q, qd), swap, "hand-written")
    lag = derivation.derive(ref)
    lagrange = {"M": lag.mass_matrix, "Cqd+G": lag.bias, "G": lag.gravity, "B": lag.B}
    _assert_same(mine, lagrange, swap, "lagrangian")


def _worst(mine, theirs, ref, states: int, rng) -> float:
    """The largest relative difference of M and of C q' + G at random states; B exactly."""
    worst = 0.0
    for _ in range(states):
        q, qd = ref.random_state(rng)
        M, b = theirs.mass_matrix(q), theirs.bias(q, qd)
        worst = max(worst, np.max(np.abs(mine.mass_matrix(q) - M)) / np.max(np.abs(M)),
                    np.max(np.abs(mine.bias(q, qd) - b)) / np.max(np.abs(b)))
    assert np.array_equal(mine.input_matrix(), theirs.input_matrix())
    return worst


@pytest.mark.parametrize("thesis", list(THESIS))
def test_full_form_is_the_thesis_numerically(thesis, rng):
    ref, cls = S.SYSTEMS[thesis], system_class(THESIS[thesis].name)
    sets = [ref.Params.sample(rng) for _ in range(4)]
    if thesis not in FIXED:  # the pendubot's distributed second link too
        sets += ref().extra_parameter_sets()
    worst = 0.0
    for params in sets:
        mine = cls(**{k: v for k, v in params.asdict().items() if k in cls.Params.names()})
        worst = max(worst, _worst(mine.equations(), ref(params).equations(), ref(params), 25, rng))
    assert worst < 1e-13


# ---- (b) the acrobot ------------------------------------------------------
def test_acrobot_is_the_pendubot_driven_at_the_elbow(rng):
    """The acrobot is the pendubot's arm (eqs 5.1.13-5.1.15) with the elbow torque alone:
    B = [0, 1]^T, since q2 is relative and the torque's virtual work is u dq2."""
    import sympy as sp

    ref, cls = S.SYSTEMS["pendubot"], system_class(ACROBOT.name)
    assert (ACROBOT.coordinates, ACROBOT.inputs) == (ref.coordinates, ref.inputs)
    assert {p.name for p in ACROBOT.parameters} == set(ref.Params.names())
    q, qd = coordinates(*ref.coordinates)
    theirs = _forms(ref().equations("full", symbolic=True), q, qd)
    theirs["B"] = sp.Matrix([[0], [1]])
    _assert_same(_forms(cls().equations(symbolic=True), q, qd), theirs, {}, "acrobot")


# ---- (c) MuJoCo -------------------------------------------------------------
@pytest.mark.parametrize("name", list(EXAMPLES))
def test_mujoco_agrees_with_description(registered, name):
    result = check_system(name, states=50, n_random=3, seed=2)
    assert result.mass_matrix_rel_err <= MUJOCO_TOLERANCE, result
    assert result.bias_rel_err <= MUJOCO_TOLERANCE, result
    assert result.input_map_err == 0, result


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_model_contract(name, rng):
    """qpos[:n] = q; a rolling ball's spin is the one further joint, tied to its roll."""
    cls, mech = system_class(name), EXAMPLES[name]
    model = mu.compile_model(cls(cls.Params.sample(rng)).mjcf())
    n = len(mech.coordinates)
    spins = [j for j in mech.joints if isinstance(j, Roll)]
    names = [model.joint(i).name for i in range(model.njnt)]
    assert names == list(mech.coordinates) + [j.spin_joint for j in spins]
    assert model.neq == len(spins)
    for i, j in enumerate(spins):
        assert model.eq_type[i] == mujoco.mjtEq.mjEQ_JOINT
        tied = (model.eq_obj1id[i], model.eq_obj2id[i])
        assert tied == (n + i, mech.coordinates.index(j.coordinate))
    assert [model.actuator(i).name for i in range(model.nu)] == list(mech.inputs)


def test_rolling_ties_are_the_thesis_models():
    """The spin ties of eqs 3.1.15 and 3.2.16, as BallBeam.mjcf and BallArc.mjcf write them."""
    for thesis, mech in (("ball_beam", BALL_BEAM), ("ball_arc", BALL_ARC)):
        ref = S.SYSTEMS[thesis]()
        theirs = mu.compile_model(ref.mjcf("joint"))
        mine = mu.compile_model(system_class(mech.name)(**ref.params.asdict()).mjcf())
        assert np.array_equal(mine.eq_data[0][:5], theirs.eq_data[0][:5])


def test_turntable_builds_the_thesis_model():
    """The pendulum's hinge axis is minus the arm's direction, as RotaryPendulum.mjcf has it."""
    ref = S.SYSTEMS["rotary_pendulum"]()
    models = [mu.compile_model(m) for m in
              (ref.mjcf(), system_class(ROTARY_PENDULUM.name)(**ref.params.asdict()).mjcf())]
    data = [mujoco.MjData(m) for m in models]
    for q in ((0.0, 0.0), (0.7, -0.4), (2.5, 1.9)):
        for m, d in zip(models, data):
            d.qpos[:] = q
            mujoco.mj_kinematics(m, d)
        theirs, mine = (d.xaxis[m.joint("theta").id] for m, d in zip(models, data))
        assert np.allclose(mine, theirs, atol=1e-15)
        assert np.allclose(data[0].body("pole").xpos, data[1].body("pole").xpos, atol=1e-15)


# ---- (d) bad rolls and turntables ---------------------------------------------
def _replace(mech: Mechanism, **changes) -> Mechanism:
    parts = {f.name: getattr(mech, f.name) for f in dataclasses.fields(mech)}
    return Mechanism(**{**parts, **changes})


def _changed(mech: Mechanism, index: int, **changes) -> Mechanism:
    """``mech`` with its joint ``index`` changed."""
    joints = list(mech.joints)
    joints[index] = dataclasses.replace(joints[index], **changes)
    return _replace(mech, joints=tuple(joints))


def _beam(**roll):
    return _changed(BALL_BEAM, 1, **roll)


def _arc(**roll):
    return _changed(BALL_ARC, 1, **roll)


def _rotary(**turntable):
    return _changed(ROTARY_PENDULUM, 0, **turntable)


def _beam_plus(body, joint):
    return _replace(BALL_BEAM, bodies=BALL_BEAM.bodies + (body,), joints=BALL_BEAM.joints + (joint,))


_BOB = PointMass("bob", "m")
_ARM, _POLE = ROTARY_PENDULUM.bodies
BAD = [
    (lambda: _beam(radius="m"), r"joint 'r': radius: must be a length"),
    (lambda: _beam(radius="-R_o"), r"joint 'r': radius: must be > 0"),
    (lambda: _beam(surface="J_B"), r"joint 'r': surface: must be a length"),
    (lambda: _beam(zero="down"), r"joint 'r': zero and sense apply to a circular track only"),
    (lambda: _beam(side="above"), r"joint 'r': side: must be one of outside, inside"),
    (lambda: _beam(armature="J_B"), r"joint 'r': armature: must be a mass"),
    (lambda: _arc(track="m"), r"joint 'phi': track: must be a length"),
    (lambda: _arc(track="R - 2*R"), r"joint 'phi': track: must be > 0"),
    (lambda: _arc(track="R_o/2", side="inside"),
     r"joint 'phi': track: a ball inside a circular track needs a track radius above"),
    (lambda: _arc(sense="clockwise"), r"joint 'phi': sense: must be one of ccw, cw"),
    (lambda: _arc(zero="R"), r"joint 'phi': zero: must be an angle"),
    (lambda: _arc(damping="m"), r"joint 'phi': damping: must be a hinge damping"),
    (lambda: _beam_plus(_BOB, Slide("p", "ball", "bob")),
     r"joint 'r': the rolling ball 'ball' must be a leaf, but joint 'p' hangs from it"),
    (lambda: _beam_plus(_BOB, Slide("p", "beam", "bob")),
     r"joint 'r': a roll must be the last joint .* at most one; joint 'p' follows it"),
    (lambda: _beam_plus(Link("ball2", 0, "m", 0, "J_B"), Roll("r2", "beam", "ball2", radius="R_o")),
     r"joint 'r': a roll must be the last joint"),
    (lambda: _beam(coordinate="ball_spin"),
     r"joint 'ball_spin': the ball's spin joint is named 'ball_spin'"),
    (lambda: _replace(ROTARY_PENDULUM, bodies=(PointMass("base", "m_a"), _ARM, _POLE),
                      joints=(Hinge("b", "world", "base"),
                              dataclasses.replace(ROTARY_PENDULUM.joints[0], parent="base"),
                              ROTARY_PENDULUM.joints[1])),
     r"joint 'phi': parent: a turntable turns about the world's vertical, so its parent must "
     r"be 'world', got 'base'"),
    (lambda: _replace(ROTARY_PENDULUM, bodies=(PointMass("arm", "m_a"), _POLE)),
     r"joint 'phi': child: a turntable carries an arm, a Link, got PointMass 'arm'"),
    (lambda: _rotary(sense="up"), r"joint 'phi': sense: must be one of ccw, cw"),
    (lambda: _rotary(zero="R"), r"joint 'phi': zero: must be an angle"),
    (lambda: _rotary(armature="m_a"), r"joint 'phi': armature: must be an inertia"),
]


@pytest.mark.parametrize("make, message", BAD, ids=[m for _, m in BAD])
def test_bad_roll_or_turntable_is_input_error(make, message):
    with pytest.raises(InputError, match=message) as err:
        make()
    assert "\n" not in str(err.value) and str(err.value).startswith("mechanism '")
