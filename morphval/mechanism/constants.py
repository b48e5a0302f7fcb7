"""A bare SI number in a description, named: the parameter the dimensional analysis sees.

A description may give a dimensioned value as a plain number in SI units
(``armature=0.01``, ``damping=0.2``, ``at=0.3``, ``com=(0.5, 0.1)``). The
equations hold it as a number, but Buckingham's theorem (``dimensions``) works on
parameter symbols: a number of kg m^2 in T leaves the repeating variables behind
when T is divided by m_ref g L_ref. So each nonzero number of a dimensioned kind
becomes a ``Parameter`` with the kind's SI unit (``units.KINDS``) and the number
(its magnitude; a negative one is written ``-name``) as default, named as the
MJCF reader (``from_mjcf``) names the same value:

=====================  ==========================  ======================
value                  name                        unit
=====================  ==========================  ======================
link length            ``L_<body>``                m
mass                   ``m_<body>``                kg
centroidal inertia     ``I_<body>``                kg m^2
inertia tensor         ``I_<body>`` (its shape kept)  kg m^2
com (along, across)    ``Lc_<body>``, ``Hc_<body>``  m
joint at               ``l_<joint>``, ``h_<joint>``  m
joint damping          ``d_<joint>``               N m s (turning), N s/m
joint armature         ``a_<joint>``               kg m^2 (turning), kg
joint stiffness        ``k_<joint>``               N m (turning), N/m
slide springref        ``ref_<joint>``             m
ball radius            ``radius_<joint>``          m
track surface          ``surface_<joint>``         m
circular track         ``track_<joint>``           m
gravity                ``g``                       m/s^2
=====================  ==========================  ======================

(``<joint>`` is the joint's coordinate). A full inertia tensor of numbers
(``Link.inertia``, 3 principal moments or 6 components) becomes one parameter
``I_<body>``, its largest component in magnitude, times the tensor's fixed shape
(each component ``c*I_<body>``, c an exact fraction): sampled parameter sets scale the
tensor as a whole and so keep it positive definite with the triangle inequality, and the
dimensional analysis sees one inertia per body, as for an isotropic one; a tensor that
mixes numbers and expressions has each nonzero number named ``I<xx...yz>_<body>``. A zero stays a literal 0 (the structure:
an undamped joint has no damping), and so do angles (``zero``, ``direction``, a hinge's
``springref``: their
unit is the radian, dimensionless), gears (numbers), axes and quaternions (directions) and a root joint's ``at`` (the
world position of the tree's root shifts V by a constant and enters no equation, as
in the MJCF reader). A generated name that a parameter already has is an InputError
asking for the value as a parameter.
"""
from __future__ import annotations

import dataclasses
import math
import numbers

from ..errors import InputError
from . import units


def _number(value) -> bool:
    """A nonzero finite real number (not a bool), the only values named here; anything
    else is left for the validator."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool) \
        and math.isfinite(value) and value != 0


class _Namer:
    """Collects the parameters made from a description's numbers."""

    def __init__(self, mech):
        self.mech, self.taken = mech, {getattr(p, "name", None) for p in mech.parameters}
        self.added = []

    def value(self, value, name: str, kind: str, doc: str):
        """``value`` or, a nonzero number, the name of the new parameter that holds it."""
        if not _number(value):
            return value
        if name in self.taken:
            raise InputError(f"mechanism {self.mech.name!r}: parameter {name!r}",
                             f"the number {value!r} given for the {doc} would be named "
                             f"{name!r}, which a parameter already has: give it as a parameter")
        from .description import Parameter

        self.taken.add(name)
        self.added.append(Parameter(name, units.KINDS[kind], abs(float(value)),
                                    doc=f"{doc} (given as a number)"))
        return name if value > 0 else f"-{name}"

    def pair(self, value, names: tuple, what: str):
        """A length or (along, across) lengths, each named."""
        if isinstance(value, (tuple, list)):
            return tuple(self.value(v, n, "length", f"{what}, {side}")
                         for v, n, side in zip(value, names, ("along", "across")))
        return self.value(value, names[0], "length", f"{what}, along")


def _body(namer: _Namer, body):
    from .description import Link

    b = body.name
    changes = {"mass": namer.value(body.mass, f"m_{b}", "mass", f"mass of body {b!r}")}
    if isinstance(body, Link):
        changes.update(
            length=namer.value(body.length, f"L_{b}", "length", f"length of link {b!r}"),
            inertia=_inertia(namer, body),
            com=namer.pair(body.com, (f"Lc_{b}", f"Hc_{b}"), f"mass centre of link {b!r}"))
    return dataclasses.replace(body, **changes)


#: the names of a tensor's components (``Link.inertia``: 3 principal moments or 6)
TENSOR = ("xx", "yy", "zz", "xy", "xz", "yz")


def _inertia(namer: _Namer, body):
    """A link's inertia, one number or each component of a tensor, named."""
    b, doc = body.name, f"centroidal inertia of link {body.name!r}"
    if not isinstance(body.inertia, (tuple, list)):
        return namer.value(body.inertia, f"I_{b}", "inertia", doc)
    plain = all(_number(v) or (isinstance(v, numbers.Real) and v == 0) for v in body.inertia)
    if plain and any(map(_number, body.inertia)):
        return _shaped(namer, body, doc)
    return tuple(namer.value(v, f"I{c}_{b}", "inertia", f"{doc}, I{c}")
                 for v, c in zip(body.inertia, TENSOR))


def _shaped(namer: _Namer, body, doc: str) -> tuple:
    """A tensor of numbers as ``c*I_<body>`` (module docstring)."""
    import sympy as sp

    scale = max(abs(float(v)) for v in body.inertia)
    name = namer.value(scale, f"I_{body.name}", "inertia", f"{doc}, its largest component")
    return tuple(f"({sp.nsimplify(float(v) / scale, rational=True)})*{name}" if v else 0.0
                 for v in body.inertia)


def _joint(namer: _Namer, joint):
    from .description import WORLD, Ball, Hinge, Roll, Slide, Turntable

    c = joint.coordinate
    turns = isinstance(joint, (Hinge, Turntable, Ball)) or (isinstance(joint, Roll)
                                                           and not joint.straight)
    changes = {
        "damping": namer.value(joint.damping, f"d_{c}", "hinge damping" if turns else
                               "slide damping", f"viscous damping of joint {c!r}"),
        "armature": namer.value(joint.armature, f"a_{c}", "inertia" if turns else "mass",
                                f"armature (rotor inertia) of joint {c!r}")}
    if isinstance(joint, (Hinge, Slide)):
        kind = "hinge stiffness" if turns else "slide stiffness"
        changes["stiffness"] = namer.value(joint.stiffness, f"k_{c}", kind,
                                           f"spring stiffness of joint {c!r}")
        if isinstance(joint, Slide):
            changes["springref"] = namer.value(joint.springref, f"ref_{c}", "length",
                                               f"spring reference of joint {c!r}")
    if getattr(joint, "at", None) is not None and joint.parent != WORLD:
        changes["at"] = namer.pair(joint.at, (f"l_{c}", f"h_{c}"),
                                   f"attachment of joint {c!r} on {joint.parent!r}")
    if isinstance(joint, Roll):
        changes.update(
            radius=namer.value(joint.radius, f"radius_{c}", "length",
                               f"radius of the ball of joint {c!r}"),
            surface=namer.value(joint.surface, f"surface_{c}", "length",
                                f"height of the track surface of joint {c!r}"))
        if not joint.straight:
            changes["track"] = namer.value(joint.track, f"track_{c}", "length",
                                           f"radius of the circular track of joint {c!r}")
    return dataclasses.replace(joint, **changes)


def named(mech) -> dict:
    """The fields of ``mech`` with every nonzero dimensioned number named (module
    docstring): ``parameters`` (the new ones first, so that the default repeating
    variables, the last length and mass, stay the description's own), ``bodies``,
    ``joints``, ``gravity``; unchanged where it gives none."""
    from .description import Ball, Hinge, Link, PointMass, Roll, Slide, Turntable

    namer = _Namer(mech)
    bodies = tuple(_body(namer, b) if isinstance(b, (Link, PointMass)) else b
                   for b in mech.bodies)
    joints = tuple(_joint(namer, j) if isinstance(j, (Hinge, Slide, Roll, Turntable, Ball)) else j
                   for j in mech.joints)
    gravity = namer.value(mech.gravity, "g", "acceleration", "acceleration of gravity")
    return dict(parameters=tuple(namer.added) + mech.parameters, bodies=bodies, joints=joints,
                gravity=gravity)
