"""A declarative description of a multibody tree in a vertical plane (frozen dataclasses).

A ``Mechanism`` names its parameters (each a symbol with a pint unit), its
bodies (rigid ``Link``s and ``PointMass``es), the joints that join each body
to its parent (``Hinge`` about the plane's normal, ``Slide`` along a direction
in the plane; each joint names its coordinate) and the ``Actuator``s (each
drives one joint's coordinate, a force or torque in the coordinate's sense).

The plane is X right, Y up, gravity along -Y. Each body has a frame: an
origin at its joint and an axis, the direction it points in; the world's frame
is the origin with axis +X. A ``Link`` extends ``length`` along its axis with
its mass centre ``com`` along it; a ``PointMass`` sits at its origin. A joint
attaches its child at the point ``at`` of the parent's frame (distance along
its axis, or (along, across) with across counterclockwise of it; default the
parent link's tip, the origin of a point mass or of the world):

* ``Hinge``: the child's axis is the parent's turned by ``zero + q``
  (``sense="ccw"``) or ``zero - q`` (``"cw"``), ``zero`` an angle from the
  parent's axis or one of DIRECTIONS (``"down"``: -pi/2 from it);
* ``Slide``: the child keeps the parent's axis and moves q along ``direction``.

A joint may carry viscous ``damping`` (a generalized force -d q') and rotor
``armature`` (inertia added to its diagonal of M), as MuJoCo's joint
attributes of those names; an actuator may have a ``gear`` (its column of B
is gear times the joint's). A link's ``com`` is a distance along its axis or
(along, across).

Two joints leave the plain hinge and slide:

* ``Roll``: a ball (the child, a rigid body with its frame at the ball's
  centre) rolls without slip on a track fixed in the parent; the coordinate is
  the distance along a straight track or the angle about a circular track's
  centre, and the ball's orientation follows from rolling (thesis eqs 3.1.15,
  3.2.16). Its MuJoCo model needs a second, tied joint (the ball's spin) after
  every coordinate, so a rolling ball is a leaf and its joint the last one;
* ``Turntable``: a hinge about the world's vertical carrying a horizontal arm
  (a ``Link``) (thesis section 4.2). The arm's children live in the vertical
  plane through the arm's tip normal to the arm, in that plane's own
  coordinates (X along the tip's velocity as the coordinate grows, Y up), and
  are described there by the plain joints; their kinematics are 3-D.

In three dimensions (``SPATIAL``) a body's frame is MuJoCo's body frame: x its axis
(the description's along), z its across (in the world, up: the plane's Y), and
y = z x x, so that the plane's normal (out of the X-Y plane, counterclockwise turns)
is -y. A 3-D vector (an axis, a tensor) is given in these (x, y, z). Three features
leave the plane:

* ``Hinge(..., axis=(x, y, z))`` turns the child by +q (``sense="ccw"``; -q for
  ``"cw"``) about ``axis``, and ``Slide(..., axis=(x, y, z))`` moves it q along
  ``axis``, a nonzero vector (normalized here) in the **parent's frame**, the
  frame the child has before its joints turn it less its ``zero`` turn (for a
  body's later joints, as its earlier joints have turned it). Omitted, a hinge's
  axis is the plane's normal (0, -1, 0) and a slide's (cos d, 0, sin d) for its
  ``direction`` d, today's planar joints. MuJoCo gives a joint's axis in the
  child's own frame, which the hinge's ``zero`` turned by z about -y from the
  parent's: the MJCF's axis is R(z)^T axis, R(z) = [[cos z, 0, -sin z], [0, 1, 0],
  [sin z, 0, cos z]];
* a body with several joints: each names it as its child, listed one after the
  other in MuJoCo's order within the body, and each turns (moves) the body in turn
  about (along) its axis through the body's origin, as MuJoCo applies a body's
  joints; the first places the body (``at``, ``zero``), the later ones have neither;
* a ``Link`` with a full inertia tensor (``Link``);
* a ``Ball`` joint and a ``Free`` root, whose coordinates are MuJoCo's (a quaternion
  in qpos, an angular velocity in qvel: more positions than velocities). Their
  equations are formed by Kane's method in MuJoCo's velocity coordinates
  (``mechanism.kane``), which ``kane.crosscheck`` holds against MuJoCo and the numeric
  tree; ``derive`` and the commands built on it refuse them.

A description with none of these is planar and is derived in the plane, its
equations unchanged (an axis that keeps to the plane, a hinge's along y or a slide's
along x or z, is written the planar way, ``planar_axis``, and is not a 3-D feature); one with any is derived in 3-D (``mechanism.spatial``) and
may not use a ``Roll`` or ``Turntable``. Joint springs (``stiffness``,
``springref``) are a potential energy in either.

A value (length, mass, com, inertia, at, zero, direction, radius, surface,
track) is a number in SI units, a parameter's name or an expression of
parameters (``"L1/2"``, ``"m1*L1**2/12"``, ``"pi/2"``) of the right dimension;
a nonzero number of a dimensioned kind becomes a parameter of its own
(``constants``: ``armature=0.01`` on joint q1 is ``a_q1``, 0.01 kg m^2), so that
the dimensional analysis sees it.
Everything is checked on construction and a bad description raises
``InputError`` naming the part.
"""
from __future__ import annotations

import difflib
import math
import numbers
import re
from dataclasses import dataclass
from typing import Union

from ..errors import InputError

Value = Union[float, str]
WORLD = "world"
#: named angles from the parent's axis (for the world, directions in the plane)
DIRECTIONS = {"right": "0", "+X": "0", "up": "pi/2", "+Y": "pi/2", "left": "pi",
              "-X": "pi", "down": "-pi/2", "-Y": "-pi/2"}
SENSES = ("ccw", "cw")
#: the side of its track a rolling ball is on (``Roll.side``)
SIDES = ("outside", "inside")
STRAIGHT = "straight"
#: names a parameter may not take: Params' methods, sympy's pi, the world
RESERVED = {"names", "describe", "symbols", "replace", "asdict", "sample", "derive", "check",
            "pi", WORLD, STRAIGHT, "self"}
_EXPRESSION = re.compile(r"^[A-Za-z0-9_+\-*/^(). ]+$")


@dataclass(frozen=True)
class Parameter:
    """A named symbol with a pint unit and a default; legal values exceed ``minimum``
    (or equal it where ``inclusive``), as ``systems.base.param``."""

    name: str
    unit: str
    default: float
    minimum: float | None = 0.0
    inclusive: bool = False
    doc: str = ""

    def symbol(self):
        """Its sympy symbol, with the assumptions ``Params.symbols`` gives it."""
        import sympy as sp

        positive = self.minimum is not None and self.minimum >= 0 and not self.inclusive
        return sp.Symbol(self.name, positive=True) if positive else sp.Symbol(self.name, real=True)


#: how a ``Link`` may be drawn (``Link.drawn``; pictures only)
DRAWINGS = ("rod", "disk", "box")


@dataclass(frozen=True)
class Link:
    """A rigid link: ``length`` along its axis, ``mass`` with its centre ``com`` (along the
    axis from the joint, or (along, across)), centroidal ``inertia`` (0: a point mass).

    ``inertia`` is one number (isotropic, as always), or a full centroidal tensor in the
    body's frame (``SPATIAL``): principal moments ``(Ixx, Iyy, Izz)`` about the axes of
    ``inertia_frame``, a unit quaternion (w, x, y, z) turning the body's frame into the
    principal one (MuJoCo's ``diaginertia`` with the inertial's ``quat``; default the
    body's own axes), or the six components ``(Ixx, Iyy, Izz, Ixy, Ixz, Iyz)`` of the
    tensor (MuJoCo's ``fullinertia``, same order and sign convention). Either must be
    positive definite with its principal moments obeying the triangle inequality
    A + B >= C, as MuJoCo's compiler requires.

    ``drawn`` (one of DRAWINGS) is how pictures show it, nothing more (the model's mass,
    inertia and contacts do not change): ``"rod"`` from the joint to the tip, ``"disk"`` a
    disk of radius ``length`` about the joint in the plane with its rod as a spoke (a
    wheel), ``"box"`` a bar from the joint to the tip, a fifth of its length thick."""

    name: str
    length: Value
    mass: Value
    com: Value | tuple
    inertia: Value | tuple = 0.0
    drawn: str = "rod"
    inertia_frame: tuple | None = None

    def __post_init__(self):
        if self.drawn not in DRAWINGS:
            raise InputError(f"body {self.name!r}: drawn",
                             f"must be one of {', '.join(DRAWINGS)}, got {self.drawn!r}")

    @property
    def centre(self) -> tuple:
        """``com`` as (along, across)."""
        return tuple(self.com) if isinstance(self.com, (tuple, list)) else (self.com, 0.0)


@dataclass(frozen=True)
class PointMass:
    """A point mass at its body's origin (the joint)."""

    name: str
    mass: Value


@dataclass(frozen=True)
class Hinge:
    """A revolute joint: coordinate ``coordinate`` [rad], about the plane's normal, or about
    ``axis`` (``SPATIAL``); ``stiffness`` k and ``springref`` q_ref a spring of potential
    k (q - q_ref)^2 / 2 (MuJoCo's joint attributes of those names)."""

    coordinate: str
    parent: str
    child: str
    zero: Value = 0.0
    sense: str = "ccw"
    at: Value | tuple | None = None
    range: tuple = (-math.pi, math.pi)
    damping: Value = 0.0
    armature: Value = 0.0
    axis: tuple | None = None
    stiffness: Value = 0.0
    springref: Value = 0.0


@dataclass(frozen=True)
class Slide:
    """A prismatic joint along ``direction`` (from the parent's axis), or along ``axis``
    (``SPATIAL``): coordinate [m]; ``stiffness``, ``springref`` as ``Hinge``'s."""

    coordinate: str
    parent: str
    child: str
    direction: Value = 0.0
    at: Value | tuple | None = None
    range: tuple = (-2.0, 2.0)
    damping: Value = 0.0
    armature: Value = 0.0
    axis: tuple | None = None
    stiffness: Value = 0.0
    springref: Value = 0.0


@dataclass(frozen=True)
class Roll:
    """A ball rolling without slip on a track fixed in its parent: the child's frame has
    its origin at the ball's centre and turns with the ball.

    The track passes through the point (0, ``surface``) of the parent's frame, where
    the coordinate is zero. ``track="straight"``: the track runs along the parent's
    axis and the coordinate [m] is the ball's distance along it, so that with ``side``
    ``"outside"`` (the ball on the +across side) the centre is at (q, surface + R_o)
    and the ball turns by -q/R_o against the parent (thesis eqs 3.1.5-3.1.6, 3.1.15:
    the beam with surface H). ``track`` a length R: a circle of radius R whose centre
    lies R from that point, opposite the direction ``zero`` (an angle from the
    parent's axis, default ``"up"``); the coordinate [rad] is the angle alpha of the
    ball's centre about the circle's centre, alpha = zero - q (``sense`` ``"cw"``, the
    default: at the top the ball moves toward the parent's +axis as q grows, as on the
    straight track) or zero + q (``"ccw"``). ``side`` ``"outside"``: the centre is
    R + R_o from the circle's, the ball turns by +(R + R_o)/R_o (alpha - zero) against
    the parent (eqs 3.2.1-3.2.2, 3.2.16: the arc with surface H, R); ``"inside"``
    (a bowl): R - R_o and -(R - R_o)/R_o (alpha - zero). Both follow from the contact
    point's velocity being the track's. A straight track's ``"inside"`` is its -across
    side; ``zero`` and ``sense`` apply to a circular track only.
    """

    coordinate: str
    parent: str
    child: str
    radius: Value
    surface: Value = 0.0
    track: Value = STRAIGHT
    zero: Value | None = None
    sense: str | None = None
    side: str = "outside"
    range: tuple = (-0.5, 0.5)
    damping: Value = 0.0
    armature: Value = 0.0

    @property
    def straight(self) -> bool:
        return isinstance(self.track, str) and self.track.strip() == STRAIGHT

    @property
    def circle(self) -> tuple:
        """(zero, sense) of a circular track, with their defaults ("up", "cw")."""
        return ("up" if self.zero is None else self.zero, self.sense or "cw")

    @property
    def spin_joint(self) -> str:
        """The name of the ball's tied spin joint in the MuJoCo model."""
        return f"{self.child}_spin"


@dataclass(frozen=True)
class Turntable:
    """A hinge about the world's vertical (3-D z, up) carrying a horizontal arm.

    The child is a ``Link``, the arm, pointing at the angle ``zero`` + q (``sense``
    ``"ccw"`` seen from above) or ``zero`` - q (``"cw"``) from +X, its ``com``
    (along the arm, up). Its children hang in the vertical plane through the arm's
    tip normal to the arm, in that plane's coordinates: origin the tip, X the
    horizontal tangent along the tip's velocity as q grows, Y up (``at`` of a joint
    whose parent is the arm is measured there, default the tip itself). With R the
    arm's length and phi its angle, the tip is at R (cos phi, sin phi, 0) and X is
    (-sin phi, cos phi, 0) for ``"ccw"`` (thesis section 4.2, Figure 4.3). A body
    under a turntable turns about two axes, the vertical and its plane's normal, so
    its one ``inertia`` is taken isotropic there (``derive``), as MuJoCo's is.
    """

    coordinate: str
    parent: str
    child: str
    zero: Value = 0.0
    sense: str = "ccw"
    range: tuple = (-math.pi, math.pi)
    damping: Value = 0.0
    armature: Value = 0.0


@dataclass(frozen=True)
class Ball:
    """A ball joint at ``at`` of the parent's frame (default its tip, as a hinge's): the
    child turns freely about the joint, its coordinates MuJoCo's (``SPATIAL``): a unit
    quaternion (w, x, y, z) in qpos, ``<coordinate>_qw`` ... ``_qz``, the child's turn
    from its parent's frame, and its angular velocity in its own frame in qvel,
    ``<coordinate>_wx``, ``_wy``, ``_wz``; ``damping`` -d w and ``armature`` per velocity.
    Springs are not modelled on it (``stiffness`` and ``springref`` are refused)."""

    coordinate: str
    parent: str
    child: str
    at: Value | tuple | None = None
    damping: Value = 0.0
    armature: Value = 0.0
    stiffness: Value = 0.0
    springref: Value = 0.0
    range: tuple = (-1.0, 1.0)

    @property
    def positions(self) -> tuple:
        return tuple(f"{self.coordinate}_q{k}" for k in "wxyz")

    @property
    def velocities(self) -> tuple:
        return tuple(f"{self.coordinate}_w{k}" for k in "xyz")


@dataclass(frozen=True)
class Free:
    """A free-floating root (``SPATIAL``): the child's origin and orientation in the world,
    MuJoCo's qpos (``<coordinate>_x``, ``_y``, ``_z``, then a unit quaternion ``_qw`` ...
    ``_qz``) and qvel (the origin's velocity in the world, ``_vx``, ``_vy``, ``_vz``, then
    the angular velocity in the child's frame, ``_wx``, ``_wy``, ``_wz``). Its parent is
    the world; no damping, armature or spring."""

    coordinate: str
    child: str
    parent: str = WORLD
    damping: Value = 0.0
    armature: Value = 0.0
    stiffness: Value = 0.0
    springref: Value = 0.0
    range: tuple = (-1.0, 1.0)
    at = None

    @property
    def positions(self) -> tuple:
        return tuple(f"{self.coordinate}_{k}" for k in ("x", "y", "z", "qw", "qx", "qy", "qz"))

    @property
    def velocities(self) -> tuple:
        return tuple(f"{self.coordinate}_{k}" for k in ("vx", "vy", "vz", "wx", "wy", "wz"))


@dataclass(frozen=True)
class Actuator:
    """An input: a force (slide) or torque (hinge) of ``gear`` per unit on ``joint``'s coordinate."""

    name: str
    joint: str
    gear: Value = 1.0


@dataclass(frozen=True)
class Mechanism:
    """A multibody tree (planar, or 3-D through a ``Turntable``); joints listed depth
    first (the coordinates' order). ``restates``: the name of the registered system
    whose equations it states again (a thesis system's own description), "" for none."""

    name: str
    parameters: tuple
    bodies: tuple
    joints: tuple
    actuators: tuple = ()
    gravity: Value = "g"
    title: str = ""
    restates: str = ""

    def __post_init__(self):
        for f in ("parameters", "bodies", "joints", "actuators"):
            value = getattr(self, f)
            if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
                raise InputError(f"mechanism {self.name!r}: {f}", f"must be a sequence, got {value!r}")
            object.__setattr__(self, f, tuple(value))
        from .constants import named
        from .validate import validate

        for f, value in named(self).items():  # bare SI numbers become parameters
            object.__setattr__(self, f, value)
        object.__setattr__(self, "joints", tuple(planar_axis(j) for j in self.joints))

        validate(self)

    # ---- lookups -------------------------------------------------------------
    @property
    def coordinates(self) -> tuple[str, ...]:
        return tuple(j.coordinate for j in self.joints)

    @property
    def inputs(self) -> tuple[str, ...]:
        return tuple(a.name for a in self.actuators)

    def body(self, name: str):
        return {b.name: b for b in self.bodies}[name]

    def joint(self, coordinate: str):
        return {j.coordinate: j for j in self.joints}[coordinate]

    def symbols(self) -> dict:
        """Parameter name -> sympy symbol (made once per parameters tuple: validation and
        the derivation ask for them at every value)."""
        made = self.__dict__.get("_symbols")
        if made is None or made[0] is not self.parameters:
            made = (self.parameters, {p.name: p.symbol() for p in self.parameters})
            object.__setattr__(self, "_symbols", made)
        return dict(made[1])

    def expression(self, value, where: str = "value"):
        """``value`` (number, parameter name or expression) as a sympy expression."""
        return expression(value, self.symbols(), where)

    def joints_of(self, body: str) -> tuple:
        """The joints whose child is ``body``, in MuJoCo's order within the body."""
        return tuple(j for j in self.joints if j.child == body)

    @property
    def spatial(self) -> bool:
        """Whether the description uses a 3-D feature (module docstring): a joint's
        ``axis``, a body with several joints, or a full inertia tensor."""
        children = [j.child for j in self.joints]
        return (any(isinstance(j, (Ball, Free)) for j in self.joints)
                or any(getattr(j, "axis", None) is not None for j in self.joints)
                or len(set(children)) < len(children)
                or any(isinstance(getattr(b, "inertia", 0), (tuple, list)) for b in self.bodies))

    def parent_joint(self, body: str):
        """The joint whose child is ``body`` (None for the world)."""
        return next((j for j in self.joints if j.child == body), None)

    def attach(self, joint):
        """The attachment point (along, across) of a hinge or slide in its parent's frame
        (for a turntable arm's children, in the plane at its tip: default the tip)."""
        if joint.at is not None:
            return tuple(joint.at) if isinstance(joint.at, (tuple, list)) else (joint.at, 0.0)
        parent = None if joint.parent == WORLD else self.body(joint.parent)
        if isinstance(self.parent_joint(joint.parent), Turntable):
            return (0.0, 0.0)
        return (parent.length if isinstance(parent, Link) else 0.0, 0.0)


# --------------------------------------------------------------------------
#: a slide's axis along one of the plane's four directions -> its ``direction``
_PLANAR_SLIDES = {(1, 0): 0.0, (0, 1): "pi/2", (-1, 0): "pi", (0, -1): "-pi/2"}


def planar_axis(joint):
    """``joint`` with a stated axis that keeps to the plane written the planar way: a
    hinge about (0, y, 0) is a hinge about the normal (its sense turned where y > 0), a
    slide along (x, 0, 0) or (0, 0, z) (with no ``direction``) one of ``direction`` 0,
    pi/2, pi, -pi/2, so that a planar mechanism with its axes written out is derived,
    and modelled, exactly as without them (``Mechanism.spatial``). Anything else, an
    axis that is not three numbers included, is left for the validator."""
    import dataclasses

    axis = getattr(joint, "axis", None)
    if not (isinstance(axis, (tuple, list)) and len(axis) == 3 and all(
            isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x)
            for x in axis)):
        return joint
    x, y, z = axis
    if isinstance(joint, Hinge) and x == z == 0 and y != 0 and joint.sense in SENSES:
        flip = {"ccw": "cw", "cw": "ccw"}
        return dataclasses.replace(joint, axis=None,
                                   sense=joint.sense if y < 0 else flip[joint.sense])
    key = (math.copysign(1, x) if x else 0, math.copysign(1, z) if z else 0)
    if isinstance(joint, Slide) and y == 0 and key in _PLANAR_SLIDES and 0 in key \
            and joint.direction == 0.0:
        return dataclasses.replace(joint, axis=None, direction=_PLANAR_SLIDES[key])
    return joint


def expression(value, symbols: dict, where: str):
    """A number, a parameter's name or an arithmetic expression of parameters (with
    sin, cos, sqrt, pi) as a sympy expression; unknown names are an InputError."""
    import sympy as sp
    from sympy.parsing.sympy_parser import convert_xor, parse_expr, standard_transformations

    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        x = float(value)
        if not math.isfinite(x):
            raise InputError(where, f"must be finite, got {x}")
        if x.is_integer():
            return sp.Integer(int(x))
        k = x / math.pi * 12
        if abs(k - round(k)) < 1e-12:
            return sp.Rational(round(k), 12) * sp.pi
        return sp.nsimplify(x, rational=True)
    if not isinstance(value, str) or not value.strip() or not _EXPRESSION.match(value):
        raise InputError(where, "must be a number, a parameter name or an arithmetic expression "
                         f"of parameters, got {value!r}")
    text = DIRECTIONS.get(value.strip(), value)
    env = {"sin": sp.sin, "cos": sp.cos, "sqrt": sp.sqrt, "pi": sp.pi, "Integer": sp.Integer,
           "Float": sp.Float, "Rational": sp.Rational, "Symbol": sp.Symbol}
    try:
        expr = parse_expr(text, local_dict=dict(symbols), global_dict=env,
                          transformations=standard_transformations + (convert_xor,))
    except Exception as exc:  # a syntax error, or a name used as a function
        raise InputError(where, f"cannot read {value!r} as an expression ({exc})") from None
    if not isinstance(expr, sp.Expr):
        raise InputError(where, f"{value!r} is not an arithmetic expression")
    known = set(symbols.values())
    for s in sorted(expr.free_symbols - known, key=str):
        close = difflib.get_close_matches(str(s), symbols, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise InputError(where, f"unknown parameter {str(s)!r} in {value!r}{hint} "
                         f"(parameters: {', '.join(symbols) or 'none'})")
    for s in expr.free_symbols:  # a name shadowing sympy's with other assumptions
        if s not in known:
            raise InputError(where, f"unknown name {s} in {value!r}")
    return expr
