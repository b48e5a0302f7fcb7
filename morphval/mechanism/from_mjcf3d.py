"""An MJCF file that leaves the plane read into a spatial description, so that ``morphval
derive --mjcf FILE --grow P`` finds its limits (``from_mjcf.describe``: the planar reader
first, this one where it refuses the file).

The compiled model (``MjModel.from_xml_path``, resolved as MuJoCo resolves it) is read at
qpos0 (MuJoCo's ``mj_kinematics``) into the spatial description's frames (``description``:
a body's x its along, z its across, placed by its first joint's ``at`` in its parent's
x-z plane and turned by that hinge's ``zero`` about the parent's -y, then turned or moved
by each of its joints about or along its axis, in the parent's frame):

* **Bodies.** Every body carries joints (a welded body is refused: its mass and frame
  would have to merge into its parent's, which only the planar reader does). Its
  offset in its parent's frame, R_p^T (x_b - x_p), must lie in the parent's x-z plane:
  (``L_<body>``, ``H_<body>``) along and across, so that any body offset is a length
  parameter ``--grow`` may take; a root body's is world numbers (it shifts V by a
  constant). Its orientation against its parent's, R_p^T R_b, must be a turn R(z)
  about -y, ``zero`` z, and none where its first joint is a slide.
* **Joints** at the body's origin (``jnt_pos`` 0), with ``ref`` 0 (qpos0 is the drawn
  configuration): a hinge turns by +q about, a slide moves along, the axis R(z) b in the
  parent's frame for MuJoCo's axis b in the body's (``spatial.axis_in_body``'s
  inverse), a number; ``d_<joint>``, ``a_<joint>`` as the planar reader's, and a spring
  ``k_<joint>`` toward ``springref`` (``qpos_spring``).
* **Inertia.** The mass ``m_<body>`` at (``Lc_<body>``, ``Hc_<body>``), which must lie in
  the body's x-z plane, and the six components of the centroidal tensor in the body's
  frame, R_i diag(``body_inertia``) R_i^T with R_i the principal axes (``body_iquat``):
  ``I_<body>_xx`` ... ``I_<body>_yz`` (MuJoCo's ``fullinertia`` order); a component
  within 1e-12 of the largest moment is the frames' rounding and reads 0; principal
  moments all below ``POINT`` (1e-9 kg m^2, MuJoCo's floor for a point mass is
  mjMINVAL-sized) read as a point mass's (inertia 0).
* **Actuators, options, refusals** as the planar reader's (gain-only motors on one
  joint; equalities, tendons, flexes, plugins, fluid forces, frictionloss refused), and
  free and ball joints, which the description does not hold.

The link's length is its first child's offset along (``L_<body>``), so that the tip a
lever carries is where that child hangs.
"""
from __future__ import annotations

import math
import re

import mujoco
import numpy as np

from ..errors import InputError
from .description import WORLD, Actuator, Hinge, Link, Mechanism, Parameter, Slide
from .from_mjcf import (ROUNDING, _HINGE, _OBJ, _OFF, _SLIDE, _angle, _identifiers, _label,
                        _off, _refuse_actuator, _refuse_elements, _round)

#: principal moments all below this (kg m^2) are a point mass's floor, read as 0
POINT = 1e-9
#: the largest |R_p^T R_b - R(z)| entry, y offset or y of a mass centre (relative to the
#: model's size) read as none: the frames' rounding (cos(pi/2) = 6e-17)
TOLERANCE = 1e-9
#: MuJoCo's fullinertia order and the tensor entries they are
_COMPONENTS = (("xx", 0, 0), ("yy", 1, 1), ("zz", 2, 2), ("xy", 0, 1), ("xz", 0, 2),
               ("yz", 1, 2))


def read(model, name: str | None = None) -> Mechanism:
    """The spatial description of a compiled ``model`` (module docstring); InputError
    naming the first element it cannot describe."""
    _refuse_elements(model)
    for i in range(model.nu):
        _refuse_actuator(model, i)
    return _Reader(model).mechanism(name)


def turn(z: float) -> np.ndarray:
    """R(z): the turn by z about -y (``description``'s ``zero``)."""
    c, s = math.cos(z), math.sin(z)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


class _Reader:
    """One compiled model at qpos0, read into a spatial Mechanism (module docstring)."""

    def __init__(self, model):
        self.model, self.data = model, mujoco.MjData(model)
        mujoco.mj_kinematics(model, self.data)
        self.joints = _identifiers(model, _OBJ.mjOBJ_JOINT, model.njnt, "joint")
        self.bodies = _identifiers(model, _OBJ.mjOBJ_BODY, model.nbody, "body")
        self.bodies[0] = WORLD
        self.actuators = _identifiers(model, _OBJ.mjOBJ_ACTUATOR, model.nu, "actuator")
        size = max([np.linalg.norm(x) for x in self.data.xpos] + [1e-300])
        self.tiny = ROUNDING * size
        self.parameters, self.zeros = [], {0: 0.0}

    def value(self, name: str, unit: str, x: float, doc: str, tiny: float = 0.0):
        """x as a parameter: 0 where negligible, else ``name`` (or ``-name``) of default |x|."""
        if abs(x) <= tiny:
            return 0.0
        self.parameters.append(Parameter(name, unit, _round(abs(x)), doc=doc))
        return name if x > 0 else f"-{name}"

    def relative(self, b: int) -> tuple:
        """(offset, orientation) of body b in its parent's frame at qpos0."""
        d, p = self.data, self.model.body_parentid[b]
        R = d.xmat[p].reshape(3, 3)
        return R.T @ (d.xpos[b] - d.xpos[p]), R.T @ d.xmat[b].reshape(3, 3)

    def mechanism(self, name: str | None) -> Mechanism:
        m = self.model
        for b in range(1, m.nbody):
            if not m.body_jntnum[b]:
                raise InputError(_label(m, _OBJ.mjOBJ_BODY, "body", b),
                                 "has no joint: a welded body is merged only in the plane")
        bodies, joints = [], []
        for b in range(1, m.nbody):
            zero = self.zero(b)
            first = m.body_jntadr[b]
            for j in range(first, first + m.body_jntnum[b]):
                joints.append(self.joint(j, b, zero, j == first))
            bodies.append(self.link(b))
        g = np.asarray(m.opt.gravity, float)
        if _off(m, _OFF.mjDSBL_GRAVITY) or np.linalg.norm(g[:2]) > TOLERANCE * np.linalg.norm(g) \
                or g[2] >= 0:
            raise InputError("option: gravity", f"{g.tolist()} must point down the world's -z "
                             "(the spatial description's gravity)")
        gravity = self.value("g", "m/s^2", float(-g[2]), "acceleration of gravity")
        actuators = [self.actuator(i) for i in range(m.nu)]
        model_name = m.names.split(b"\0", 1)[0].decode() or "model"
        return Mechanism(name or re.sub(r"\W|^(?=\d)", "_", model_name) + "_mjcf",
                         parameters=tuple(self.parameters), bodies=tuple(bodies),
                         joints=tuple(joints), actuators=tuple(actuators), gravity=gravity,
                         title=f"{model_name} (MJCF, spatial)")

    def zero(self, b: int) -> float:
        """Body b's turn about its parent's -y (InputError where it is not one)."""
        m, w = self.model, _label(self.model, _OBJ.mjOBJ_BODY, "body", b)
        _, R = self.relative(b)
        z = math.atan2(R[2, 0], R[0, 0])
        if np.max(np.abs(R - turn(z))) > TOLERANCE:
            raise InputError(w, "is turned against its parent other than about its y axis: "
                             "the spatial description turns a body by its hinge's zero only")
        if abs(z) > TOLERANCE and m.jnt_type[m.body_jntadr[b]] != _HINGE:
            raise InputError(w, "is turned against its parent but its first joint is no hinge")
        self.zeros[b] = z
        return z

    def joint(self, j: int, b: int, zero: float, first: bool):
        m, w = self.model, _label(self.model, _OBJ.mjOBJ_JOINT, "joint", j)
        kind = mujoco.mjtJoint(m.jnt_type[j])
        if kind not in (_HINGE, _SLIDE):
            raise InputError(w, f"is a {kind.name[6:].lower()} joint: the description holds "
                             "hinges and slides")
        if np.any(np.abs(m.jnt_pos[j]) > self.tiny):
            raise InputError(w, "is not at its body's origin (jnt_pos): the description's "
                             "joints turn a body about its origin")
        if m.qpos0[m.jnt_qposadr[j]]:
            raise InputError(w, "has a nonzero ref: the spatial reader reads the drawn "
                             "configuration as q = 0")
        d, name, hinge = m.jnt_dofadr[j], self.joints[j], kind == _HINGE
        if m.dof_frictionloss[d] and not _off(m, _OFF.mjDSBL_FRICTIONLOSS):
            raise InputError(w, f"has frictionloss {m.dof_frictionloss[d]:g}: dry friction "
                             "is not in the description")
        axis = turn(zero) @ (m.jnt_axis[j] / np.linalg.norm(m.jnt_axis[j]))
        options = dict(
            axis=tuple(0.0 if abs(a) <= TOLERANCE else _round(a) for a in axis),
            damping=self.value(f"d_{name}", "N m s" if hinge else "N s/m",
                               0.0 if _off(m, _OFF.mjDSBL_DAMPER) else m.dof_damping[d],
                               f"viscous damping of joint {name!r}"),
            armature=self.value(f"a_{name}", "kg m^2" if hinge else "kg", m.dof_armature[d],
                                f"armature (rotor inertia) of joint {name!r}"))
        if not _off(m, _OFF.mjDSBL_SPRING) and m.jnt_stiffness[j]:
            options.update(
                stiffness=self.value(f"k_{name}", "N m" if hinge else "N/m",
                                     m.jnt_stiffness[j], f"stiffness of joint {name!r}"),
                springref=_round(m.qpos_spring[m.jnt_qposadr[j]]))
        if m.jnt_limited[j]:
            options["range"] = tuple(float(x) for x in m.jnt_range[j])
        parent, child = self.bodies[m.body_parentid[b]], self.bodies[b]
        if first:
            options["at"] = self.offset(b)
            if hinge:
                options["zero"] = _angle(zero)
        return (Hinge if hinge else Slide)(name, parent, child, **options)

    def offset(self, b: int):
        """Body b's origin in its parent's frame as (along, across): world numbers for a
        root body, ``L_<body>``, ``H_<body>`` parameters on a body."""
        r, _ = self.relative(b)
        w = _label(self.model, _OBJ.mjOBJ_BODY, "body", b)
        if abs(r[1]) > max(self.tiny, TOLERANCE):
            raise InputError(w, f"sits {r[1]:.3g} m off its parent's x-z plane: the "
                             "description places a body along and across its parent")
        if self.model.body_parentid[b] == 0:
            return tuple(0.0 if abs(v) <= self.tiny else _round(v) for v in (r[0], r[2]))
        name = self.bodies[b]
        return (self.value(f"L_{name}", "m", r[0], f"offset of {name!r} along its parent",
                           self.tiny),
                self.value(f"H_{name}", "m", r[2], f"offset of {name!r} across its parent",
                           self.tiny))

    def link(self, b: int) -> Link:
        """Body b as a Link: its mass centre, full tensor, and its first child's offset
        along as its length."""
        m, name = self.model, self.bodies[b]
        w = _label(m, _OBJ.mjOBJ_BODY, "body", b)
        c = m.body_ipos[b]
        if abs(c[1]) > max(self.tiny, TOLERANCE):
            raise InputError(w, f"has its mass centre {c[1]:.3g} m off its x-z plane: the "
                             "description's com is along and across")
        com = (self.value(f"Lc_{name}", "m", c[0], f"mass centre of {name!r} along", self.tiny),
               self.value(f"Hc_{name}", "m", c[2], f"mass centre of {name!r} across", self.tiny))
        kids = [k for k in range(b + 1, m.nbody) if m.body_parentid[k] == b]
        along = self.relative(kids[0])[0][0] if kids else 0.0
        # the parameter the first child's ``at`` names (its joint makes it)
        length = f"L_{self.bodies[kids[0]]}" if along > self.tiny else 0.0
        return Link(name, length=length,
                    mass=self.value(f"m_{name}", "kg", m.body_mass[b], f"mass of body {name!r}"),
                    com=com, inertia=self.tensor(b))

    def tensor(self, b: int):
        """The centroidal tensor's six components in the body's frame (module docstring)."""
        m, name = self.model, self.bodies[b]
        moments = np.asarray(m.body_inertia[b], float)
        if moments.max() < POINT:
            return 0.0
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, m.body_iquat[b])
        R = R.reshape(3, 3)
        full = R @ np.diag(moments) @ R.T
        tiny = ROUNDING * moments.max()
        return tuple(self.value(f"I_{name}_{k}", "kg m^2", full[i, j],
                                f"centroidal inertia {k} of {name!r}", tiny)
                     for k, i, j in _COMPONENTS)

    def actuator(self, i: int) -> Actuator:
        m, name = self.model, self.actuators[i]
        gear = m.actuator_gear[i, 0] * m.actuator_gainprm[i, 0]
        return Actuator(name, self.joints[m.actuator_trnid[i, 0]],
                        gear=self.value(f"gear_{name}", "dimensionless", gear,
                                        f"force per unit control of actuator {name!r}"))
