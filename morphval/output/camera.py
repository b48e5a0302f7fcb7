"""Offscreen views of a system's MuJoCo model, and cameras that frame its motion.

Camera (``SystemView.plan_camera``). A free camera looks at the thesis's
X-Y plane face on: MuJoCo's x-z plane seen along +y (azimuth 90, elevation 0)
for the planar systems; for the rotary pendulum, the pendulum's swing plane
seen from outside the arm's circle, 20 degrees off the arm's line so that the
arm does not hide behind the pendulum. A load that swings in two axes (a
spatial framing: the cranes, the two-axis pendulums) is seen 30 degrees off
either and 20 degrees from above (the sky still in the image's top rows), where
a sway along each horizontal axis moves it on screen by 0.88 and 0.58 of its
length, in directions 42 degrees apart (``sway_view``); face on, a sway along
the line of sight would not show at all. What is kept in view is a short list of
world points per system (the system's ``framing``): the moving parts (ball; cart and bob;
arm tip and bob; elbow and bob) and, where it is near, the fixed pivot.
Everything is sized by the system's reference length (ball radius R_o,
pendulum length l, second link L2), never by R or L1: the view's half-height
is at least ``min_half`` reference lengths and grows to hold the motion. If
all points over the whole rollout, pivot included, fit in ``anchor_half``
reference lengths (the whole pendubot at its defaults), or the moving points
alone fit in ``max_half`` (the pivot is far: the hub of a 1 km arm), the
camera stays put, so that translation is seen as translation; failing that,
it follows the moving points frame by frame. Whatever it chooses, the moving parts
(the box of the moving points, its diagonal on screen at its largest over the
rollout) span at least ``FILL`` of the image height: a view that would show
them smaller drops the anchors (a pivot is near only where that still holds:
not the foot of a boom 5 cable lengths long), or takes tighter margins, or
follows them; a single moving point (the ball) has no size to fill. Panels
matched to one half-height (``at_least``) keep it. The top of the image is kept
clear for the label. Near and far clipping planes are set from the camera
distance, because MuJoCo's default (a fraction of the model's extent) would
clip a 1 m scene inside a 1 km model. For display only (the rendering model
never steps): capsules thicker than ``LINK_RADIUS`` reference lengths are
thinned (a 1 km link drawn 2 % of its length thick would swallow the 0.5 m
link at its end), those thinner than ``LINK_MIN_PX`` pixels thickened and
spheres (bobs) smaller than ``SPHERE_MIN_PX`` pixels enlarged; the floor is
put at the bottom of the image (at the depth of the framed points) or below
the lowest point reached, whichever is lower (a hanging pendulum would hide
under it); and the swinging link and bob of the
planar pendulums are drawn a little nearer the camera than the cart or the
first link, which they would otherwise pass behind.

Scene (display only). Every view has a sky, the lights of
``mjcf_util.scene`` and a floor: a model without a plane gets one; every
plane wears one checker of ``FLOOR_TILE`` reference lengths a square and is
stretched under the whole view, so that it reads as a floor at any scale.
A cylinder much larger than the reference length (the ball's arc of radius R)
is drawn as a fine polygon (``FINE_SAG``), since MuJoCo's 28-sided built-in
cylinder would show the ball floating above a flat facet.

Limit. OpenGL draws in float32, whose spacing at a distance X from the origin
is X * 6e-8 to X * 1.2e-7: far from the origin the picture of a part a reference
length big jitters and comes apart. Measured at 320x240 for each morphing
system at growth values of 1e3 to 1e9 reference lengths, six states each, as
the shift of the red bob's (ball's) centroid from where it lies at 1e3,
relative to its float64 projection: at most 0.4 px up to 1e5, 0.6 px at 3e5,
1-2 px at 1e6 (the elbow's cap and the rod's end visibly off), 3-5 px at 3e6,
up to 21 px at 1e7 (the rotary pendulum's bob and the arms' second link come
off, the ball sinks into its arc) and from 1e8 the rotary pendulum's bob is
gone and the floor with it. ``SystemView`` refuses (``InputError``) a system
whose growth parameter, or whose model's bodies at rest, lie beyond
``MAX_RENDER_EXTENT`` = 1e5 reference lengths (a decade below the first
artefacts); ``check_extent`` says so before any simulation.

Speed: software rendering at 320x240 runs ~25 fps with MuJoCo's defaults and
~400 fps (sky and floor included) with shadows, reflections and offscreen
multisampling off and the floor drawn as few quads.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco loads GL: headless rendering

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from ..errors import InputError  # noqa: E402
from ..sim.plant import reduction  # noqa: E402
from ..systems import System  # noqa: E402
from ..systems import mjcf_util as mu  # noqa: E402
from .offscreen import Renderer  # noqa: E402


class RenderUnavailable(RuntimeError):
    """No OpenGL context could be created (headless machine without EGL/OSMesa)."""


#: displayed capsule radius at most this many reference lengths
LINK_RADIUS = 0.1
#: rotary pendulum: camera azimuth off the arm's line, degrees; elevation
ROTARY_AZIMUTH_OFFSET = 20.0
ROTARY_ELEVATION = -5.0
#: a load swinging in two axes (``Framing.spatial``): the view turned this far off face on
#: (off the arm's line under an arm), degrees, and looking this far down, so that a sway
#: along either horizontal axis moves the load on screen, in directions apart
#: (``sway_view``: along the view's axis, face on, it would not move at all)
SPATIAL_AZIMUTH_OFFSET, SPATIAL_ELEVATION = 30.0, -20.0
#: a fixed azimuth while the arm's angle stays within this of its mean, degrees
ROTARY_FIXED_SPREAD = 45.0
#: the view holds the points' box times MARGIN, plus PAD reference lengths
MARGIN, PAD = 1.25, 0.3
#: the moving parts (the box of the framed moving points, its diagonal, at its largest over
#: the frames) span at least FILL of the image height: a view that would show them smaller
#: drops the anchors (a pivot 5 lengths away is not near) or follows them, and is cut to
#: FILL_MARGIN times their box; 0.4 of the points' box gives >= 1/3 of the drawn parts'
#: pixels (the bob's sphere and the rod's caps add; ``tests/test_render.py`` measures it)
FILL, FILL_MARGIN = 0.4, 1.1
#: the display floor lies at least this many reference lengths below the lowest point
FLOOR_GAP = 0.5
#: ``front`` geoms come this much nearer the camera: metres + reference lengths
FRONT_SHIFT = (0.06, 0.2)
#: displayed capsule radius at least this many pixels at the framed depth (a 2 cm link
#: in a 6 m view would be drawn 1-2 px wide and break up into dashes without multisampling)
LINK_MIN_PX = 1.6
#: likewise a sphere (a bob) at least this many pixels in radius
SPHERE_MIN_PX = 3.0
#: the largest growth value (and distance of a body from the origin at the model's
#: rest state) that renders, in reference lengths: a decade below the first
#: artefacts (1e6) of float32 OpenGL; see the module docstring
MAX_RENDER_EXTENT = 1e5
#: the floor's checker squares, reference lengths; its half-size, camera distances
FLOOR_TILE, FLOOR_REACH = 1.0, 400.0
#: cylinders wider than FINE_RADIUS reference lengths are drawn with facets at most
#: FINE_SAG reference lengths inside the true surface (at most FINE_MAX_SIDES sides)
FINE_RADIUS, FINE_SAG, FINE_MAX_SIDES = 5.0, 0.01, 8192


def extent_ratio(system: System) -> tuple[str, float, float]:
    """(parameter, value [m], value in reference lengths) of what sets the view's extent:
    the growth parameter of a morphing system; ("reference", ref, 1) otherwise."""
    name = system.growth_parameter
    if name:
        value = float(getattr(system.params, name))
        return name, value, value / system.reference()
    return "reference", system.reference(), 1.0


def check_extent(system: System) -> None:
    """InputError unless ``system`` lies within MAX_RENDER_EXTENT reference lengths
    (the growth parameter, by name; callers can check before simulating)."""
    name, value, ratio = extent_ratio(system)
    if ratio > MAX_RENDER_EXTENT:
        ref = system.reference()
        raise InputError(name, f"rendering holds at most {MAX_RENDER_EXTENT:g} reference "
                         f"lengths ({system.reference_length} = {ref:g} m), i.e. {name} <= "
                         f"{MAX_RENDER_EXTENT * ref:g} m (float32 OpenGL breaks beyond); got "
                         f"{value:g} m = {ratio:.4g} {system.reference_length}")


def _check_bodies(model: mujoco.MjModel, system: System, scale: float) -> None:
    """InputError if a body lies beyond MAX_RENDER_EXTENT reference lengths at rest."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    far = np.linalg.norm(data.xpos, axis=1) / scale
    b = int(np.argmax(far))
    if far[b] > MAX_RENDER_EXTENT * (1 + 1e-9):
        raise InputError("model extent", f"rendering holds bodies within {MAX_RENDER_EXTENT:g} "
                         f"reference lengths of the origin ({system.reference_length} = "
                         f"{scale:g} m); body {model.body(b).name or b} of {system.name} is at "
                         f"{far[b]:.4g}")


def _fine_cylinder(root, geom, scale: float) -> None:
    """Replace the PyMJCF cylinder ``geom`` by a mesh of many sides (display only)."""
    radius, half = float(geom.size[0]), float(geom.size[1])
    sides = math.pi * math.sqrt(radius / (2 * FINE_SAG * scale))
    sides = int(min(max(64, math.ceil(sides)), FINE_MAX_SIDES))
    a = 2 * math.pi * np.arange(sides) / sides
    ring = np.column_stack([radius * np.cos(a), radius * np.sin(a)])
    vert = np.vstack([np.column_stack([ring, np.full(sides, -half)]),
                      np.column_stack([ring, np.full(sides, half)])])
    i = np.arange(sides)
    j = (i + 1) % sides
    faces = [np.column_stack([i, j, sides + j]), np.column_stack([i, sides + j, sides + i]),
             np.column_stack([np.zeros(sides - 2, int), i[2:], i[1:-1]]),
             np.column_stack([np.full(sides - 2, sides), sides + i[1:-1], sides + i[2:]])]
    name = f"fine_{geom.name or id(geom)}"
    root.asset.add("mesh", name=name, vertex=vert.ravel(),
                   face=np.vstack(faces).ravel(), maxhullvert=4)
    geom.type, geom.size, geom.mesh = "mesh", None, name
    geom.contype, geom.conaffinity = 0, 0


def display_root(system: System, variant: str):
    """``system``'s PyMJCF model dressed for display (see "Scene" in the module docstring)."""
    scale = system.reference()
    root = system.mjcf(variant)
    if not any(t.type == "skybox" for t in root.asset.find_all("texture")):
        root.asset.add("texture", name="display_sky", type="skybox", builtin="gradient",
                       rgb1=mu.SKY_TOP, rgb2=mu.SKY_HORIZON, width=mu.SKY_SIZE, height=6 * mu.SKY_SIZE)
    if not root.worldbody.find_all("light"):
        root.worldbody.add("light", name="display_sun", pos=(0, -2, 4), dir=(0.3, 0.6, -1),
                           directional=True, castshadow=False)
    root.asset.add("texture", name="display_floor", type="2d", builtin="checker",
                   rgb1=mu.FLOOR_RGB[0], rgb2=mu.FLOOR_RGB[1], width=64, height=64)
    repeat = 1.0 / (2 * FLOOR_TILE * scale)  # a checker texture holds 2 x 2 squares
    root.asset.add("material", name="display_floor", texture="display_floor",
                   texrepeat=(repeat, repeat), texuniform=True, reflectance=0)
    geoms = root.find_all("geom")
    planes = [g for g in geoms if g.type == "plane"]
    if not planes:
        planes = [root.worldbody.add("geom", name="display_floor", type="plane",
                                     size=(1, 1, 0.1), contype=0, conaffinity=0)]
    for g in planes:
        g.material, g.rgba = "display_floor", None
    for g in geoms:
        if g.type == "cylinder" and g.size is not None and g.fromto is None \
                and float(g.size[0]) > FINE_RADIUS * scale:
            _fine_cylinder(root, g, scale)
    return root


def _basis(azimuth: float, elevation: float):
    """(forward, right, up) of a MuJoCo free camera (pos = lookat - distance * forward)."""
    a, e = math.radians(azimuth), math.radians(elevation)
    f = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    return f, r, np.cross(r, f)


def sway_view(azimuth: float, elevation: float, axes) -> tuple[list, float]:
    """How a view (``_basis``) shows sways along the horizontal unit ``axes``: each one's
    screen displacement (right, up) per unit, and the angle between the first two on
    screen, degrees (0: the two sways look alike)."""
    _, r, u = _basis(azimuth, elevation)
    shown = [np.array([np.dot(a, r), np.dot(a, u)]) for a in np.asarray(axes, float)]
    a, b = shown[0], shown[1]
    cos = np.dot(a, b) / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-300)
    return shown, float(np.degrees(np.arccos(np.clip(abs(cos), 0.0, 1.0))))


@dataclass
class CameraPlan:
    """Per-frame free cameras for one view and how they were chosen."""

    cameras: list
    mode: str          # "fixed" (with or without the anchors) or "follow"
    half: float        # half-height of the image at the lookat depth, metres
    distance: float
    half_ref: float    # half-height of the framed region (below the label), reference lengths
    anchors: bool


class SystemView:
    """A system's MuJoCo model, placed at thesis states and rendered offscreen."""

    def __init__(self, system: System, variant: str = "joint", width: int = 480,
                 height: int = 360, behind: bool = False):
        """``behind``: see the thesis's plane from its back (+y), where its
        counterclockwise turns clockwise (to match a target whose coordinates
        are the mirror image; see ``render_side_by_side``)."""
        if variant not in system.variants:
            raise ValueError(f"variant of {system.name} must be one of "
                             f"{', '.join(system.variants)}, got {variant!r}")
        if not system.framing.moving:
            raise ValueError(f"system {system.name!r} has no camera framing")
        self.system, self.variant, self.behind = system, variant, bool(behind)
        self.width, self.height = int(width), int(height)
        self.focus = system.framing
        self.scale = system.reference()
        self.n = len(system.coordinates)
        check_extent(system)
        m = self.model = mu.compile_model(display_root(system, variant))
        _check_bodies(m, system, self.scale)
        m.vis.quality.shadowsize = 0
        m.vis.quality.offsamples = 0
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, self.width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, self.height)
        self._capsules = {}
        for g in range(m.ngeom):  # display only: this model never steps
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
                m.geom_size[g][0] = min(m.geom_size[g][0], LINK_RADIUS * self.scale)
                self._capsules[g] = float(m.geom_size[g][0])
        self._spheres = {g: float(m.geom_size[g][0]) for g in range(m.ngeom)
                         if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE}
        for name in self.focus.front:  # planar hinges turn about y: body y is world y
            # (a spatial framing has no front: its links leave the plane)
            shift = FRONT_SHIFT[0] + FRONT_SHIFT[1] * self.scale
            m.geom(name).pos[1] += shift if self.behind else -shift
        self._floors = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE
                        and m.geom_bodyid[g] == 0]
        self.data = mujoco.MjData(m)
        self.J = reduction(m, self.n) if variant == "joint" else None
        self._renderer = None

    # ---- state -----------------------------------------------------------
    def set_state(self, q, qd=None) -> None:
        """Place the model at the dimensional thesis state (q, qd)."""
        q = np.asarray(q, float)
        qd = np.zeros(self.n) if qd is None else np.asarray(qd, float)
        if self.J is not None:
            self.data.qpos[:], self.data.qvel[:] = self.J @ q, self.J @ qd
        else:
            self.system.contact_set_state(self.model, self.data, q, qd)
        mujoco.mj_forward(self.model, self.data)
        # MuJoCo places the world body's geoms once, at reset: the display floor moves
        self.data.geom_xpos[self._floors] = self.model.geom_pos[self._floors]

    def moving_points(self) -> np.ndarray:
        pts = []
        for kind, name in self.focus.moving:
            pts.append((self.data.geom(name) if kind == "geom" else self.data.body(name)).xpos)
        return np.array(pts, float)

    def anchor_points(self) -> np.ndarray:
        return np.array(self.focus.anchors, float).reshape(-1, 3)

    # ---- camera ----------------------------------------------------------
    def _angles(self, P):
        """Per-frame (azimuth, elevation) and whether the azimuth is fixed: face on to the
        plane, or turning with the arm; a ``spatial`` framing's view is turned
        SPATIAL_AZIMUTH_OFFSET off and looks SPATIAL_ELEVATION down (``sway_view``), off
        the arm's line, or, without an arm, off the world's y-z plane: the view of an arm
        along +x, so that a target's cart along the tangent +y (``limit``'s slide at
        phi* = 0) is seen as its slewing original is."""
        k = len(P)
        spatial = self.focus.spatial
        behind = 180.0 if self.behind else 0.0
        if not self.focus.rotary:  # spatial: as the rotary view of an arm along +x
            az = 180.0 + SPATIAL_AZIMUTH_OFFSET if spatial else 90.0
            return np.full(k, az + behind), SPATIAL_ELEVATION if spatial else 0.0, True
        tip = P[:, 0, :2]
        psi = np.degrees(np.arctan2(tip[:, 1], tip[:, 0]))
        mean = math.degrees(math.atan2(np.mean(np.sin(np.radians(psi))),
                                       np.mean(np.cos(np.radians(psi)))))
        spread = np.max(np.abs((psi - mean + 180.0) % 360.0 - 180.0))
        fixed = spread <= ROTARY_FIXED_SPREAD
        az = np.full(k, mean) if fixed else psi
        if spatial:
            return az + 180.0 + SPATIAL_AZIMUTH_OFFSET + behind, SPATIAL_ELEVATION, fixed
        return az + 180.0 + ROTARY_AZIMUTH_OFFSET + behind, ROTARY_ELEVATION, fixed

    def screen_shift(self, q_a, q_b) -> float:
        """How far right on screen the first moving point goes from state q_a to q_b (m)."""
        P = []
        for q in (q_a, q_b):
            self.set_state(q)
            P.append(self.moving_points())
        P = np.array(P)
        az, el, _ = self._angles(P)
        _, r, _ = _basis(az[0], el)
        return float((P[1, 0] - P[0, 0]) @ r)

    def plan_camera(self, qs, qds=None, at_least: float | None = None,
                    top_reserve: float = 0.0, bottom_reserve: float = 0.0) -> CameraPlan:
        """Free cameras framing the states ``qs`` (one per frame; see the module docstring).

        ``at_least``: a least half-height in reference lengths (to match two
        views); ``top_reserve``: the fraction of the image height at the top
        kept clear of the framed points (for the label), ``bottom_reserve``
        the same at the bottom (for a banner); together at most 0.6. Also
        places the display model's floor (see the module docstring).
        """
        qs = np.atleast_2d(np.asarray(qs, float))
        qds = np.zeros_like(qs) if qds is None else np.atleast_2d(np.asarray(qds, float))
        P = []
        for q, qd in zip(qs, qds):
            self.set_state(q, qd)
            P.append(self.moving_points())
        P = np.array(P)  # frames x points x 3
        A = self.anchor_points()
        az, el, fixed_az = self._angles(P)
        aspect = self.width / self.height
        lo_half = self.scale * max(self.focus.min_half, at_least or 0.0)
        hi_half = self.scale * max(self.focus.max_half, at_least or 0.0)
        anchor_half = self.scale * max(self.focus.anchor_half, at_least or 0.0)
        pad = PAD * self.scale
        tr = min(max(top_reserve, 0.0), 0.4)
        br = min(max(bottom_reserve, 0.0), 0.6 - tr)
        free = 1.0 - tr - br  # the fraction of the image height the framed points get

        def box(uv):  # half-height just holding 2-D points uv (..., 2)
            uv = uv.reshape(-1, 2)
            span = uv.max(axis=0) - uv.min(axis=0)
            return max(span[1] / 2, span[0] / 2 / aspect)

        def needed(uv):  # with the margins, at most ``cap`` where the box fits in it
            h = box(uv) * MARGIN + pad
            return min(h, cap) if box(uv) * FILL_MARGIN <= cap else h

        def lookat(uv, f, r, u, depth, half):
            c = (uv.reshape(-1, 2).max(axis=0) + uv.reshape(-1, 2).min(axis=0)) / 2
            return c[0] * r + (c[1] + half * (tr - br) / free) * u + depth * f

        # matched panels (``at_least``) share one scale even where that fills less
        cap = max(self._fill_half(P, az, el, free), self.scale * (at_least or 0.0))
        lo_half = min(lo_half, cap)
        mode, half, with_anchors, centres = "follow", None, False, None
        if fixed_az:
            f, r, u = _basis(az[0], el)
            B = np.stack([r, u])
            uv_moving = P @ B.T
            depth = float(np.mean(P @ f))
            for use_anchors in ((True, False) if len(A) else (False,)):
                uv = np.concatenate([uv_moving.reshape(-1, 2), A @ B.T]) if use_anchors \
                    else uv_moving.reshape(-1, 2)
                h = needed(uv)
                if h <= min(anchor_half if use_anchors else hi_half, cap):
                    mode, half, with_anchors = "fixed", max(h, lo_half), use_anchors
                    centres = [lookat(uv, f, r, u, depth, half)] * len(P)
                    break
        if mode == "follow":
            bases = [_basis(a, el) for a in az]
            half = max([lo_half] + [needed(P[i] @ np.stack(b[1:]).T)
                                    for i, b in enumerate(bases)])
            centres = [lookat(P[i] @ np.stack([r, u]).T, f, r, u, float(np.mean(P[i] @ f)), half)
                       for i, (f, r, u) in enumerate(bases)]
        full_half = half / free
        distance = full_half / math.tan(math.radians(self.model.vis.global_.fovy) / 2)
        cams = [self._camera(centres[i], distance, az[i], el) for i in range(len(P))]
        # clip planes from the camera, not from the (possibly 1 km) model extent
        extent = self.model.stat.extent
        self.model.vis.map.znear = distance / 100.0 / extent
        self.model.vis.map.zfar = distance * 1000.0 / extent
        # the floor: at the bottom of the image at the lookat depth (so it lies behind
        # everything framed and fills the lower image to the horizon) or lower, and
        # below the lowest point reached; centred under the views, wide
        at = np.array(centres)
        lowest = float(P[..., 2].min())
        if with_anchors:
            lowest = min(lowest, float(A[:, 2].min()))
        floor = min(lowest - FLOOR_GAP * self.scale, float(at[:, 2].min()) - full_half)
        reach = FLOOR_REACH * distance + float(np.ptp(at[:, :2], axis=0).max())
        metre_per_px = 2 * full_half / self.height
        for g, radius in self._capsules.items():
            self.model.geom_size[g][0] = max(radius, LINK_MIN_PX * metre_per_px)
        for g, radius in self._spheres.items():
            self.model.geom_size[g][0] = max(radius, SPHERE_MIN_PX * metre_per_px)
        for g in self._floors:
            self.model.geom_pos[g] = (*at[:, :2].mean(axis=0), floor)
            self.model.geom_size[g] = (reach, reach, reach / 8)  # few quads: cheap to draw
        return CameraPlan(cams, mode, float(full_half), float(distance),
                          float(half / self.scale), bool(with_anchors))

    @staticmethod
    def _fill_half(P, az, el, free: float) -> float:
        """The largest half-height of the framed region (metres) at which the moving
        parts' box (its diagonal on screen, at its largest over the frames ``P``) spans
        FILL of the image; infinite for a single moving point (a ball: no size to fill)."""
        if P.shape[1] < 2:
            return math.inf
        size = 0.0
        for i, a in enumerate(az):
            _, r, u = _basis(a, el)
            uv = P[i] @ np.stack([r, u]).T
            size = max(size, float(np.linalg.norm(uv.max(axis=0) - uv.min(axis=0))))
        return size * free / (2 * FILL) if size > 0 else math.inf

    @staticmethod
    def _camera(lookat, distance, azimuth, elevation) -> mujoco.MjvCamera:
        cam = mujoco.MjvCamera()
        cam.type = mujoco.mjtCamera.mjCAMERA_FREE
        cam.lookat[:] = lookat
        cam.distance, cam.azimuth, cam.elevation = distance, azimuth, elevation
        return cam

    def project(self, point, cam: mujoco.MjvCamera):
        """(column, row, depth) of world ``point`` in this view's image through ``cam``
        (column and row as array indices, depth along the view in metres)."""
        f, r, u = _basis(cam.azimuth, cam.elevation)
        rel = np.asarray(point, float) - (np.array(cam.lookat) - cam.distance * f)
        depth = float(rel @ f)
        t = math.tan(math.radians(self.model.vis.global_.fovy) / 2)
        # pixel indices: pixel (0, 0) covers [0, 1) x [0, 1), so its centre is 0.5
        x = self.width / 2 + (rel @ r) / (depth * t) * self.height / 2 - 0.5
        y = self.height / 2 - (rel @ u) / (depth * t) * self.height / 2 - 0.5
        return float(x), float(y), depth

    # ---- rendering ---------------------------------------------------------
    @property
    def renderer(self) -> Renderer:
        if self._renderer is None:
            self._renderer = make_renderer(self.model, self.height, self.width)
            self._option = mujoco.MjvOption()
        return self._renderer

    def render(self, cam: mujoco.MjvCamera) -> np.ndarray:
        """The current state through ``cam``: height x width x 3 uint8."""
        renderer = self.renderer
        renderer.update_scene(self.data, cam, self._option)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        return renderer.render()

    def segmentation(self, cam: mujoco.MjvCamera) -> np.ndarray:
        """The current state through ``cam`` as the id of the body each pixel shows
        (height x width ints; -1: sky or no geom)."""
        renderer = self.renderer
        renderer.update_scene(self.data, cam, self._option)
        ids, types = np.moveaxis(renderer.segmentation(), -1, 0)
        # a plain int: numpy compares an array with MuJoCo's enum object by object
        geom = (types == int(mujoco.mjtObj.mjOBJ_GEOM)) & (ids >= 0)
        return np.where(geom, self.model.geom_bodyid[np.where(geom, ids, 0)], -1)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def make_renderer(model: mujoco.MjModel, height: int, width: int) -> Renderer:
    """An offscreen ``Renderer`` in the thread's GL context (``offscreen``), or
    RenderUnavailable saying why no GL context exists."""
    try:
        return Renderer(model, height, width)
    except Exception as exc:  # EGL/OSMesa/GLFW failures come as many types
        backend = os.environ.get("MUJOCO_GL", "(unset)")
        raise RenderUnavailable(
            f"cannot create an OpenGL context for rendering (MUJOCO_GL={backend}): "
            f"{type(exc).__name__}: {exc}. Headless machines need MUJOCO_GL=egl "
            "(libegl1) or osmesa (libosmesa6), set before mujoco is imported.") from exc


def gl_available() -> bool:
    """Whether an offscreen GL context can be made here (for tests to skip on)."""
    try:
        model = mujoco.MjModel.from_xml_string("<mujoco/>")
        make_renderer(model, 16, 16).close()
    except RenderUnavailable:
        return False
    return True
