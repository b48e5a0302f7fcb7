"""Small PyMJCF helpers the per-system generators share.

Conventions (the model contract, docs/contracts.md): the thesis's plane is MuJoCo's x-z
plane with z up, so the thesis's out-of-plane unit vector k is MuJoCo's -y: a
hinge with axis (0, -1, 0) turns counterclockwise in the thesis's figures.
Geoms are visual only in the ``joint`` variant (contype = conaffinity = 0);
every body's mass and inertia is given explicitly by an ``<inertial>``, so the
geoms add nothing.
"""
from __future__ import annotations

import math

CCW = (0, -1, 0)  # hinge axis turning counterclockwise in the thesis's X-Y plane
CW = (0, 1, 0)

#: A point mass gets this inertia relative to m L^2 (L the system's length
#: scale), but at least POINT_INERTIA_MIN: MuJoCo needs a moving body's inertia
#: above mjMINVAL = 1e-15 kg m^2, and 1e-12 keeps its effect on M a thousand
#: times below the 1e-9 cross-check (for m L^2 above 1e-5 kg m^2, where the
#: floor of 1e-14 costs at most 1e-9 relative).
POINT_INERTIA_REL = 1e-12
POINT_INERTIA_MIN = 1e-14

#: Joint-equality constraints are soft springs (measured here): solref 0.002 s and solimp
#: 0.9999 make the rolling constraint ~1e-8 accurate with RK4 at dt = 1e-3.
EQUALITY_SOLREF = (0.002, 1.0)
EQUALITY_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2)


#: The contact variant's settings, measured over 1 s of a ball rolling on a
#: slowly tilting beam / arc (error of (theta, r or phi) against the rolling
#: ODE): default solref 0.02 s gives 3e-4 / 2e-3; solref 0.002 s, 2e-6 / 1e-4;
#: 0.001 s with elliptic cones and impratio 100, 1e-6 / 2e-5 (noslip iterations
#: change nothing measurable). A stiffer contact needs a smaller timestep
#: (solref >= 2 dt), so the contact variant steps at 1e-4 s.
CONTACT_SOLREF = (0.001, 1.0)
CONTACT_TIMESTEP = 1e-4
CONTACT_IMPRATIO = 100.0
FRICTION = (1.0, 0.005, 0.0001)


def contact_options(root) -> None:
    """Stiff elliptic frictional contact (see CONTACT_SOLREF)."""
    root.option.timestep = CONTACT_TIMESTEP
    root.option.cone = "elliptic"
    root.option.impratio = CONTACT_IMPRATIO


def contact_geom(body, **geom) -> None:
    """A geom that touches: condim 3 (sliding friction), the stiff solref, no mass."""
    body.add("geom", condim=3, friction=FRICTION, solref=CONTACT_SOLREF, mass=0, **geom)


def new_model(name: str, g: float, *, timestep: float = 1e-3):
    """A PyMJCF root in the thesis's conventions (dm_control is imported here, not
    with the package: the equations and the control laws need numpy only).

    The scene (display only, nothing here touches the dynamics): a gradient
    skybox, a soft headlight and one directional light, no shadows; the
    ``grid`` material a floor plane wears (``output.camera`` rescales its tiles
    to the system's reference length when rendering).
    """
    from dm_control import mjcf

    root = mjcf.RootElement(model=name)
    root.compiler.angle = "radian"
    root.option.gravity = (0, 0, -g)
    root.option.timestep = timestep
    root.option.integrator = "RK4"
    root.option.flag.autoreset = "disable"  # a divergence must stay visible
    scene(root)
    return root


#: the scene's colours: sky from zenith (SKY_TOP) to horizon (SKY_HORIZON), floor tiles
SKY_TOP, SKY_HORIZON = (0.22, 0.36, 0.56), (0.72, 0.80, 0.88)
FLOOR_RGB = ((0.56, 0.56, 0.53), (0.44, 0.44, 0.42))
#: the sky's texels per cube face side: MuJoCo computes a builtin texture when it compiles,
#: and 256 cost 3.6 ms of a 4.4 ms compile; a 640 x 480 view of the gradient rendered at
#: 64 differs from 256 by at most 1/255 per channel (mean 0.13/255), at a fifth of the cost
SKY_SIZE = 64


def scene(root) -> None:
    """Sky, lights and the floor's material on a PyMJCF root (visual settings only)."""
    root.visual.quality.offsamples = 0
    root.visual.quality.shadowsize = 0
    root.visual.headlight.ambient = (0.35, 0.35, 0.35)
    root.visual.headlight.diffuse = (0.45, 0.45, 0.45)
    root.visual.headlight.specular = (0.1, 0.1, 0.1)
    root.visual.rgba.haze = SKY_HORIZON + (1.0,)
    # MuJoCo's gradient sky: rgb1 above, rgb2 below; the lower half (under the floor) is
    # rarely seen, so the horizon colour runs on down to keep the join invisible
    root.asset.add("texture", name="sky", type="skybox", builtin="gradient",
                   rgb1=SKY_TOP, rgb2=SKY_HORIZON, width=SKY_SIZE, height=6 * SKY_SIZE)
    root.asset.add("texture", name="grid", type="2d", builtin="checker",
                   rgb1=FLOOR_RGB[0], rgb2=FLOOR_RGB[1], width=64, height=64,
                   mark="edge", markrgb=(0.36, 0.36, 0.34))
    root.asset.add("material", name="grid", texture="grid", texrepeat=(8, 8),
                   reflectance=0)
    root.worldbody.add("light", name="sun", pos=(0, -2, 4), dir=(0.3, 0.6, -1),
                       directional=True, castshadow=False, diffuse=(0.55, 0.55, 0.52),
                       specular=(0.15, 0.15, 0.15), ambient=(0.05, 0.05, 0.05))


def rigid_inertia(body, pos, mass: float, inertia: float) -> None:
    """Mass at ``pos`` with isotropic centroidal inertia (only the planar axis matters)."""
    body.add("inertial", pos=pos, mass=mass, diaginertia=(inertia,) * 3)


def point_mass(body, pos, mass: float, length: float) -> None:
    """A point mass: the thesis's massless-rod bob, with a negligible legal inertia."""
    rigid_inertia(body, pos, mass, point_inertia(mass, length))


def point_inertia(mass: float, length: float) -> float:
    """The point mass's legal inertia; warns where the floor would cost the cross-check's
    1e-9 (m L^2 below POINT_INERTIA_MIN / 1e-9 = 1e-5 kg m^2)."""
    if POINT_INERTIA_MIN > 1e-9 * mass * length ** 2:
        import warnings

        from ..errors import AccuracyWarning

        warnings.warn(f"a point mass of {mass:g} kg at {length:g} m (m L^2 = {mass * length ** 2:.3g} "
                      f"kg m^2) carries MuJoCo's inertia floor of {POINT_INERTIA_MIN:g} kg m^2, more "
                      "than 1e-9 of its inertia: the cross-check's bar cannot hold for it",
                      AccuracyWarning, stacklevel=2)
    return max(POINT_INERTIA_REL * mass * length ** 2, POINT_INERTIA_MIN)


#: MuJoCo's compiler refuses a geom whose ``fromto`` points are closer than about 1e-7 m
#: (measured: 1e-7 is refused, 2e-7 compiles); a visual segment shorter than this is
#: drawn as a sphere of its radius at its middle instead
MIN_SEGMENT = 1e-6


def visual(body, **geom) -> None:
    """A geom that is only seen: no contact, no mass. A segment (``fromto``) too short for
    MuJoCo (``MIN_SEGMENT``, a legal length of 1e-9 m) becomes a sphere: it carries no
    mass and touches nothing, so the physics is the same either way."""
    fromto = geom.get("fromto")
    if fromto is not None and math.dist(fromto[:3], fromto[3:]) < MIN_SEGMENT:
        geom = {k: v for k, v in geom.items() if k != "fromto"}
        geom.update(type="sphere", size=tuple(geom["size"])[:1],
                    pos=tuple((a + b) / 2 for a, b in zip(fromto[:3], fromto[3:])))
    body.add("geom", contype=0, conaffinity=0, mass=0, **geom)


def tie(root, joint, to, ratio: float) -> None:
    """Constrain ``joint`` = ratio * ``to`` (the rolling condition)."""
    root.equality.add("joint", name=f"{joint.name}_tie", joint1=joint, joint2=to,
                      polycoef=(0, ratio, 0, 0, 0),
                      solref=EQUALITY_SOLREF, solimp=EQUALITY_SOLIMP)


def motor(root, name: str, joint, gear: float = 1.0) -> None:
    """An unlimited motor driving ``joint`` (gear 1: the thesis's input)."""
    root.actuator.add("motor", name=name, joint=joint, gear=(gear,), ctrllimited=False)


def xml(root) -> str:
    """The MJCF text of a PyMJCF root that PyMJCF itself reads back, as MuJoCo does.

    PyMJCF writes its top-level default class as ``<default><default class="/">``
    and then refuses the name it wrote ("an identifier cannot contain a '/'"; the
    workaround dm_control's maintainers give in google-deepmind/dm_control issue 454):
    the class's contents become the top-level default's, MuJoCo's class "main", and
    the elements of that class no longer name it."""
    import xml.etree.ElementTree as ET

    tree = ET.fromstring(root.to_xml_string())
    outer = tree.find("default")
    inner = None if outer is None else outer.find("default[@class='/']")
    if inner is not None:
        outer.remove(inner)
        outer.extend(list(inner))
        if not len(outer):
            tree.remove(outer)
    for element in tree.iter():  # elements of the top-level class need not name it
        for key in ("class", "childclass"):
            if element.get(key) == "/":
                del element.attrib[key]
    ET.indent(tree)
    return ET.tostring(tree, encoding="unicode") + "\n"


def compile_model(root):
    """The MjModel of a PyMJCF root; a model MuJoCo rejects is bad input, named."""
    import mujoco

    from ..errors import InputError

    try:
        return mujoco.MjModel.from_xml_string(root.to_xml_string(), root.get_assets())
    except ValueError as exc:  # MuJoCo's compiler names the element at fault
        message = " ".join(str(exc).split())
        raise InputError(f"model {root.model}", f"MuJoCo rejects it: {message} "
                         f"({_likely_cause(message)}: check the parameters that set it)") from None


def _likely_cause(message: str) -> str:
    """What in the parameters a MuJoCo compiler error points at."""
    if "too close" in message or "size" in message:
        return "a length or size below what MuJoCo can place (about 1e-7 m)"
    if "mass" in message or "inertia" in message:
        return "a mass or inertia below MuJoCo's minimum of 1e-15"
    return "a body placed impossibly"
