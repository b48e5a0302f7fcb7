"""The checks of a mechanism description (``description``), each an InputError naming the
part at fault: names are unique identifiers that do not clash (parameters, bodies,
coordinates, actuators; a coordinate q and its rate q_d against the parameters);
units are pint's, coherent SI; every value has its kind's dimension (pint evaluates
the expression on the parameters' default quantities) and masses, lengths and
inertias are >= 0 at the defaults (a full tensor positive definite with the
triangle inequality, ``check_tensor``); joints name known parents and children, give
every body a joint (several only hinges and slides, listed together, the later ones
without ``at`` or ``zero``), an axis is three numbers not all zero, springs are
stiffness >= 0 toward a springref of the coordinate's kind, a planar-only joint (roll,
turntable) is not mixed with 3-D features, a ball or free joint carries a Link and no
spring (a free one hangs from the world, undamped, and no actuator drives either), and
the joints form a tree from the world listed depth first,
which is MuJoCo's joint order and so the coordinates' order; a hinge does not
turn a lone point mass about itself (it would move no mass). A turntable hangs
from the world and carries a link; a roll's ball radius and circular track
radius are positive lengths (the track's larger than the ball's inside it),
and since the ball's tied spin joint must follow every coordinate in MuJoCo's
joint order (the model contract), the ball is a leaf and the roll the last
joint (so a mechanism has at most one).
"""
from __future__ import annotations

import functools
import keyword
import math
import numbers
import operator

from ..errors import InputError, choice
from . import units
from .description import (RESERVED, SENSES, SIDES, WORLD, Actuator, Ball, Free, Hinge, Link,
                          Mechanism, Parameter, PointMass, Roll, Slide, Turntable, expression)


def quantity(mech: Mechanism, value, kind: str, where: str):
    """``value`` checked to have ``kind``'s dimension; returns (sympy expr, SI value at
    the defaults)."""
    expr = expression(value, mech.symbols(), where)
    if not expr.free_symbols:  # a number: taken in SI units of its kind
        return expr, float(expr)
    ureg = units.registry()
    values = {p.symbol(): ureg.Quantity(float(p.default), p.unit) for p in mech.parameters
              if p.symbol() in expr.free_symbols}
    try:
        result = _evaluate(expr, values)
    except Exception as exc:  # pint's DimensionalityError and kin
        raise InputError(where, f"{value!r} is not dimensionally consistent (or cannot be "
                         f"evaluated at the defaults): {exc}") from None
    return expr, units.check_kind(where, result, kind)


def _evaluate(expr, values: dict):
    """``expr`` evaluated on the pint quantities ``values`` (symbol -> quantity), node by
    node: sums, products, powers, sin, cos, sqrt and pi (all an expression may hold)."""
    import numpy as np
    import sympy as sp

    if expr in values:
        return values[expr]
    if expr is sp.pi:
        return math.pi
    if expr.is_Number:
        return float(expr)
    args = [_evaluate(a, values) for a in expr.args]
    if expr.is_Add:
        return functools.reduce(operator.add, args)
    if expr.is_Mul:
        return functools.reduce(operator.mul, args)
    if expr.is_Pow:
        return args[0] ** args[1]
    functions = {sp.sin: np.sin, sp.cos: np.cos}
    if expr.func in functions:
        return functions[expr.func](args[0])
    raise ValueError(f"cannot evaluate {expr} on quantities")


def _pair(mech: Mechanism, value, where: str) -> None:
    """A length, or (along, across) lengths."""
    pair = value if isinstance(value, (tuple, list)) else (value,)
    if not 1 <= len(pair) <= 2:
        raise InputError(where, f"must be a length or (along, across), got {value!r}")
    for v in pair:
        quantity(mech, v, "length", where)


def _vector(where: str, value, n: int) -> tuple:
    """``n`` finite real numbers, not all zero (an axis, a quaternion)."""
    if not (isinstance(value, (tuple, list)) and len(value) == n and all(
            isinstance(x, numbers.Real) and not isinstance(x, bool) and math.isfinite(x)
            for x in value)):
        raise InputError(where, f"must be {n} finite numbers, got {value!r}")
    if not any(value):
        raise InputError(where, f"must be nonzero (it is normalized), got {tuple(value)!r}")
    return tuple(float(x) for x in value)


def principal_moments(values: tuple, frame: tuple | None = None) -> tuple:
    """The principal moments of a tensor given as ``Link.inertia`` does (3 principal
    moments, or 6 components Ixx, Iyy, Izz, Ixy, Ixz, Iyz), numbers."""
    import numpy as np

    if len(values) == 3:
        return tuple(values)
    xx, yy, zz, xy, xz, yz = values
    return tuple(np.linalg.eigvalsh([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))


def check_tensor(where: str, values: tuple) -> None:
    """A centroidal inertia tensor MuJoCo's compiler accepts: positive definite, its
    principal moments A, B, C with A + B >= C (each pair against the third, exactly:
    MuJoCo refuses an excess of 1e-15 relative, measured)."""
    A, B, C = sorted(principal_moments(values))
    if A <= 0:
        raise InputError(where, f"must be positive definite, got principal moments "
                         f"{A:.6g}, {B:.6g}, {C:.6g}")
    if A + B < C:
        raise InputError(where, f"its principal moments {A:.6g}, {B:.6g}, {C:.6g} break the "
                         "triangle inequality A + B >= C that a rigid body's obey")


def _inertia(mech: Mechanism, b: Link, w: str) -> None:
    """A link's ``inertia`` (one number, 3 principal moments or 6 components) and
    ``inertia_frame`` (a quaternion, with principal moments only)."""
    if not isinstance(b.inertia, (tuple, list)):
        if b.inertia_frame is not None:
            raise InputError(f"{w}: inertia_frame", "applies to principal moments, "
                             "inertia=(Ixx, Iyy, Izz); this inertia is one isotropic number")
        return
    if len(b.inertia) not in (3, 6):
        raise InputError(f"{w}: inertia", "must be one number, 3 principal moments (Ixx, Iyy, "
                         f"Izz) or 6 components (Ixx, Iyy, Izz, Ixy, Ixz, Iyz), got {b.inertia!r}")
    if b.inertia_frame is not None:
        if len(b.inertia) != 3:
            raise InputError(f"{w}: inertia_frame", "applies to principal moments, inertia=(Ixx, "
                             "Iyy, Izz); six components are already in the body's frame")
        _vector(f"{w}: inertia_frame", b.inertia_frame, 4)
    values = tuple(quantity(mech, v, "inertia", f"{w}: inertia")[1] for v in b.inertia)
    check_tensor(f"{w}: inertia", values)


def _name(where: str, name) -> str:
    if not isinstance(name, str) or not name.isidentifier() or keyword.iskeyword(name):
        raise InputError(where, f"name must be a Python identifier, got {name!r}")
    return name


def _unique(where: str, names) -> None:
    seen = set()
    for n in names:
        if n in seen:
            raise InputError(where, f"duplicate name {n!r}")
        seen.add(n)


def validate(mech: Mechanism) -> None:
    """Every check of the module docstring; raises InputError naming the part at fault."""
    m = f"mechanism {mech.name!r}"
    _name(m, mech.name)
    for p in mech.parameters:
        if not isinstance(p, Parameter):
            raise InputError(f"{m}: parameters", f"must be Parameter, got {p!r}")
        w = f"{m}: parameter {p.name!r}"
        _name(w, p.name)
        if p.name in RESERVED:
            raise InputError(w, f"the name is reserved ({', '.join(sorted(RESERVED))})")
        units.parse_unit(w, p.unit)
        lo = -math.inf if p.minimum is None else p.minimum
        if isinstance(p.default, bool) or not isinstance(p.default, numbers.Real) \
                or not math.isfinite(p.default) \
                or (p.default < lo if p.inclusive else p.default <= lo):
            op = ">=" if p.inclusive else ">"
            raise InputError(w, f"default must be a finite number {op} {lo:g}, got {p.default!r}")
    _unique(f"{m}: parameters", [p.name for p in mech.parameters])
    for b in mech.bodies:
        if not isinstance(b, (Link, PointMass)):
            raise InputError(f"{m}: bodies", f"must be Link or PointMass, got {b!r}")
        w = f"{m}: body {b.name!r}"
        if _name(w, b.name) == WORLD:
            raise InputError(w, f"{WORLD!r} is the fixed frame, not a body")
        tensor = isinstance(b, Link) and isinstance(b.inertia, (tuple, list))
        kinds = ({"length": "length", "mass": "mass"} | ({} if tensor else {"inertia": "inertia"})
                 if isinstance(b, Link) else {"mass": "mass"})
        for f, kind in kinds.items():
            _, v = quantity(mech, getattr(b, f), kind, f"{w}: {f}")
            if v < 0:
                raise InputError(f"{w}: {f}", f"must be >= 0, got {v:g} at the defaults")
        if isinstance(b, Link):
            _pair(mech, b.com, f"{w}: com")
            _inertia(mech, b, w)
    _unique(f"{m}: bodies", [b.name for b in mech.bodies])
    _joints(mech, m)
    for a in mech.actuators:
        if not isinstance(a, Actuator):
            raise InputError(f"{m}: actuators", f"must be Actuator, got {a!r}")
        w = f"{m}: actuator {a.name!r}"
        _name(w, a.name)
        choice(f"{w}: joint", a.joint, mech.coordinates)
        if isinstance(mech.joint(a.joint), (Ball, Free)):
            raise InputError(f"{w}: joint", "drives a hinge or slide; a ball's or free joint's "
                             "actuators are not modelled")
        quantity(mech, a.gear, "number", f"{w}: gear")
    _unique(f"{m}: actuators", [a.name for a in mech.actuators])
    quantity(mech, mech.gravity, "acceleration", f"{m}: gravity")


def _joints(mech: Mechanism, m: str) -> None:
    if not mech.joints:
        raise InputError(f"{m}: joints", "a mechanism needs at least one joint")
    bodies = [b.name for b in mech.bodies]
    params = {p.name for p in mech.parameters}
    children = {}
    for j in mech.joints:
        if not isinstance(j, (Hinge, Slide, Roll, Turntable, Ball, Free)):
            raise InputError(f"{m}: joints", "must be Hinge, Slide, Roll, Turntable, Ball or "
                             f"Free, got {j!r}")
        w = f"{m}: joint {j.coordinate!r}"
        c = _name(w, j.coordinate)
        clash = {c, c + "_d"} & params or ({c[:-2]} & params if c.endswith("_d") else set())
        if clash:
            raise InputError(w, f"the coordinate's symbols clash with parameter {clash.pop()!r}")
        choice(f"{w}: parent", j.parent, [WORLD] + bodies)
        choice(f"{w}: child", j.child, bodies)
        if j.child in children:
            _later(mech, j, children[j.child], w)
        children[j.child] = c
        _KIND[type(j)](mech, j, w)
        turns = isinstance(j, (Hinge, Turntable, Ball)) or (isinstance(j, Roll) and not j.straight)
        passive = (("damping", "hinge damping" if turns else "slide damping"),
                   ("armature", "inertia" if turns else "mass"))
        if isinstance(j, (Hinge, Slide)):
            passive += (("stiffness", "hinge stiffness" if turns else "slide stiffness"),)
            quantity(mech, j.springref, "angle" if turns else "length", f"{w}: springref")
        for f, kind in passive:
            _, v = quantity(mech, getattr(j, f), kind, f"{w}: {f}")
            if v < 0:
                raise InputError(f"{w}: {f}", f"must be >= 0, got {v:g} at the defaults")
        r = j.range
        if not (isinstance(r, (tuple, list)) and len(r) == 2 and all(
                isinstance(x, numbers.Real) and math.isfinite(x) for x in r) and r[0] < r[1]):
            raise InputError(f"{w}: range", f"must be (low, high) with low < high, got {r!r}")
    _unique(f"{m}: joints", [j.coordinate for j in mech.joints])
    loose = [b for b in bodies if b not in children]
    if loose:
        raise InputError(f"{m}: body {loose[0]!r}", "no joint joins it to a parent")
    _tree(mech, m)
    _rolling_last(mech, m)
    planar_only = [j for j in mech.joints if isinstance(j, (Roll, Turntable))]
    if mech.spatial and planar_only:
        raise InputError(f"{m}: joint {planar_only[0].coordinate!r}",
                         f"a {type(planar_only[0]).__name__} lives in a plane and cannot join a "
                         "description with 3-D features (an axis, a body with several joints, a "
                         "full inertia tensor)")


def _later(mech: Mechanism, j, first: str, w: str) -> None:
    """A body's later joint (``description``: several joints): a hinge or slide right
    after the body's previous joint, from the same parent, without ``at`` or ``zero``."""
    previous = mech.joints[mech.joints.index(j) - 1]
    earlier = mech.joints_of(j.child)[0]
    if not isinstance(j, (Hinge, Slide)) or not isinstance(earlier, (Hinge, Slide)):
        raise InputError(w, f"body {j.child!r} already hangs from joint {first!r}; only hinges "
                         "and slides may share a body")
    if previous.child != j.child:
        raise InputError(w, f"the joints of body {j.child!r} must be listed one after the "
                         f"other (MuJoCo's order within the body); joint "
                         f"{previous.coordinate!r} comes between")
    if j.parent != earlier.parent:
        raise InputError(f"{w}: parent", f"body {j.child!r} hangs from {earlier.parent!r} by "
                         f"joint {earlier.coordinate!r}, got {j.parent!r}")
    if j.at is not None or getattr(j, "zero", 0.0) != 0.0:
        raise InputError(w, f"a body's later joint turns it about its origin: at and zero "
                         f"belong to its first joint, {earlier.coordinate!r}")
    for k in mech.joints_of(j.child)[:mech.joints_of(j.child).index(j)]:
        if type(k) is type(j) and _parallel(mech, j, k):
            raise InputError(f"{w}: axis", f"is parallel to joint {k.coordinate!r}'s on the "
                             f"same body: the two {type(j).__name__.lower()}s move it alike "
                             "(a singular mass matrix)")


def _parallel(mech: Mechanism, j, k) -> bool:
    """Whether two joints' axes (stated, or the planar ones at the defaults) are parallel."""
    import numpy as np

    def axis(joint):
        if joint.axis is not None:
            return np.array(joint.axis, float)
        if isinstance(joint, Hinge):
            return np.array([0.0, -1.0, 0.0])
        d = quantity(mech, joint.direction, "angle", "direction")[1]
        return np.array([math.cos(d), 0.0, math.sin(d)])

    a, b = axis(j), axis(k)
    return bool(np.linalg.norm(np.cross(a, b)) <= 1e-12 * np.linalg.norm(a) * np.linalg.norm(b))


def _hinge(mech: Mechanism, j: Hinge, w: str) -> None:
    if isinstance(mech.body(j.child), PointMass) and not any(k.parent == j.child for k in mech.joints):
        raise InputError(w, f"turns the point mass {j.child!r} about itself, which moves no mass "
                         "(a singular mass matrix); make it a Link with its com at the bob")
    choice(f"{w}: sense", j.sense, SENSES)
    quantity(mech, j.zero, "angle", f"{w}: zero")
    if j.at is not None:
        _pair(mech, j.at, f"{w}: at")
    if j.axis is not None:
        _vector(f"{w}: axis", j.axis, 3)


def _slide(mech: Mechanism, j: Slide, w: str) -> None:
    quantity(mech, j.direction, "angle", f"{w}: direction")
    if j.at is not None:
        _pair(mech, j.at, f"{w}: at")
    if j.axis is not None:
        _vector(f"{w}: axis", j.axis, 3)
        if j.direction != 0.0:
            raise InputError(w, "give a direction (in the plane) or an axis, not both")


def _positive(mech: Mechanism, value, where: str) -> float:
    _, v = quantity(mech, value, "length", where)
    if v <= 0:
        raise InputError(where, f"must be > 0, got {v:g} at the defaults")
    return v


def _roll(mech: Mechanism, j: Roll, w: str) -> None:
    radius = _positive(mech, j.radius, f"{w}: radius")
    quantity(mech, j.surface, "length", f"{w}: surface")
    choice(f"{w}: side", j.side, SIDES)
    if j.straight:
        if j.zero is not None or j.sense is not None:
            raise InputError(w, "zero and sense apply to a circular track only "
                             "(track is 'straight')")
        return
    track = _positive(mech, j.track, f"{w}: track")
    if j.side == "inside" and track <= radius:
        raise InputError(f"{w}: track", f"a ball inside a circular track needs a track radius "
                         f"above its own ({radius:g} m), got {track:g} at the defaults")
    zero, sense = j.circle
    quantity(mech, zero, "angle", f"{w}: zero")
    choice(f"{w}: sense", sense, SENSES)


def _turntable(mech: Mechanism, j: Turntable, w: str) -> None:
    if j.parent != WORLD:
        raise InputError(f"{w}: parent", f"a turntable turns about the world's vertical, so its "
                         f"parent must be {WORLD!r}, got {j.parent!r}")
    if not isinstance(mech.body(j.child), Link):
        raise InputError(f"{w}: child", f"a turntable carries an arm, a Link, got "
                         f"{type(mech.body(j.child)).__name__} {j.child!r}")
    choice(f"{w}: sense", j.sense, SENSES)
    quantity(mech, j.zero, "angle", f"{w}: zero")


def _ball(mech: Mechanism, j, w: str) -> None:
    """A ball or free joint: no spring (MuJoCo's ball spring is a rotation vector's, not
    modelled here), a free joint from the world without damping or armature, and a child
    that has a rotational inertia to turn (else M is singular)."""
    for f in ("stiffness", "springref"):
        if getattr(j, f) != 0.0:
            raise InputError(f"{w}: {f}", f"applies to hinges and slides, not to a "
                             f"{type(j).__name__.lower()} joint")
    if isinstance(j, Ball) and j.at is not None:
        _pair(mech, j.at, f"{w}: at")
    if isinstance(j, Free):
        if j.parent != WORLD:
            raise InputError(f"{w}: parent", f"a free joint floats in the world, so its parent "
                             f"must be {WORLD!r}, got {j.parent!r}")
        for f in ("damping", "armature"):
            if getattr(j, f) != 0.0:
                raise InputError(f"{w}: {f}", "is not modelled on a free joint")
    if not isinstance(mech.body(j.child), Link):
        raise InputError(f"{w}: child", f"a {type(j).__name__.lower()} joint turns its child "
                         f"about three axes: {j.child!r} must be a Link with an inertia")


_KIND = {Hinge: _hinge, Slide: _slide, Roll: _roll, Turntable: _turntable, Ball: _ball,
         Free: _ball}


def _rolling_last(mech: Mechanism, m: str) -> None:
    """A ball's tied spin joint comes right after its roll's coordinate in MuJoCo's joint
    order, so it follows every coordinate only if the ball is a leaf and the roll last."""
    for j in mech.joints:
        if not isinstance(j, Roll):
            continue
        w = f"{m}: joint {j.coordinate!r}"
        riders = [k.coordinate for k in mech.joints if k.parent == j.child]
        if riders:
            raise InputError(w, f"the rolling ball {j.child!r} must be a leaf, but joint "
                             f"{riders[0]!r} hangs from it (its spin joint must follow every "
                             "coordinate in MuJoCo's joint order)")
        if j is not mech.joints[-1]:
            raise InputError(w, "a roll must be the last joint (its ball's spin joint must follow "
                             "every coordinate in MuJoCo's joint order), so a mechanism has at "
                             f"most one; joint {mech.joints[-1].coordinate!r} follows it")
        if j.spin_joint in mech.coordinates:
            raise InputError(w, f"the ball's spin joint is named {j.spin_joint!r}, which is "
                             "also a coordinate; rename one")


def _tree(mech: Mechanism, m: str) -> None:
    """The joints form a tree from the world, listed depth first (MuJoCo's joint order)."""
    order, stack = [], [WORLD]
    kids = {}
    for j in mech.joints:
        if mech.parent_joint(j.child) is j:  # a body's first joint places it
            kids.setdefault(j.parent, []).append(j)
    while stack:
        body = stack.pop()
        for j in reversed(kids.get(body, [])):
            stack.append(j.child)
        if body != WORLD:
            order += [j.coordinate for j in mech.joints_of(body)]
    if len(order) != len(mech.joints):
        missing = [j.coordinate for j in mech.joints if j.coordinate not in order]
        raise InputError(f"{m}: joint {missing[0]!r}", "is not connected to the world "
                         "(its parent hangs in a loop); a mechanism is a tree")
    if tuple(order) != mech.coordinates:
        raise InputError(f"{m}: joints", "must be listed depth first, each body's subtree "
                         f"before its next sibling (MuJoCo's order): {', '.join(order)}, got "
                         f"{', '.join(mech.coordinates)}")
