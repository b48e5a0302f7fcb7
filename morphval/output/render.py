"""Headless video of rollouts: one system, or a morphing system beside its target.

``render_trajectory`` replays a ``simulate.Trajectory`` (any engine; form
``full``, ``dimensionless`` or ``morphed``) through the system's MuJoCo model
and writes an H.264 mp4. ``render_side_by_side`` rolls a morphing system (at
a growth value of R or L1) and its target out in MuJoCo from the same
dimensionless state and writes both views side by side at matched
dimensionless time.

Replay. A dimensionless trajectory is mapped back to dimensional coordinates
with its system's ``scaling()``; a morphed one with the target's, at
``target_params(family)``, and is shown as the target's model. Each frame
(every 1/fps of trajectory time: seconds for ``full``, t/gamma otherwise)
linearly interpolates the samples, places the model (joint variant: qpos = J
q of ``plant.reduction``; contact variant: ``contact_set_state``) and runs
``mj_forward``. A trajectory that diverged freezes at its last state, labelled.

Camera (``SystemView.plan_camera``). A free camera looks at the thesis's
X-Y plane face on: MuJoCo's x-z plane seen along +y (azimuth 90, elevation 0)
for the planar systems; for the rotary pendulum, the pendulum's swing plane
seen from outside the arm's circle, 20 degrees off the arm's line so that the
arm does not hide behind the pendulum. What is kept in view is a short list of
world points per system (``FOCUS``): the moving parts (ball; cart and bob;
arm tip and bob; elbow and bob) and, where it is near, the fixed pivot.
Everything is sized by the system's reference length (ball radius R_o,
pendulum length l, second link L2), never by R or L1: the view's half-height
is at least ``min_half`` reference lengths and grows to hold the motion. If
all points over the whole rollout, pivot included, fit in ``anchor_half``
reference lengths (the whole pendubot at its defaults), or the moving points
alone fit in ``max_half`` (the pivot is far: the hub of a 1 km arm), the
camera stays put, so that translation is seen as translation; failing that,
it follows the moving points frame by frame. The top of the image is kept
clear for the label. Near and far clipping planes are set from the camera
distance, because MuJoCo's default (a fraction of the model's extent) would
clip a 1 m scene inside a 1 km model. For display only (the rendering model
never steps): capsules thicker than ``LINK_RADIUS`` reference lengths are
thinned (a 1 km link drawn 2 % of its length thick would swallow the 0.5 m
link at its end), the floor is lowered below the lowest point reached (a
hanging pendulum would hide under it), and the swinging link and bob of the
planar pendulums are drawn a little nearer the camera than the cart or the
first link, which they would otherwise pass behind.

Speed (STACK.md): shadows, reflections and offscreen multisampling are off.
"""
from __future__ import annotations

import functools
import math
import os
import time
from dataclasses import dataclass

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco loads GL (STACK.md)

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from ..systems import mjcf_util as mu
from ..checks.morph import REFERENCE  # noqa: E402
from ..sim.plant import reduction  # noqa: E402
from ..sim.simulate import Trajectory, simulate  # noqa: E402
from ..systems import MORPHS, SYSTEMS, System  # noqa: E402


class RenderUnavailable(RuntimeError):
    """No OpenGL context could be created (headless machine without EGL/OSMesa)."""


# --------------------------------------------------------------------------
# What each system's camera keeps in view.
@dataclass(frozen=True)
class Focus:
    """The points a view keeps framed and the lengths that size it.

    ``moving``: (kind, name) of the moving parts, kind ``geom`` or ``body``
    (their world positions); ``anchors``: fixed world points kept in view when
    near (the pivot); ``scale``: the parameter giving the reference length;
    ``min_half``/``max_half``: the view's least half-height and the largest a
    fixed camera may take, in reference lengths; ``anchor_half``: the largest
    with the anchors in view (beyond it they are dropped as far); ``front``:
    geoms drawn nearer the camera than the rest of the plane (the swinging
    link and bob, which would pass behind the cart or the first link).
    """

    moving: tuple
    anchors: tuple = ()
    scale: str = "l"
    min_half: float = 1.5
    max_half: float = 6.0
    anchor_half: float = 20.0
    rotary: bool = False
    front: tuple = ()


_BALL = Focus(moving=(("geom", "ball"),), anchors=((0.0, 0.0, 0.0),), scale="R_o",
              min_half=5.0, max_half=20.0)
_CART = Focus(moving=(("geom", "cart"), ("geom", "bob")), scale="l", front=("rod", "bob"))
_ARM = Focus(moving=(("body", "link2"), ("geom", "bob")), anchors=((0.0, 0.0, 0.0),),
             scale="L2", front=("link2", "bob"))
FOCUS = {
    "ball_beam": _BALL,
    "ball_arc": _BALL,
    "cart_pole": _CART,
    "cart_pole_fa": _CART,
    "rotary_pendulum": Focus(moving=(("body", "pole"), ("geom", "bob")), scale="l", rotary=True),
    "pendubot": _ARM,
    "two_link": _ARM,
}
#: reference length of each system (the target's dimensionless length unit)
REFERENCE_LENGTH = {name: f.scale for name, f in FOCUS.items()}
#: displayed capsule radius at most this many reference lengths
LINK_RADIUS = 0.1
#: rotary pendulum: camera azimuth off the arm's line, degrees; elevation
ROTARY_AZIMUTH_OFFSET = 20.0
ROTARY_ELEVATION = -5.0
#: a fixed azimuth while the arm's angle stays within this of its mean, degrees
ROTARY_FIXED_SPREAD = 45.0
#: the view holds the points' box times MARGIN, plus PAD reference lengths
MARGIN, PAD = 1.25, 0.3
#: the display floor lies at least this many reference lengths below the lowest point
FLOOR_GAP = 0.5
#: ``front`` geoms come this much nearer the camera: metres + reference lengths
FRONT_SHIFT = (0.06, 0.2)


def _basis(azimuth: float, elevation: float):
    """(forward, right, up) of a MuJoCo free camera (pos = lookat - distance * forward)."""
    a, e = math.radians(azimuth), math.radians(elevation)
    f = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    r = np.cross(f, [0.0, 0.0, 1.0])
    r /= np.linalg.norm(r)
    return f, r, np.cross(r, f)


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
        if system.name not in FOCUS:
            raise ValueError(f"no camera framing for system {system.name!r}")
        self.system, self.variant, self.behind = system, variant, bool(behind)
        self.width, self.height = int(width), int(height)
        self.focus = FOCUS[system.name]
        self.scale = float(getattr(system.params, self.focus.scale))
        self.n = len(system.coordinates)
        m = self.model = mu.compile_model(system.mjcf(variant))
        m.vis.quality.shadowsize = 0
        m.vis.quality.offsamples = 0
        m.vis.global_.offwidth = max(m.vis.global_.offwidth, self.width)
        m.vis.global_.offheight = max(m.vis.global_.offheight, self.height)
        for g in range(m.ngeom):  # display only: this model never steps
            if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
                m.geom_size[g][0] = min(m.geom_size[g][0], LINK_RADIUS * self.scale)
        for name in self.focus.front:  # planar hinges turn about y: body y is world y
            shift = FRONT_SHIFT[0] + FRONT_SHIFT[1] * self.scale
            m.geom(name).pos[1] += shift if self.behind else -shift
        self._floor_z = {g: float(m.geom_pos[g][2]) for g in range(m.ngeom)}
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

    def moving_points(self) -> np.ndarray:
        pts = []
        for kind, name in self.focus.moving:
            pts.append((self.data.geom(name) if kind == "geom" else self.data.body(name)).xpos)
        return np.array(pts, float)

    def anchor_points(self) -> np.ndarray:
        return np.array(self.focus.anchors, float).reshape(-1, 3)

    # ---- camera ----------------------------------------------------------
    def _angles(self, P):
        """Per-frame (azimuth, elevation) and whether the azimuth is fixed."""
        k = len(P)
        if not self.focus.rotary:
            return np.full(k, 270.0 if self.behind else 90.0), 0.0, True
        tip = P[:, 0, :2]
        psi = np.degrees(np.arctan2(tip[:, 1], tip[:, 0]))
        mean = math.degrees(math.atan2(np.mean(np.sin(np.radians(psi))),
                                       np.mean(np.cos(np.radians(psi)))))
        spread = np.max(np.abs((psi - mean + 180.0) % 360.0 - 180.0))
        fixed = spread <= ROTARY_FIXED_SPREAD
        az = np.full(k, mean) if fixed else psi
        az = az + 180.0 + ROTARY_AZIMUTH_OFFSET + (180.0 if self.behind else 0.0)
        return az, ROTARY_ELEVATION, fixed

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
                    top_reserve: float = 0.0) -> CameraPlan:
        """Free cameras framing the states ``qs`` (one per frame; see the module docstring).

        ``at_least``: a least half-height in reference lengths (to match two
        views); ``top_reserve``: the fraction of the image height at the top
        kept clear of the framed points (for the label). Also lowers the
        display model's floor below the lowest point reached, so that a
        hanging pendulum is not hidden under it.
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

        def needed(uv):  # half-height holding 2-D points uv (..., 2)
            uv = uv.reshape(-1, 2)
            span = uv.max(axis=0) - uv.min(axis=0)
            return max(span[1] / 2, span[0] / 2 / aspect) * MARGIN + pad

        def lookat(uv, f, r, u, depth, half):
            c = (uv.reshape(-1, 2).max(axis=0) + uv.reshape(-1, 2).min(axis=0)) / 2
            return c[0] * r + (c[1] + half * tr / (1 - tr)) * u + depth * f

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
                if h <= (anchor_half if use_anchors else hi_half):
                    mode, half, with_anchors = "fixed", max(h, lo_half), use_anchors
                    centres = [lookat(uv, f, r, u, depth, half)] * len(P)
                    break
        if mode == "follow":
            bases = [_basis(a, el) for a in az]
            half = max([lo_half] + [needed(P[i] @ np.stack(b[1:]).T)
                                    for i, b in enumerate(bases)])
            centres = [lookat(P[i] @ np.stack([r, u]).T, f, r, u, float(np.mean(P[i] @ f)), half)
                       for i, (f, r, u) in enumerate(bases)]
        full_half = half / (1 - tr)
        distance = full_half / math.tan(math.radians(self.model.vis.global_.fovy) / 2)
        cams = [self._camera(centres[i], distance, az[i], el) for i in range(len(P))]
        # clip planes from the camera, not from the (possibly 1 km) model extent
        extent = self.model.stat.extent
        self.model.vis.map.znear = distance / 100.0 / extent
        self.model.vis.map.zfar = distance * 1000.0 / extent
        floor = float(P[..., 2].min()) - FLOOR_GAP * self.scale
        for g in range(self.model.ngeom):
            if self.model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE:
                self.model.geom_pos[g][2] = min(self._floor_z[g], floor)
        return CameraPlan(cams, mode, float(full_half), float(distance),
                          float(half / self.scale), bool(with_anchors))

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
    def renderer(self) -> mujoco.Renderer:
        if self._renderer is None:
            self._renderer = make_renderer(self.model, self.height, self.width)
            self._option = mujoco.MjvOption()
        return self._renderer

    def render(self, cam: mujoco.MjvCamera) -> np.ndarray:
        """The current state through ``cam``: height x width x 3 uint8."""
        renderer = self.renderer
        renderer.update_scene(self.data, camera=cam, scene_option=self._option)
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
        renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
        return renderer.render()

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def make_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """``mujoco.Renderer``, or RenderUnavailable saying why no GL context exists."""
    try:
        return mujoco.Renderer(model, height, width)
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


# --------------------------------------------------------------------------
# Labels burnt into the frames (PIL's default font).
def _font(height: int):
    from PIL import ImageFont

    size = max(9, round(height / 26))
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: fixed bitmap font
        return ImageFont.load_default()


def burn_label(frame: np.ndarray, lines, font) -> np.ndarray:
    """``lines`` of white text, outlined in black, top left (nothing else is covered)."""
    from PIL import Image, ImageDraw

    lines = [s for s in lines if s]
    if not lines:
        return frame
    step = label_step(font)
    band = min(frame.shape[0], 6 + step * len(lines))
    image = Image.fromarray(np.ascontiguousarray(frame[:band]))  # draw on the top band only
    draw = ImageDraw.Draw(image)
    for i, s in enumerate(lines):
        draw.text((4, 3 + i * step), s, fill=(255, 255, 255), font=font,
                  stroke_width=1, stroke_fill=(0, 0, 0))
    out = frame.copy() if not frame.flags.writeable else frame
    out[:band] = np.asarray(image)
    return out


@functools.lru_cache(maxsize=32)
def label_step(font) -> int:
    """Pixels from one label line to the next."""
    from PIL import Image, ImageDraw

    box = ImageDraw.Draw(Image.new("RGB", (8, 8))).textbbox((0, 0), "Ag", font=font,
                                                           stroke_width=1)
    return box[3] + 2


def _num(x: float) -> str:
    return f"{x:.4g}"


def growth_text(system: System) -> str:
    """E.g. 'R = 1000 m = 4651 l' for a morphing system, '' otherwise."""
    name = system.growth_parameter
    if not name:
        return ""
    value = getattr(system.params, name)
    ref = REFERENCE.get(system.name)
    text = f"{name} = {_num(value)} m"
    if ref:
        text += f" = {_num(value / getattr(system.params, ref))} {ref}"
    return text


def _time_text(t: float, dimensionless: bool, gamma: float | None) -> str:
    if dimensionless:
        return f"t/gamma = {t:7.3f}   t = {t * gamma:.3g} s"
    if gamma:
        return f"t = {t:.3f} s   t/gamma = {t / gamma:.4g}"
    return f"t = {t:.3f} s"


# --------------------------------------------------------------------------
# Video output.
def _check_output(path, fps, width, height) -> str:
    path = os.fspath(path)
    if not path.lower().endswith(".mp4"):
        raise ValueError(f"video path must end in .mp4, got {path!r}")
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise ValueError(f"folder of the video path does not exist: {folder}")
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not (
            math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    for name, v in (("width", width), ("height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 16 or v % 2:
            raise ValueError(f"{name} must be an even integer >= 16 (H.264 4:2:0), got {v!r}")
    return path


class _VideoOut:
    """H.264 mp4 through mediapy and imageio-ffmpeg's ffmpeg, written atomically."""

    def __init__(self, path: str, fps: float, width: int, height: int):
        import imageio_ffmpeg
        import mediapy

        mediapy.set_ffmpeg(imageio_ffmpeg.get_ffmpeg_exe())
        self.path = path
        self.tmp = f"{path[:-4]}.partial-{os.getpid()}.mp4"
        self.writer = mediapy.VideoWriter(self.tmp, (height, width), fps=fps, codec="h264",
                                          crf=18, ffmpeg_args=["-preset", "veryfast",
                                                                "-movflags", "+faststart"])
        self.frames = 0

    def __enter__(self):
        self.writer.__enter__()
        return self

    def add(self, frame: np.ndarray) -> None:
        self.writer.add_image(np.ascontiguousarray(frame))
        self.frames += 1

    def __exit__(self, exc_type, *rest):
        try:
            self.writer.__exit__(exc_type, *rest)
        finally:
            if exc_type is None and os.path.exists(self.tmp):
                os.replace(self.tmp, self.path)
            elif os.path.exists(self.tmp):
                os.remove(self.tmp)


def frame_times(t_end: float, fps: float) -> np.ndarray:
    """0, 1/fps, ... up to t_end, to the nearest frame (a last frame past the end shows the end)."""
    n = int(round(t_end * fps)) + 1
    return np.arange(n) / fps


# --------------------------------------------------------------------------
@dataclass
class _Panel:
    """One view's replay: states per frame, camera plan, label lines."""

    view: SystemView
    q: np.ndarray
    qd: np.ndarray
    times: np.ndarray        # frame times in the trajectory's clock
    dimensionless: bool
    gamma: float | None
    headline: list
    diverged_at: float | None
    plan: CameraPlan | None = None

    def lines(self, i: int) -> list:
        t = self.times[i]
        out = list(self.headline) + [_time_text(t, self.dimensionless, self.gamma)]
        if self.diverged_at is not None and t >= self.diverged_at:
            out.append(f"diverged at {_num(self.diverged_at)}: frozen")
        return out


def _gamma(system: System) -> float | None:
    return system.scaling().gamma if system.dimensionless_applies() else None


def _panel(system: System, traj: Trajectory, times, family, variant, width, height,
           headline, behind: bool = False) -> _Panel:
    """Map ``traj`` (of ``system``) to dimensional states of the model it is shown on."""
    if traj.form == "full":
        shown, dimensionless = system, False
    elif traj.form == "dimensionless":
        shown, dimensionless = system, True
    elif traj.form == "morphed":
        if not system.target:
            raise ValueError(f"{system.name} does not morph; no morphed trajectory to render")
        shown, dimensionless = SYSTEMS[system.target](system.target_params(family)), True
    else:
        raise ValueError(f"trajectory form must be full, dimensionless or morphed, "
                         f"got {traj.form!r}")
    t = np.asarray(traj.t, float)
    q, qd = np.asarray(traj.q, float), np.asarray(traj.qd, float)
    n = len(shown.coordinates)
    if t.ndim != 1 or len(t) == 0 or q.shape != (len(t), n) or qd.shape != (len(t), n):
        raise ValueError(f"trajectory needs t (k,) and q, qd (k, {n}) with k >= 1 samples")
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
        raise ValueError("trajectory holds non-finite states")
    qi = np.column_stack([np.interp(times, t, q[:, j]) for j in range(n)])
    qdi = np.column_stack([np.interp(times, t, qd[:, j]) for j in range(n)])
    if dimensionless:
        qi, qdi = shown.scaling().state_back(qi, qdi)
    variant = variant or traj.variant
    if variant not in shown.variants:
        variant = "joint"
    view = SystemView(shown, variant, width, height, behind=behind)
    diverged = traj.diverged_at if traj.status == "diverged" else None
    return _Panel(view, qi, qdi, np.asarray(times), dimensionless, _gamma(shown),
                  headline, diverged)


def _write(panels, path, fps, width, height, match_framing=False) -> dict:
    """Plan cameras, render every frame of every panel, hstack, encode."""
    font = _font(height)
    lines = max(len(p.lines(len(p.times) - 1)) for p in panels)
    reserve = min(0.3, (lines * label_step(font) + 6) / height)
    for p in panels:
        p.plan = p.view.plan_camera(p.q, p.qd, top_reserve=reserve)
    if match_framing:  # one half-height, in reference lengths, for all panels
        common = max(p.plan.half_ref for p in panels)
        for p in panels:
            p.plan = p.view.plan_camera(p.q, p.qd, at_least=common, top_reserve=reserve)
    frames = len(panels[0].times)
    started = time.perf_counter()
    try:
        with _VideoOut(path, fps, width * len(panels), height) as out:
            for i in range(frames):
                images = []
                for k, p in enumerate(panels):
                    p.view.set_state(p.q[i], p.qd[i])
                    image = burn_label(p.view.render(p.plan.cameras[i]), p.lines(i), font)
                    if k:  # a thin divider
                        image = image.copy()
                        image[:, :2] = 255
                    images.append(image)
                out.add(np.hstack(images) if len(images) > 1 else images[0])
    finally:
        for p in panels:
            p.view.close()
    wall = time.perf_counter() - started
    return {"path": path, "frames": frames, "fps": fps, "width": width * len(panels),
            "height": height, "seconds": frames / fps, "render_seconds": wall,
            "render_fps": frames / wall if wall > 0 else float("inf"),
            "camera": [{"system": p.view.system.name, "mode": p.plan.mode,
                        "half_height_m": p.plan.half, "half_height_ref": p.plan.half_ref,
                        "distance_m": p.plan.distance, "anchors": p.plan.anchors}
                       for p in panels]}


def _resolve(system, traj: Trajectory | None = None) -> System:
    if isinstance(system, System):
        return system
    if isinstance(system, str):
        if system not in SYSTEMS:
            raise ValueError(f"unknown system {system!r}; known: {', '.join(SYSTEMS)}")
        cls = SYSTEMS[system]
        if traj is None or not traj.params:
            return cls()
        if traj.system != system:
            raise ValueError(f"trajectory is of {traj.system}, not {system}")
        try:
            return cls(cls.Params(**traj.params))
        except TypeError as exc:
            raise ValueError(f"trajectory parameters do not fit {system}: {exc}") from None
    raise ValueError(f"system must be a System or a system name, got {system!r}")


def render_trajectory(system, traj: Trajectory, path, *, fps: float = 30, width: int = 480,
                      height: int = 360, label: str | None = None, variant: str | None = None,
                      family: str | None = None) -> dict:
    """Replay ``traj`` of ``system`` (a System, or a name: then ``traj.params``) to an mp4.

    Frames come every 1/fps of the trajectory's clock (seconds for form
    ``full``, t/gamma otherwise), so a dimensionless rollout plays one
    dimensionless time unit per second. ``variant`` defaults to the
    trajectory's; ``family`` is the growth family of a ``morphed`` trajectory
    (shown as the target's model at ``target_params(family)``). ``label``
    replaces the headline (system and growth parameter). Returns path, frames,
    fps, width, height, seconds (of video) and the render speed and camera.
    """
    path = _check_output(path, fps, width, height)
    if not isinstance(traj, Trajectory):
        raise ValueError(f"traj must be a simulate.Trajectory, got {type(traj).__name__}")
    system = _resolve(system, traj)
    if traj.system != system.name:
        raise ValueError(f"trajectory is of {traj.system}, not {system.name}")
    if len(traj.t) == 0:
        raise ValueError("trajectory is empty")
    times = frame_times(float(traj.t[-1]), fps)
    if label is None:
        head = system.title + ("" if traj.form == "full" else f" ({traj.form})")
        headline = [head, growth_text(system)]
        if traj.form == "morphed":
            headline[1] = f"morphed: {SYSTEMS[system.target].title}, " \
                          f"{system.growth_parameter} -> inf"
    else:
        headline = [label]
    panel = _panel(system, traj, times, family, variant, width, height, headline)
    return _write([panel], path, fps, width, height)


def render_side_by_side(name: str, *, value: float | None = None, family: str | None = None,
                        q0=None, qd0=None, controller_pair=None, duration: float = 5.0,
                        path, fps: float = 30, width: int = 480, height: int = 360) -> dict:
    """The morphing system ``name`` (left) beside its target (right), at matched t/gamma.

    The original is ``name``'s default system grown to ``value`` of its growth
    parameter (``grow(value, family)``; None: the default value), the target
    is at ``target_params(family)``. Both start from the dimensionless state
    (q0, qd0), given in the TARGET's dimensionless coordinates (zeros where
    None) and mapped to the original's by ``target_signs``; both run in
    MuJoCo for ``duration`` dimensionless time units, with
    ``controller_pair = (original's, target's)`` controllers in each system's
    dimensionless form (None: open loop). ``width`` x ``height`` is each
    panel; the video is twice as wide. Both panels share one half-height in
    reference lengths. Returns as ``render_trajectory``, plus each rollout's
    status.
    """
    path = _check_output(path, fps, width, height)
    if name not in SYSTEMS:
        raise ValueError(f"unknown system {name!r}; known: {', '.join(SYSTEMS)}")
    cls = SYSTEMS[name]
    if not cls.target:
        raise ValueError(f"{name} does not morph; side by side needs one of "
                         f"{', '.join(MORPHS)}")
    if isinstance(duration, bool) or not isinstance(duration, (int, float)) or not (
            math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive number, got {duration!r}")
    base = cls()
    family = base.family(family)
    if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value)
                                  and value > 0):
        raise ValueError(f"value of {cls.growth_parameter} must be positive, got {value!r}")
    original = base.grow(float(value), family) if value is not None else base
    target = SYSTEMS[cls.target](base.target_params(family))
    n = len(target.coordinates)
    q0 = np.zeros(n) if q0 is None else np.asarray(q0, float)
    qd0 = np.zeros(n) if qd0 is None else np.asarray(qd0, float)
    if q0.shape != (n,) or qd0.shape != (n,) or not (np.all(np.isfinite(q0))
                                                     and np.all(np.isfinite(qd0))):
        raise ValueError(f"q0 and qd0 need {n} finite values, in the target's dimensionless "
                         f"coordinates {target.dimensionless_coordinates}")
    c_orig, c_target = (None, None) if controller_pair is None else controller_pair
    D = np.array(cls.target_signs, float)
    traj_o = simulate(original, form="dimensionless", q0=D * q0, qd0=D * qd0,
                      duration=float(duration), controller=c_orig)
    traj_t = simulate(target, form="dimensionless", q0=q0, qd0=qd0,
                      duration=float(duration), controller=c_target)
    times = frame_times(float(duration), fps)
    behind = _mirrored(original, target, D)
    left = _panel(original, traj_o, times, family, "joint", width, height,
                  [original.title + (" (seen from behind)" if behind else ""),
                   growth_text(original)], behind=behind)
    right = _panel(target, traj_t, times, family, "joint", width, height,
                   [f"{target.title} (target)", f"{cls.growth_parameter} -> inf"])
    result = _write([left, right], path, fps, width, height, match_framing=True)
    result["original"] = {"system": original.name, "params": original.params.asdict(),
                          "status": traj_o.status, "diverged_at": traj_o.diverged_at,
                          "cause": traj_o.cause}
    result["target"] = {"system": target.name, "params": target.params.asdict(),
                        "status": traj_t.status, "diverged_at": traj_t.diverged_at,
                        "cause": traj_t.cause}
    result["family"] = family
    result["original_seen_from_behind"] = behind
    return result


def _mirrored(original: System, target: System, D) -> bool:
    """Whether the original's picture is the mirror image of the target's.

    The morph matches coordinates, not pictures: the two-link arm's rho and q2
    turn counterclockwise where the cart's rho and theta go right
    (target_signs (1, 1)), so its motion is the target's mirrored. Probed by
    nudging each dimensionless coordinate of the target (and the original by
    D times it) from zero and comparing which way the first moving point
    goes on screen.
    """
    votes = []
    with SystemView(original) as vo, SystemView(target) as vt:
        so, st = original.scaling(), target.scaling()
        zero = np.zeros(len(D))
        for j in range(len(D)):
            nudge = 1e-3 * np.eye(len(D))[j]
            shift_o = vo.screen_shift(so.state_back(zero, zero)[0],
                                      so.state_back(D * nudge, zero)[0])
            shift_t = vt.screen_shift(st.state_back(zero, zero)[0],
                                      st.state_back(nudge, zero)[0])
            votes.append((abs(shift_t), np.sign(shift_o) * np.sign(shift_t)))
    return max(votes)[1] < 0


__all__ = ["FOCUS", "CameraPlan", "Focus", "RenderUnavailable", "SystemView", "burn_label",
           "frame_times", "gl_available", "growth_text", "make_renderer", "render_side_by_side",
           "render_trajectory"]
