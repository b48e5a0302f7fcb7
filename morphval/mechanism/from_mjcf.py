"""An existing planar MJCF file read into a mechanism description, and checked on itself.

``read(path)`` compiles the file with MuJoCo (``MjModel.from_xml_path``, so
``<include>``s, defaults and inertias computed from geoms resolve exactly as
MuJoCo resolves them) and describes the compiled kinematic tree
(``description``: parameters, ``Link``s, ``Hinge``s and ``Slide``s,
``Actuator``s); ``file_system(path)`` is that description as a ``System`` whose
MuJoCo model is the file itself; ``planar_check(path)`` holds the derived
M, C q' + G and B against MuJoCo on that very file, and the model regenerated
from the description (``mechanism.mjcf.build``) against the file;
``crosscheck_file(path)`` runs it where this reader reads the file and, on every
file, the numeric tree against MuJoCo (``mechanism.numeric``), so that a file
refused here (a free joint, a spring, ...) is checked on the numeric path.

The compiled fields are MuJoCo's mjModel
(https://mujoco.readthedocs.io/en/stable/APIreference/APItypes.html#mjmodel),
the attributes they come from those of the XML reference
(https://mujoco.readthedocs.io/en/stable/XMLreference.html).

**Where everything is.** MuJoCo's forward kinematics (``mj_kinematics``) at the
reference configuration qpos0 gives, in world coordinates, each joint's anchor
``xanchor`` and axis ``xaxis`` (from ``body_pos``, ``body_quat``, ``jnt_pos``,
``jnt_axis``), each body's mass centre ``xipos`` (``body_ipos``) and principal
axes of inertia ``ximat`` (``body_iquat``). qpos0 holds each joint's ``ref``,
"the joint value corresponding to the initial model configuration" (XML
reference, body/joint): a hinge turns its body by q - ref about the anchor from
where the file draws it, a slide moves it by (q - ref) along its axis
(Computation chapter, https://mujoco.readthedocs.io/en/stable/computation/index.html).
Everything below is read from that one configuration.

**The plane.** All hinge axes must lie on one line (a normal n, up to sign),
slide axes and gravity must be perpendicular to it (to 1e-10, far below the
cross-check's 1e-9), and gravity nonzero. The description's Y (up) is
-gravity/|gravity|, its X (right) the world axis nearest the plane projected
into it (world x for dm_control's and morphval's x-z plane), and n = X x Y: a
hinge whose axis is +n turns counterclockwise (sense ``ccw``), -n clockwise
(``cw``). A point r maps to (X.r, Y.r); its component along n never moves and
enters no equation, so a body frame turned out of the plane is read as long as
its joint's axis stays on the normal (as in files converted from URDF, whose
frames put each hinge on a local z). So the axes are what is checked: a body
really rotated out of the plane shows as a hinge off the normal or a slide
along it, and is refused as such.

**Bodies.** Each body with a joint becomes a ``Link``. A body without one is
welded to its parent and is merged into its nearest jointed ancestor: masses
add, mass centres average by mass, and the inertias about the normal add by the
parallel-axis theorem, I = sum_k (I_k + m_k |c_k - c|^2), with
I_k = n.(R diag(``body_inertia``) R^T).n, R the principal axes; a massless
welded body adds nothing, one welded to the world is part of the world. A
body's description frame has its origin at its joint's anchor; a hinged body's
axis points to its first child's joint (so that child sits at the link's tip,
``L_<body>`` along), else to its mass centre, else along its parent's axis; a
slid body keeps its parent's axis (``description``), so its first child may
also lie ``H_<body>`` across. Further children sit at (``l_<joint>``,
``h_<joint>``), the mass centre at (``Lc_<body>``, ``Hc_<body>``); the mass is
``m_<body>``, the centroidal inertia about the normal ``I_<body>`` (0 where below
``NEGLIGIBLE_INERTIA`` of m size^2: a point mass's MuJoCo inertia).

**Joints.** A hinge's zero is the body's axis angle less its parent's, less
sense * ref, so that the description's q is MuJoCo's qpos exactly (the model
contract, qpos[:n] == q); a slide attaches at its anchor less ref along its
axis, in the direction of its axis. Damping ``d_<joint>`` is ``dof_damping``
(read as 0 where ``<flag damper="disable"/>``), armature ``a_<joint>``
``dof_armature``; a limited joint's ``jnt_range`` bounds its random states
(else the description's default range). Coordinates are the joint names in
MuJoCo's order.

**Actuators.** Only a gain-only actuator on one joint (``<motor>``, or
``<general>`` with gaintype fixed, biastype none, dyntype none): its force is
``gainprm[0]`` ctrl and its generalized force gear times that on its joint
(Computation chapter, actuation model), so ``gear_<actuator>`` is
``actuator_gear[0] * gainprm[0]``.

**Parameters.** Every nonzero number is a named ``Parameter``, positive, with
its SI pint unit and the file's value as default (a negative value is written
``-name``); a zero stays a literal 0, the file's structure (an undamped joint
has no damping to change). Angles (hinge zeros, slide directions) and the
world position of the root joints stay numbers: the angles are the tree's
shape, and the root's position shifts V by a constant and enters no equation.
An angle is written so that the equations read: within ``ANGLE_TOLERANCE``
(1e-12 rad) of a rational multiple of pi (denominator up to 360) it is that
multiple (``pi/2``, not 1.5707963267948918); within ``RESIDUE`` (1e-4 rad) of a
multiple of pi/12 it is the multiple plus the residue kept to 1e-12 rad (a file's
small tilt: Gymnasium's inverted double pendulum's gravity (1e-5, 0, -9.81) gives
``pi/2 + 1.019368e-06``, so that a right angle between two of its bodies is
exactly one and the tilt shows as a float); any other angle is a float
(``1.56912966167144``), never a long ratio.
Offsets below 1e-12 of the mechanism's size (and an inertia below 1e-12 of
the body's largest principal moment) are the rounding of the frames' rotations
(cos(pi/2) = 6e-17) and read as 0; values keep 15 significant digits
(0.49999999999999994 is the file's 0.5). Names are made identifiers (any other
character becomes ``_``; an unnamed joint is ``joint<i>``); the mechanism is
``<model>_mjcf``.

**Refused** with a one-line ``InputError`` naming the element: free and ball
joints, a body with more than one joint, hinge axes not parallel, a slide off
the plane, gravity zero, disabled or off the plane, joint stiffness (a spring
toward springref) unless springs are disabled, active frictionloss or equality
constraints, tendons, flexes, plugins, gravity compensation, fluid forces
(density, viscosity), actuators that are not gain-only on a joint, or that
carry actuator-side armature, damping or delay; a file MuJoCo cannot open or
compile (its message, on one line).

**Ignored**, as they do not change M, C q' + G or B: joint limits (a limit is
a constraint force, qfrc_constraint, in neither qfrc_bias nor qfrc_passive),
contacts and geoms (these count only through the masses and inertias MuJoCo
computed from them), control and force limits (they clip u, not B:
``sim.plant`` reads B with them lifted), sites, cameras, lights,
sensors, visuals, the integrator and the timestep.

``file_system``'s model is the file itself (``dm_control.mjcf.from_path``) at
the file's parameter values; at any other values it is the model regenerated
from the description (``mechanism.mjcf.build``, morphval's own options). Its
class is made at run time and cannot be pickled by name: a worker process must
call ``file_system(path)`` itself.
"""
from __future__ import annotations

import keyword
import math
import os
import re
import time
from fractions import Fraction

import mujoco
import numpy as np

from ..errors import InputError, integer, jsonable
from .description import WORLD, Actuator, Hinge, Link, Mechanism, Parameter, Slide

#: hinge axes parallel, slides and gravity perpendicular to the normal, to this
#: (unit vectors): a tilt below it changes M and the bias far below the 1e-9 bar
PLANAR_TOLERANCE = 1e-10
#: offsets below this fraction of the mechanism's size are rounding: read as 0
ROUNDING = 1e-12
#: an inertia below this fraction of its body's m size^2 (size: the mechanism's) changes M
#: by less than that, far below the 1e-9 bar: read as 0 (a point mass's MuJoCo inertia,
#: ``mjcf_util.point_inertia``: 1e-12 m L^2, or its 1e-14 kg m^2 floor, up to 1.1e-12 m L^2
#: on the thesis models, which the description's 1e-9 kg m^2 bound would refuse)
NEGLIGIBLE_INERTIA = 1e-11
#: an angle within this (rad) of a rational multiple of pi (denominator up to
#: ``PI_DENOMINATOR``) is that multiple, and a residue is kept to this grid: the frames'
#: rotations round at 1e-16 rad, and 1e-12 rad moves M and the bias by 1e-12 relative,
#: far below the cross-check's 1e-9
ANGLE_DIGITS = 12
ANGLE_TOLERANCE = 10.0 ** -ANGLE_DIGITS
#: the largest denominator of a multiple of pi an angle is read as: every whole and half
#: degree (pi/360) and the usual fractions (pi/2, pi/3, pi/12)
PI_DENOMINATOR = 360
#: an angle within this (rad) of a multiple of pi/12 (but not within
#: ``ANGLE_TOLERANCE``) is that multiple plus its residue, written apart (``pi/2 +
#: 1.019368e-06``): a file's small tilt, such as Gymnasium's inverted double pendulum's
#: gravity of (1e-5, 0, -9.81); other angles are plain numbers
RESIDUE = 1e-4

_HINGE, _SLIDE = mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE
_OBJ = mujoco.mjtObj
_OFF = mujoco.mjtDisableBit


def read(source, name: str | None = None) -> Mechanism:
    """The planar mechanism an MJCF file (a path, or a compiled ``mujoco.MjModel``)
    describes (module docstring); InputError for anything it cannot describe."""
    model = _compile(source)
    _refuse(model)
    return _Reader(model).mechanism(name)


def describe(source, name: str | None = None) -> Mechanism:
    """The description of an MJCF file (a path or a compiled model): the planar one
    (``read``), else, where the planar reader refuses it, the spatial one
    (``from_mjcf3d.read``); an InputError with both reasons where neither reads it."""
    from . import from_mjcf3d

    model = _compile(source)
    try:
        return read(model, name)
    except InputError as planar:
        try:
            return from_mjcf3d.read(model, name)
        except InputError as spatial:
            raise InputError(planar.name, f"{planar.message}; read in 3-D: {spatial}") from None


def file_system(path) -> type:
    """``as_system(read(path))`` whose ``mjcf`` is the file itself at the file's
    parameter values, the regenerated model at any others (module docstring)."""
    from .system import as_system

    path = mjcf_path(path)
    cls = as_system(read(path))
    _pymjcf(path)  # PyMJCF must read the file too (its schema may lag MuJoCo's)
    cls.source, cls.mjcf = path, _file_mjcf
    return cls


def crosscheck_file(path, *, states: int = 100, seed: int = 0) -> dict:
    """The file checked at ``states`` seeded random states, on the planar path where the
    planar reader reads it, else on the numeric path (``numeric.check``: our rigid-body
    tree against MuJoCo). A JSON-able dict with ``file``, ``path`` ("planar" or
    "numeric"), ``dofs``, ``states``, ``tolerance``, ``not_compared`` [reasons],
    ``seconds`` and ``passed`` (None where the file has no degrees of freedom: nothing
    to compare). The planar path keeps ``planar_check``'s keys and adds the tree's
    errors as ``numeric``; the numeric path has the tree's errors at the top
    (``mass_matrix_rel_err``, ``bias_rel_err``, ``spring_rel_err``, ``damper_rel_err``,
    ``input_map_err``) and ``planar_refusal``, the planar reader's reason or the
    description's (a value the reader takes but the description bounds, e.g. an inertia
    below its 1e-9 kg m^2 floor)."""
    from . import numeric

    start = time.perf_counter()
    states = integer("states", states, lo=1, hi=10_000)
    seed = integer("seed", seed, lo=0, hi=2 ** 32 - 1)
    model = _compile(path)
    tree = numeric.check(model, states=states, seed=seed)
    try:
        read(model)
        doc = planar_check(path, states=states, seed=seed)
    except InputError as refusal:  # the reader's, or the description's (a ParameterError)
        doc = {"file": path, "path": "numeric", **tree, "planar_refusal": str(refusal)}
    else:
        doc.update(path="planar", dofs=tree["dofs"], not_compared=tree["not_compared"],
                   numeric={k: v for k, v in tree.items() if k.endswith("_err")})
        doc["passed"] = doc["passed"] and tree["passed"]
    doc["seconds"] = time.perf_counter() - start
    return jsonable(doc)


def planar_check(path, *, states: int = 100, seed: int = 0) -> dict:
    """The derived M, C q' + G (+ damping) and B against MuJoCo on the file at
    ``states`` seeded random states within the joint ranges, and the regenerated
    model against the file. A JSON-able dict: ``file``, ``system``, ``coordinates``,
    ``inputs``, ``parameters`` [{name, unit, value}], ``mass_matrix_rel_err`` and
    ``bias_rel_err`` (``crosscheck.mass_and_bias_errors``, worst over the states),
    ``input_map_err`` (largest |MuJoCo's B - B|), ``regenerated_rel_err`` (the
    regenerated model's M, bias and B against the file's, relative as those),
    ``tolerance`` (``crosscheck.MUJOCO_TOLERANCE``), ``states``, ``passed``."""
    from ..checks.crosscheck import MUJOCO_TOLERANCE, mass_and_bias_errors, worst
    from ..sim.plant import MujocoPlant
    from .system import DescribedSystem

    states = integer("states", states, lo=1, hi=10_000)
    rng = np.random.default_rng(integer("seed", seed, lo=0, hi=2 ** 32 - 1))
    cls = file_system(path)
    system = cls()
    regenerated = type(cls.__name__, (cls,), {"mjcf": DescribedSystem.mjcf})(system.params)
    file, rebuilt = MujocoPlant(system), MujocoPlant(regenerated)
    eom = system.equations("full")
    m_err = b_err = r_err = 0.0
    for _ in range(states):
        q, qd = system.random_state(rng)
        m, b = mass_and_bias_errors(system, file, q, qd, eom)
        m_err, b_err = worst(m_err, m), worst(b_err, b)
        r_err = worst(r_err, _model_difference(file, rebuilt, eom, q, qd))
    B = file.input_matrix()
    u_err = float(np.max(np.abs(B - eom.input_matrix()), initial=0.0))
    r_err = worst(r_err, np.max(np.abs(rebuilt.input_matrix() - B), initial=0.0)
                  / np.max(np.abs(B), initial=1.0))
    mech = cls.mechanism
    return jsonable({
        "file": path, "system": cls.name, "coordinates": list(cls.coordinates),
        "inputs": list(cls.inputs),
        "parameters": [{"name": p.name, "unit": p.unit, "value": p.default}
                       for p in mech.parameters],
        "mass_matrix_rel_err": m_err, "bias_rel_err": b_err, "input_map_err": u_err,
        "regenerated_rel_err": r_err, "tolerance": MUJOCO_TOLERANCE, "states": states,
        "passed": worst(m_err, b_err, u_err, r_err) <= MUJOCO_TOLERANCE})


# ---- the file ---------------------------------------------------------------
def mjcf_path(path) -> str:
    if not isinstance(path, (str, os.PathLike)):
        raise InputError("source", f"must be a path to an MJCF file or a mujoco.MjModel, "
                         f"got {type(path).__name__}")
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError(f"file {path}", "does not exist" if not os.path.exists(path)
                         else "is not a file")
    return path


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


def _compile(source) -> mujoco.MjModel:
    if isinstance(source, mujoco.MjModel):
        return source
    path = mjcf_path(source)
    try:
        return mujoco.MjModel.from_xml_path(path)
    except ValueError as exc:  # MuJoCo's parser and compiler name the element at fault
        raise InputError(f"file {path}", f"MuJoCo cannot compile it: {_one_line(exc)}") from None


def _pymjcf(path: str):
    from dm_control import mjcf

    try:
        return mjcf.from_path(path)
    except Exception as exc:  # PyMJCF raises its own schema errors, of several types
        raise InputError(f"file {path}", f"dm_control's PyMJCF cannot read it: "
                         f"{_one_line(exc)}") from None


def _file_mjcf(self, variant: str = "joint"):
    """The file itself (PyMJCF) at the file's parameter values, else the model
    regenerated from the description (``mechanism.mjcf.build``)."""
    from .system import DescribedSystem

    self.check_variant(variant)
    if self.params != self.Params():
        return DescribedSystem.mjcf(self, variant)
    return _pymjcf(self.source)


def _model_difference(file, rebuilt, eom, q, qd) -> float:
    """The regenerated model's M and bias against the file's, relative as in
    ``crosscheck.mass_and_bias_errors`` (bias scale max|C q'| + max|G|, the absolute
    difference where both are 0: ``crosscheck.relative``)."""
    from ..checks.crosscheck import relative

    M = file.mass_matrix(q)
    scale = np.max(np.abs(eom.coriolis_matrix(q, qd) @ qd)) + np.max(np.abs(eom.gravity(q)))
    return max(float(np.max(np.abs(rebuilt.mass_matrix(q) - M)) / np.max(np.abs(M))),
               float(relative(np.max(np.abs(rebuilt.bias(q, qd) - file.bias(q, qd))), scale)))


# ---- what cannot be described -------------------------------------------------
def _label(model, obj, kind: str, i: int) -> str:
    return f"{kind} {mujoco.mj_id2name(model, obj, i) or f'#{i}'!r}"


def _nonzero(model, field: str, i: int) -> bool:
    """Whether row i of an mjModel field is nonzero (False where this MuJoCo lacks it)."""
    values = getattr(model, field, None)
    return values is not None and bool(np.any(values[i]))


def _refuse(model) -> None:
    """InputError for the first element the description cannot hold (module docstring)."""
    for j in range(model.njnt):
        _refuse_joint(model, j)
    for b in range(1, model.nbody):
        _refuse_body(model, b)
    _refuse_elements(model)
    for i in range(model.nu):
        _refuse_actuator(model, i)


def _off(model, bit) -> bool:
    """Whether ``<flag>`` disables ``bit``; with constraints off, frictionloss and
    equalities are off too (they are constraints)."""
    flags = model.opt.disableflags
    constraint = bit in (_OFF.mjDSBL_FRICTIONLOSS, _OFF.mjDSBL_EQUALITY) \
        and flags & _OFF.mjDSBL_CONSTRAINT
    return bool(flags & bit or constraint)


def _refuse_joint(model, j: int) -> None:
    w, d = _label(model, _OBJ.mjOBJ_JOINT, "joint", j), model.jnt_dofadr[j]
    kind = mujoco.mjtJoint(model.jnt_type[j])
    if kind not in (_HINGE, _SLIDE):
        raise InputError(w, f"is a {kind.name[6:].lower()} joint: only hinges and slides "
                         "move in a plane")
    if (model.jnt_stiffness[j] or _nonzero(model, "jnt_stiffnesspoly", j)) \
            and not _off(model, _OFF.mjDSBL_SPRING):
        raise InputError(w, f"has stiffness {model.jnt_stiffness[j]:g} (a spring toward "
                         f"springref {model.qpos_spring[model.jnt_qposadr[j]]:g}): "
                         "springs are not in the description")
    if model.dof_frictionloss[d] and not _off(model, _OFF.mjDSBL_FRICTIONLOSS):
        raise InputError(w, f"has frictionloss {model.dof_frictionloss[d]:g}: dry friction "
                         "is not in the description")
    if _nonzero(model, "dof_dampingpoly", d):
        raise InputError(w, "has polynomial damping: only linear damping is described")


def _refuse_body(model, b: int) -> None:
    w = _label(model, _OBJ.mjOBJ_BODY, "body", b)
    if model.body_jntnum[b] > 1:
        raise InputError(w, f"has {model.body_jntnum[b]} joints: a described body has "
                         "one hinge or slide")
    if model.body_gravcomp[b]:
        raise InputError(w, "has gravity compensation (gravcomp): not in the description")


def _refuse_elements(model) -> None:
    """Equalities (where active), tendons, flexes, plugins and fluid forces."""
    counts = (("equality", 0 if _off(model, _OFF.mjDSBL_EQUALITY) else model.neq,
               _OBJ.mjOBJ_EQUALITY, "equality constraints are"),
              ("tendon", model.ntendon, _OBJ.mjOBJ_TENDON, "tendons are"),
              ("flex", model.nflex, _OBJ.mjOBJ_FLEX, "deformable flexes are"),
              ("plugin", model.nplugin, _OBJ.mjOBJ_PLUGIN, "engine plugins are"))
    for kind, count, obj, what in counts:
        if count:
            raise InputError(_label(model, obj, kind, 0), f"{what} not in the description")
    if model.opt.density or model.opt.viscosity:
        raise InputError("option", f"fluid forces (density {model.opt.density:g}, viscosity "
                         f"{model.opt.viscosity:g}) are not in the description")


def _refuse_actuator(model, i: int) -> None:
    w = _label(model, _OBJ.mjOBJ_ACTUATOR, "actuator", i)
    trn = mujoco.mjtTrn(model.actuator_trntype[i])
    if trn != mujoco.mjtTrn.mjTRN_JOINT:
        raise InputError(w, f"has a {trn.name[6:].lower()} transmission: only an actuator on "
                         "one joint is described")
    types = (mujoco.mjtDyn(model.actuator_dyntype[i]), mujoco.mjtGain(model.actuator_gaintype[i]),
             mujoco.mjtBias(model.actuator_biastype[i]))
    if types != (mujoco.mjtDyn.mjDYN_NONE, mujoco.mjtGain.mjGAIN_FIXED, mujoco.mjtBias.mjBIAS_NONE):
        raise InputError(w, f"is not gain-only (dyntype {types[0].name}, gaintype "
                         f"{types[1].name}, biastype {types[2].name}): only a motor's force, "
                         "gain * ctrl, is described")
    if any(_nonzero(model, f"actuator_{f}", i) for f in ("armature", "damping", "dampingpoly",
                                                          "delay")):
        raise InputError(w, "has actuator armature, damping or delay: not in the description")


# ---- the plane ----------------------------------------------------------------
def _unit(v) -> np.ndarray:
    return np.asarray(v, float) / np.linalg.norm(v)


def _plane(model, data) -> tuple:
    """(X, Y, n) in world coordinates, checked against every joint (module docstring)."""
    g = np.asarray(model.opt.gravity, float)
    if not np.any(g) or _off(model, _OFF.mjDSBL_GRAVITY):
        raise InputError("option: gravity", "is zero or disabled: the plane's up is "
                         "read from gravity")
    Y = -_unit(g)
    hinges = [data.xaxis[j] for j in range(model.njnt) if model.jnt_type[j] == _HINGE]
    crosses = [np.cross(Y, v) for v in [data.xaxis[j] for j in range(model.njnt)] + list(np.eye(3))]
    line = _unit(hinges[0] if hinges else next(c for c in crosses if np.linalg.norm(c) > 1e-6))
    if abs(line @ Y) > PLANAR_TOLERANCE:
        raise InputError("option: gravity", f"{g.tolist()} is not perpendicular to the hinge "
                         f"axes {np.round(line, 9).tolist()}: the mechanism does not swing in a "
                         "vertical plane")
    line = _unit(line - (line @ Y) * Y)
    inplane = [e - (e @ Y) * Y - (e @ line) * line for e in np.eye(3)]
    X = _unit(max(inplane, key=np.linalg.norm))
    n = np.cross(X, Y)
    for j in range(model.njnt):
        w = _label(model, _OBJ.mjOBJ_JOINT, "joint", j)
        axis = data.xaxis[j]
        if model.jnt_type[j] == _HINGE and np.linalg.norm(np.cross(axis, n)) > PLANAR_TOLERANCE:
            raise InputError(w, f"turns about {np.round(axis, 9).tolist()}, not parallel to the "
                             f"first hinge's {np.round(line, 9).tolist()}: the mechanism is not "
                             "planar")
        if model.jnt_type[j] == _SLIDE and abs(axis @ n) > PLANAR_TOLERANCE:
            raise InputError(w, f"slides along {np.round(axis, 9).tolist()}, off the plane "
                             f"(normal {np.round(n, 9).tolist()}): a slide must move within it")
    return X, Y, n


# ---- the description -----------------------------------------------------------
def _identifiers(model, obj, count: int, kind: str) -> list[str]:
    """Object names as unique Python identifiers (``kind<i>`` for an unnamed one)."""
    out = []
    for i in range(count):
        name = re.sub(r"\W|^(?=\d)", "_", mujoco.mj_id2name(model, obj, i) or f"{kind}{i}")
        out.append(f"{name}_{i}" if keyword.iskeyword(name) or name in out else name)
    return out


def _round(x: float) -> float:
    return float(f"{x:.15g}")


def _wrap(angle: float) -> float:
    return math.remainder(angle, 2 * math.pi)


def _pi_times(k: Fraction) -> str:
    """k pi as an expression: ``pi/2``, ``-3*pi/4``."""
    num = {1: "", -1: "-"}.get(k.numerator, f"{k.numerator}*")
    return f"{num}pi" + (f"/{k.denominator}" if k.denominator != 1 else "")


def _angle(angle: float):
    """An angle (rad, wrapped to [-pi, pi]) as the description writes it: 0, a rational
    multiple of pi, that multiple plus a residue, or a number (the constants above)."""
    x = _wrap(angle)
    k = Fraction(x / math.pi).limit_denominator(PI_DENOMINATOR)
    if abs(x - k * math.pi) <= ANGLE_TOLERANCE:
        return 0.0 if k == 0 else _pi_times(k)
    k = Fraction(round(x / math.pi * 12), 12)
    residue = round(x - k * math.pi, ANGLE_DIGITS)
    if abs(residue) > RESIDUE:
        return repr(_round(x))  # text: the equations show it as a float, not a long ratio
    if k == 0:
        return repr(residue)
    return f"{_pi_times(k)} {'+' if residue > 0 else '-'} {abs(residue)!r}"


class _Reader:
    """One compiled model at qpos0, read into a Mechanism (module docstring)."""

    def __init__(self, model):
        self.model, self.data = model, mujoco.MjData(model)
        mujoco.mj_kinematics(model, self.data)
        self.X, self.Y, self.n = _plane(model, self.data)
        self.joints = _identifiers(model, _OBJ.mjOBJ_JOINT, model.njnt, "joint")
        self.bodies = _identifiers(model, _OBJ.mjOBJ_BODY, model.nbody, "body")
        self.bodies[0] = WORLD
        self.actuators = _identifiers(model, _OBJ.mjOBJ_ACTUATOR, model.nu, "actuator")
        self.owner = [0] * model.nbody  # each body's nearest jointed ancestor (or itself)
        for b in range(1, model.nbody):
            self.owner[b] = b if model.body_jntnum[b] else self.owner[model.body_parentid[b]]
        moving = [b for b in range(model.nbody) if self.owner[b]]
        points = [self.point(self.data.xipos[b]) for b in moving] \
            + [self.point(a) for a in self.data.xanchor]
        self.tiny = ROUNDING * max((np.linalg.norm(p) for p in points), default=0.0)
        self.parameters = []

    # geometry in the plane, at qpos0
    def point(self, r) -> np.ndarray:
        return np.array([self.X @ r, self.Y @ r])

    def angle(self, v) -> float:
        return math.atan2(v[1], v[0])

    def attach(self, j: int) -> np.ndarray:
        """Where joint j's child sits at q = 0: the anchor, less ref along a slide."""
        a = self.point(self.data.xanchor[j])
        if self.model.jnt_type[j] == _SLIDE:
            a = a - self.model.qpos0[self.model.jnt_qposadr[j]] * self.point(self.data.xaxis[j])
        return a

    def inertial(self, body: int) -> tuple:
        """(mass, mass centre, inertia about the normal) of a jointed body and its welded ones."""
        m, d = self.model, self.data
        members = [k for k in range(1, m.nbody) if self.owner[k] == body and m.body_mass[k] > 0]
        masses = np.array([m.body_mass[k] for k in members])
        centres = np.array([self.point(d.xipos[k]) for k in members]).reshape(-1, 2)
        moments = [m.body_inertia[k] @ (self.n @ d.ximat[k].reshape(3, 3)) ** 2 for k in members]
        mass = float(masses.sum())
        centre = masses @ centres / mass if mass > 0 else self.point(d.xanchor[m.body_jntadr[body]])
        inertia = sum(moments) + masses @ np.sum((centres - centre) ** 2, axis=1)
        largest = max((m.body_inertia[k].max() for k in members), default=0.0)
        size = self.tiny / ROUNDING
        negligible = max(ROUNDING * largest, NEGLIGIBLE_INERTIA * mass * size ** 2)
        return mass, centre, (0.0 if inertia <= negligible else float(inertia))

    # parameters
    def value(self, name: str, unit: str, x: float, doc: str, tiny: float = 0.0):
        """x as a parameter: 0 where negligible, else ``name`` (or ``-name``) of default |x|."""
        if abs(x) <= tiny:
            return 0.0
        self.parameters.append(Parameter(name, unit, _round(abs(x)), doc=doc))
        return name if x > 0 else f"-{name}"

    def offset(self, names: tuple, r, frame: tuple, what: str) -> tuple:
        """Point r in a body's frame (origin, axis angle) as (along, across) parameters."""
        origin, phi = frame
        c, s = math.cos(phi), math.sin(phi)
        x, y = r - origin
        along, across = c * x + s * y, c * y - s * x
        return (self.value(names[0], "m", along, f"{what}, along the axis", self.tiny),
                self.value(names[1], "m", across, f"{what}, across the axis", self.tiny))

    # the tree
    def mechanism(self, name: str | None) -> Mechanism:
        m = self.model
        self.frames, self.children, self.tips = {0: (np.zeros(2), 0.0)}, {}, {}
        for j in range(m.njnt):
            self.children.setdefault(self.parent(j), []).append(j)
        bodies, joints = [], []
        for j in range(m.njnt):  # depth first: a parent's frame before its children's
            mass, centre, inertia = self.inertial(m.jnt_bodyid[j])
            self.frames[m.jnt_bodyid[j]] = self.frame(j, centre)
            joints.append(self.joint(j))
            bodies.append(self.link(m.jnt_bodyid[j], mass, centre, inertia))
        actuators = [self.actuator(i) for i in range(m.nu)]
        g = self.value("g", "m/s^2", float(np.linalg.norm(m.opt.gravity)),
                       "acceleration of gravity")
        model_name = m.names.split(b"\0", 1)[0].decode() or "model"  # names[0]: the model's
        return Mechanism(name or re.sub(r"\W|^(?=\d)", "_", model_name) + "_mjcf",
                         parameters=tuple(self.parameters), bodies=tuple(bodies),
                         joints=tuple(joints), actuators=tuple(actuators), gravity=g,
                         title=f"{model_name} (MJCF)")

    def parent(self, j: int) -> int:
        return self.owner[self.model.body_parentid[self.model.jnt_bodyid[j]]]

    def frame(self, j: int, centre) -> tuple:
        """The description frame of joint j's body at qpos0: (origin, axis angle)."""
        origin = self.point(self.data.xanchor[j])
        if self.model.jnt_type[j] == _HINGE:
            kids = self.children.get(self.model.jnt_bodyid[j], [])
            for target in [self.attach(k) for k in kids[:1]] + [centre]:
                if np.linalg.norm(target - origin) > self.tiny:
                    return origin, self.angle(target - origin)
        return origin, self.frames[self.parent(j)][1]

    def attachment(self, j: int) -> tuple:
        """Joint j's ``at``: world numbers for a root joint, parameters on a body."""
        p = self.parent(j)
        if p == 0:
            return tuple(0.0 if abs(v) <= self.tiny else _round(v) for v in self.attach(j))
        if j in self.tips:
            return self.tips[j]
        return self.offset((f"l_{self.joints[j]}", f"h_{self.joints[j]}"), self.attach(j),
                           self.frames[p], f"joint {self.joints[j]!r} on {self.bodies[p]!r}")

    def joint(self, j: int):
        m, p, b = self.model, self.parent(j), self.model.jnt_bodyid[j]
        name, d, hinge = self.joints[j], m.jnt_dofadr[j], m.jnt_type[j] == _HINGE
        damping = 0.0 if _off(m, _OFF.mjDSBL_DAMPER) else m.dof_damping[d]
        common = dict(
            at=self.attachment(j),
            damping=self.value(f"d_{name}", "N m s" if hinge else "N s/m", damping,
                               f"viscous damping of joint {name!r}"),
            armature=self.value(f"a_{name}", "kg m^2" if hinge else "kg", m.dof_armature[d],
                                f"armature (rotor inertia) of joint {name!r}"))
        if m.jnt_limited[j]:
            common["range"] = tuple(float(x) for x in m.jnt_range[j])
        phi_p = self.frames[p][1]
        if not hinge:
            direction = _angle(self.angle(self.point(self.data.xaxis[j])) - phi_p)
            return Slide(name, self.bodies[p], self.bodies[b], direction=direction, **common)
        sense = 1 if self.data.xaxis[j] @ self.n > 0 else -1
        zero = _angle(self.frames[b][1] - phi_p - sense * m.qpos0[m.jnt_qposadr[j]])
        return Hinge(name, self.bodies[p], self.bodies[b], zero=zero,
                     sense="ccw" if sense > 0 else "cw", **common)

    def link(self, b: int, mass, centre, inertia) -> Link:
        """Body b as a Link; its first child's attachment (the link's tip) goes to ``tips``."""
        name, kids = self.bodies[b], self.children.get(b, [])
        if kids:
            self.tips[kids[0]] = self.offset((f"L_{name}", f"H_{name}"), self.attach(kids[0]),
                                             self.frames[b], f"first child joint of {name!r}")
        com = self.offset((f"Lc_{name}", f"Hc_{name}"), centre, self.frames[b],
                          f"mass centre of {name!r} from its joint")
        tip = self.tips[kids[0]][0] if kids else 0.0
        return Link(name, length=f"L_{name}" if tip else f"Lc_{name}" if com[0] else 0.0,
                    mass=self.value(f"m_{name}", "kg", mass,
                                    f"mass of body {name!r} and its welded bodies"),
                    com=com,
                    inertia=self.value(f"I_{name}", "kg m^2", inertia, f"centroidal inertia of "
                                       f"{name!r} about the plane's normal"))

    def actuator(self, i: int) -> Actuator:
        m = self.model
        name = self.actuators[i]
        gear = m.actuator_gear[i, 0] * m.actuator_gainprm[i, 0]
        return Actuator(name, self.joints[m.actuator_trnid[i, 0]],
                        gear=self.value(f"gear_{name}", "dimensionless", gear,
                                        f"force per unit control of actuator {name!r}"))
