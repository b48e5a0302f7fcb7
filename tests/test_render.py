"""Headless video: rollouts to mp4, the morph side by side, framing at huge R and L1.

Videos are read back with imageio.v3 (its ffmpeg plugin, through
imageio-ffmpeg's binary): mediapy.read_video fails with the bundled ffmpeg
(measured on these machines). Tests that need a GL context skip where none can be made, as
MuJoCo's own renderer tests do.
"""
import math

import numpy as np
import pytest

from morphval.output import camera as C
from morphval.output import labels as L
from morphval.output import replay as R
from morphval.sim.simulate import simulate
from morphval.studies import pair
from morphval.systems import SYSTEMS, morphing

iio = pytest.importorskip("imageio.v3")

W, H = 160, 120   # rendered frames, compared uncompressed
VW, VH = 320, 240  # video frames: a 5 px bob survives H.264's 4:2:0 chroma at this size


@pytest.fixture(scope="module")
def gl():
    if not C.gl_available():
        pytest.skip("no OpenGL context (MUJOCO_GL=egl/osmesa) on this machine")


def read_frames(path):
    return np.asarray(iio.imread(path))


def red_mask(img):
    """The bob and the ball are drawn red (0.8, 0.2, 0.2); nothing else is."""
    img = np.asarray(img, int)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 100) & (r > 2 * g) & (r > 2 * b)


#: a start in each target's dimensionless coordinates that moves visibly
START = {"ball_arc": ([0.05, 2.0], [0.0, 0.0]), "rotary_pendulum": ([0.0, 0.4], [0.0, 0.0]),
         "pendubot": ([0.0, 0.4], [0.0, 0.0]), "two_link": ([0.0, 0.4], [0.0, 0.0]),
         "acrobot": ([0.0, 0.4], [0.0, 0.0]), "three_link": ([0.0, 0.3, 0.1], [0.0] * 3),
         "rotary_double_pendulum": ([0.0, 0.3, 0.1], [0.0] * 3),
         "tower_crane": ([0.0, 0.0, 0.4, 0.3], [0.0] * 4),
         "rotary_spherical_pendulum": ([0.0, 0.4, 0.3], [0.0] * 3),
         "furuta": ([0.0, 0.4], [0.0, 0.0])}
MOVING = {"ball_arc": "ball", "rotary_pendulum": "bob", "pendubot": "bob", "two_link": "bob",
          "acrobot": "link2_com", "three_link": "link3_com", "rotary_double_pendulum": "pole2_com",
          "tower_crane": "load_com", "rotary_spherical_pendulum": "pole_com", "furuta": "pole_com"}


def assert_moving_part_framed(view, name, q, qd):
    """At every state the camera's projection of the moving part (bob, ball) lands inside
    the image, below the label, on the red pixels it is drawn with."""
    plan = view.plan_camera(q, qd, top_reserve=0.25)
    assert plan.half_ref < 10  # framed locally, not on the scale of R or L1
    for i in range(len(q)):
        view.set_state(q[i], qd[i])
        image = view.render(plan.cameras[i])
        col, row, depth = view.project(view.data.geom(MOVING[name]).xpos, plan.cameras[i])
        assert depth > 0 and 0 <= col < W and 0.2 * H <= row < H
        red = np.argwhere(red_mask(image))
        assert len(red) >= 4
        assert np.linalg.norm(red.mean(axis=0) - [row, col]) < 4


# ---- a rollout to mp4 -------------------------------------------------------
def test_rollout_renders_readable_mp4(gl, tmp_path):
    W, H = VW, VH
    system = SYSTEMS["cart_pole"]()
    traj = simulate(system, q0=[0.0, 0.3], duration=1.0)
    path = tmp_path / "cart_pole.mp4"
    info = R.render_trajectory(traj, path, fps=20, width=W, height=H)
    assert info["frames"] == 21 and info["fps"] == 20
    assert (info["width"], info["height"]) == (W, H)
    assert info["seconds"] == pytest.approx(21 / 20)
    frames = read_frames(path)
    assert frames.shape == (21, H, W, 3) and frames.dtype == np.uint8
    # the pendulum fell: the frames are not all alike, the bob moved
    diffs = [np.abs(frames[i].astype(int) - frames[0]).mean() for i in range(len(frames))]
    assert max(diffs) > 1.0
    first, last = [np.argwhere(red_mask(frames[i])).mean(axis=0) for i in (0, -1)]
    assert np.linalg.norm(first - last) > 5  # pixels
    # the streaming reader sees the same count (a second, independent read path)
    assert sum(1 for _ in iio.imiter(path)) == 21
    assert not list(tmp_path.glob("*.partial-*"))


def test_every_form_and_the_contact_variant_render(gl, tmp_path):
    rp = SYSTEMS["rotary_pendulum"]()
    for form in ("dimensionless", "morphed"):
        traj = simulate(rp, form=form, engine="analytic", q0=[0.0, 0.3], duration=1.0)
        info = R.render_trajectory(traj, tmp_path / f"{form}.mp4", width=W, height=H)
        assert info["frames"] == 31  # 1 dimensionless time unit at 30 frames per unit
        shown = info["camera"][0]["system"]
        assert shown == ("cart_pole" if form == "morphed" else "rotary_pendulum")
        assert read_frames(tmp_path / f"{form}.mp4").shape == (31, H, W, 3)
    bb = SYSTEMS["ball_beam"]()
    traj = simulate(bb, variant="contact", q0=[0.05, 0.0], duration=0.3)
    info = R.render_trajectory(traj, tmp_path / "contact.mp4", width=W, height=H)
    assert read_frames(tmp_path / "contact.mp4").shape == (info["frames"], H, W, 3)


# ---- the morph side by side -----------------------------------------------
#: at 100 times the default R or L1, where the two panels agree least; 1000 times is the
#: same composition of the same panels (framing there: test_moving_part_framed_at_1000x_default)
@pytest.mark.parametrize("name,multiple", [(n, 100) for n in morphing()])
def test_side_by_side_every_pair(gl, tmp_path, name, multiple):
    W, H = VW, VH
    base = SYSTEMS[name]()
    value = multiple * base.reference()
    q0, qd0 = START[name]
    path = tmp_path / f"{name}.mp4"
    original, target = pair.run_pair(base, value, None, q0, qd0, 2.0)
    info = R.render_side_by_side(original, target, path, fps=15, width=W, height=H)
    assert info["original"]["status"] == "ok" and info["target"]["status"] == "ok"
    assert info["original"]["params"][base.growth_parameter] == pytest.approx(value)
    assert info["target"]["system"] == base.target.name
    frames = read_frames(path)
    assert frames.shape == (31, H, 2 * W, 3) == (info["frames"], info["height"],
                                                 info["width"], 3)
    # both moving parts are in view in every frame of both halves
    for frame in frames:
        assert red_mask(frame[:, :W]).sum() >= 4
        assert red_mask(frame[:, W:]).sum() >= 4
    # and at this R or L1 the two agree: the red parts sit at nearly the same place
    for frame in frames[:: len(frames) // 4]:
        left = np.argwhere(red_mask(frame[:, :W])).mean(axis=0)
        right = np.argwhere(red_mask(frame[:, W:])).mean(axis=0)
        assert np.linalg.norm(left - right) < 0.15 * H
    # the two-link arm's coordinates are the cart's mirrored: it is seen from behind
    assert info["original_seen_from_behind"] == (name == "two_link")
    # the same framing (in reference lengths) in both panels
    halves = [c["half_height_ref"] for c in info["camera"]]
    assert halves[0] == pytest.approx(halves[1])


def test_side_by_side_with_controllers(gl, tmp_path):
    """Rollouts under laws reach both panels (a constant push moves the cart)."""
    W, H = VW, VH
    push = lambda t, q, qd: np.array([3.0])  # noqa: E731
    base = SYSTEMS["rotary_pendulum"]()
    original = pair.run_original(base.grow(100 * 0.215), [0.0, 0.0], [0.0, 0.0], 2.0, push)
    target = pair.run_target(base, "fixed", [0.0, 0.0], [0.0, 0.0], 2.0, push)
    info = R.render_side_by_side(original, target, tmp_path / "push.mp4", width=W, height=H)
    frames = read_frames(tmp_path / "push.mp4")
    assert frames.shape[0] == info["frames"] == 61
    for half in (slice(0, W), slice(W, 2 * W)):
        a, b = (np.argwhere(red_mask(frames[i][:, half])).mean(axis=0) for i in (0, -1))
        assert np.linalg.norm(a - b) > 10  # the bob moved with the arm tip / cart


# ---- framing at 1000 times the default R or L1 ------------------------------
@pytest.mark.parametrize("name", morphing())
def test_moving_part_framed_at_1000x_default(gl, name):
    """The camera's projection of the bob (ball) lands inside the image on red pixels.

    Control: MuJoCo's default free camera, sized by the model's extent (km),
    shows no red at all; the check can fail.
    """
    import mujoco

    base = SYSTEMS[name]()
    system = base.grow(1000 * getattr(base.params, base.growth_parameter))
    q0, qd0 = START[name]
    traj = pair.run_original(system, q0, qd0, 3.0)
    assert traj.status == "ok"
    q, qd = system.scaling().state_back(traj.q[::40], traj.qd[::40])
    with C.SystemView(system, "joint", W, H) as view:
        assert_moving_part_framed(view, name, q, qd)
        naive = mujoco.MjvCamera()
        mujoco.mjv_defaultFreeCamera(view.model, naive)
        assert red_mask(view.render(naive)).sum() == 0


# ---- labels and errors ---------------------------------------------------------
def test_label_burns_the_top_band_only():
    frame = np.full((H, W, 3), 40, np.uint8)
    out = L.burn_label(frame.copy(), ["rotary pendulum", "R = 215 m = 1000 l", "t = 1 s"],
                       L.font(H))
    band = 6 + 3 * L.label_step(L.font(H))
    assert (out[:band] != 40).any()
    assert (out[band:] == 40).all()
    assert "= 1000 l" in L.growth_text(SYSTEMS["rotary_pendulum"]().grow(215.0))



@pytest.mark.parametrize("height", [240, 360, 720])
def test_label_text_is_pillows_own_pixel_for_pixel(height):
    """``labels._text`` draws PIL's glyph masks itself (remembered across frames): on a
    noisy background it must give exactly ``ImageDraw.text``'s pixels, outlined or not, the
    second time (from the remembered masks) as the first; a Pillow whose internals moved
    fails here, not in a video."""
    from PIL import Image, ImageDraw

    font = L.font(height)
    rng = np.random.default_rng(height)
    for text in ["rotary pendulum", "R = 215 m = 1000 l", "t = 1.25 s  q' = -3.1"]:
        for stroke in [(0, 0, 0), None]:
            background = rng.integers(0, 256, (40, 320, 3), dtype=np.uint8)
            theirs, ours = Image.fromarray(background), Image.fromarray(background.copy())
            ImageDraw.Draw(theirs).text((4, 3), text, fill=(255, 255, 255), font=font,
                                        stroke_width=0 if stroke is None else 1,
                                        stroke_fill=stroke)
            for _ in range(2):
                drawn = Image.fromarray(background.copy())
                L._text(ImageDraw.Draw(drawn), (4, 3), text, font, (255, 255, 255), stroke)
                assert np.array_equal(np.asarray(drawn), np.asarray(theirs)), (text, stroke)
            assert not np.array_equal(np.asarray(theirs), background)  # something was drawn

def test_bad_input_is_a_clear_value_error(tmp_path):
    traj = simulate(SYSTEMS["cart_pole"](), duration=0.1)
    pendubot = SYSTEMS["pendubot"]()
    original, target = pair.run_pair(pendubot, None, None, [0, 0], [0, 0], 0.1)
    good = tmp_path / "x.mp4"
    cases = [
        (lambda: R.render_trajectory(traj, tmp_path / "x.avi"), ".mp4"),
        (lambda: R.render_trajectory(traj, good, fps=0), "fps"),
        (lambda: R.render_trajectory(traj, good, fps=-5), "fps"),
        (lambda: R.render_trajectory(traj, good, width=161), "width"),
        (lambda: R.render_trajectory("cart_pole", good), "Trajectory"),
        (lambda: R.render_side_by_side(traj, target, good), "dimensionless or morphed"),
        (lambda: R.render_side_by_side(target, original, good), "original must be"),
        (lambda: R.render_side_by_side(original, original, good), "not of pendubot's target"),
        (lambda: R.render_side_by_side(original, target, tmp_path / "missing" / "x.mp4"),
         "folder"),
        (lambda: pair.run_pair(pendubot, None, None, [0, 0], [0, 0], 0), "duration"),
        (lambda: pair.run_pair(pendubot, None, None, [0, 0], [0, 0], -1), "duration"),
        (lambda: pair.run_pair(pendubot, None, None, [0, 0, 0], [0, 0], 1), "coordinates"),
        (lambda: pair.run_pair(pendubot, None, "bogus", [0, 0], [0, 0], 1), "family"),
        (lambda: pair.run_pair(pendubot, -1.0, None, [0, 0], [0, 0], 1), "positive"),
    ]
    for call, words in cases:
        with pytest.raises(ValueError, match=words):
            call()
    assert not good.exists()


def test_no_gl_context_is_a_clear_runtime_error(monkeypatch):
    import mujoco

    def broken(*args, **kwargs):
        raise mujoco.FatalError("gladLoadGL error")

    # MuJoCo's context is made on every renderer (the thread's GL context only once)
    monkeypatch.setattr(mujoco, "MjrContext", broken)
    model = mujoco.MjModel.from_xml_string("<mujoco/>")
    with pytest.raises(RuntimeError, match="OpenGL context"):
        C.make_renderer(model, 16, 16)
    assert C.gl_available() is False


def test_views_share_the_threads_gl_context_and_draw_as_mujocos_renderer(gl):
    """Every view renders in its thread's one GL context (``mujoco.Renderer`` opened one per
    renderer: ~0.18 CPU s each on llvmpipe) and draws what ``mujoco.Renderer`` draws, pixel
    for pixel, RGB and segmentation, also from a second thread (its own context)."""
    import threading

    import mujoco

    from morphval.output import offscreen

    def draw(view, cam):
        view.renderer.update_scene(view.data, cam, view._option)
        return view.render(cam), view.renderer.segmentation()

    views = [C.SystemView(SYSTEMS[n](), "joint", W, H) for n in ("pendubot", "ball_arc")]
    try:
        for view in views:
            q = np.full(len(view.system.coordinates), 0.3)
            cam = view.plan_camera(q[None]).cameras[0]
            view.set_state(q)
            image, seg = draw(view, cam)
            assert view.renderer._gl is views[0].renderer._gl is offscreen._context()
            with mujoco.Renderer(view.model, H, W) as theirs:
                theirs.update_scene(view.data, camera=cam)
                theirs.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
                theirs.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
                assert np.array_equal(image, theirs.render())
                theirs.enable_segmentation_rendering()
                assert np.array_equal(seg, theirs.render())
            assert len(np.unique(seg[..., 0])) >= 3  # sky and at least two geoms
            other = {}

            def elsewhere(view=view, cam=cam):
                with C.SystemView(view.system, "joint", W, H) as v:
                    v.plan_camera(q[None])
                    v.set_state(q)
                    other["drawn"], other["gl"] = draw(v, cam), v.renderer._gl

            thread = threading.Thread(target=elsewhere)
            thread.start()
            thread.join()
            assert other["gl"] is not view.renderer._gl
            assert np.array_equal(other["drawn"][0], image)
            assert np.array_equal(other["drawn"][1], seg)
    finally:
        for view in views:
            view.close()


# ---- a run that stops early is shown for the whole duration asked for ----------
def _stops_at(t_stop):
    """A law that pushes the cart with 1e12 N from ``t_stop`` on: MuJoCo's bad-ctrl
    warning stops the run there (status ``diverged``)."""
    return lambda t, q, qd: np.array([0.0 if t < t_stop else 1e12])


def banner_rows(frame):
    """Rows of the burnt-in stop banner: mostly the banner's dark red."""
    img = np.asarray(frame, int)
    red = (img[..., 0] > 110) & (img[..., 1] < 80) & (img[..., 2] < 80)
    return np.flatnonzero(red.mean(axis=1) > 0.5)


def test_diverged_rollout_renders_every_frame_frozen_and_labelled(gl, tmp_path):
    W, H = VW, VH
    traj = simulate(SYSTEMS["cart_pole"](), q0=[0.0, 0.3], duration=2.0,
                    controller=_stops_at(0.5))
    assert traj.status == "diverged" and traj.t[-1] < 0.6  # the run itself stopped early
    path = tmp_path / "diverged.mp4"
    info = R.render_trajectory(traj, path, fps=10, width=W, height=H, duration=2.0)
    assert info["frames"] == 21 and info["duration"] == 2.0
    assert info["status"] == "diverged" and info["diverged_at"] == pytest.approx(traj.diverged_at)
    assert "BADCTRL" in info["cause"]
    frames = read_frames(path)
    assert frames.shape == (21, H, W, 3)  # every frame of the 2 s asked for
    assert info["frozen_frames"] == sum(1 for k in range(21) if k / 10 > traj.t[-1] + 1e-9)
    # no banner before the stop, a banner across the bottom from it on
    assert len(banner_rows(frames[2])) == 0
    for k in (6, 12, 20):
        rows = banner_rows(frames[k])
        assert len(rows) >= 10 and rows.max() >= H - 3
    # frozen: the picture above the banner no longer changes (the clock label aside)
    top = int(0.3 * H)
    body = slice(top, H - 40)
    assert np.abs(frames[8][body].astype(int) - frames[20][body]).mean() < 1.0
    # the default duration is the trajectory's end (no frozen frames needed)
    info = R.render_trajectory(traj, tmp_path / "short.mp4", fps=10, width=W, height=H)
    assert info["frames"] == len(np.arange(int(round(traj.t[-1] * 10)) + 1))


def test_any_status_but_ok_is_frozen_and_labelled(gl, tmp_path):
    """'invalid' (or any status not 'ok') is treated as 'diverged'; a trailing
    non-finite sample is dropped, the picture frozen at the last finite state."""
    import dataclasses

    traj = simulate(SYSTEMS["cart_pole"](), q0=[0.0, 0.3], duration=0.5)
    q = traj.q.copy()
    q[-1] = np.nan
    bad = dataclasses.replace(traj, q=q, status="invalid", diverged_at=0.5,
                              cause="a test's invented reason")
    info = R.render_trajectory(bad, tmp_path / "invalid.mp4", fps=10, width=VW, height=VH,
                               duration=1.0)
    assert info["frames"] == 11 and info["status"] == "invalid"
    assert info["cause"] == "a test's invented reason"
    frames = read_frames(tmp_path / "invalid.mp4")
    assert len(frames) == 11 and len(banner_rows(frames[-1])) >= 10
    assert len(banner_rows(frames[0])) == 0
    with pytest.raises(ValueError, match="status is 'ok'"):  # non-finite but 'ok': a bug
        R.render_trajectory(dataclasses.replace(traj, q=q), tmp_path / "x.mp4")
    with pytest.raises(ValueError, match="duration"):
        R.render_trajectory(traj, tmp_path / "x.mp4", duration=0)


def test_stop_label_says_status_time_and_cause():
    text = L.stop_text("diverged", 1.25, "MuJoCo warning mjWARN_BADQACC", False, None)
    assert text.startswith("diverged at t = 1.25 s: MuJoCo warning mjWARN_BADQACC")
    text = L.stop_text("invalid", 2.0, "slip", True, 0.5)  # a dimensionless clock
    assert text.startswith("invalid at t = 1 s (t/gamma = 2): slip")
    font = L.font(H)
    lines = L.wrap([text * 3], font, W)
    assert len(lines) > 1 and all(L.text_width(s, font) <= W - 8 for s in lines)


# ---- the largest growth value that renders ---------------------------------------
def _states_at(system, n=5):
    """Dimensional states of ``system`` from target dimensionless states that move."""
    q0, _ = START[system.name]
    sc = system.scaling()
    out = []
    for s in np.linspace(-1.0, 1.0, n):
        q, qd = system.from_target(np.array(q0, float) * (1 + 0.5 * s), np.zeros(len(q0)))
        out.append(sc.state_back(q, qd)[0])
    return np.array(out)


@pytest.mark.parametrize("name", morphing())
def test_renders_up_to_max_render_extent_and_refuses_beyond(gl, tmp_path, name):
    """Near MAX_RENDER_EXTENT reference lengths the moving part lands on red pixels where
    the camera projects it (float32 OpenGL still holds); beyond, SystemView refuses,
    naming the parameter, the limit and the value."""
    from morphval.errors import InputError

    base = SYSTEMS[name]()
    limit = C.MAX_RENDER_EXTENT * base.reference()
    system = base.grow(0.99 * limit)  # the three-link arm's third link lies L2 beyond L1
    q = _states_at(system)
    with C.SystemView(system, "joint", W, H) as view:
        assert_moving_part_framed(view, name, q, np.zeros_like(q))
    beyond = base.grow(1.5 * limit)
    with pytest.raises(InputError) as err:
        C.SystemView(beyond, "joint", W, H)
    message = str(err.value)
    assert err.value.name == base.growth_parameter
    assert message.startswith(base.growth_parameter + ":")
    assert f"{C.MAX_RENDER_EXTENT:g} reference lengths" in message
    assert f"{1.5 * limit:g} m" in message
    traj = simulate(beyond, form="full", duration=0.01)
    with pytest.raises(InputError):
        R.render_trajectory(traj, tmp_path / "beyond.mp4", width=W, height=H)
    assert not (tmp_path / "beyond.mp4").exists()


def test_check_extent_before_any_work():
    """The CLI can refuse before simulating: check_extent alone."""
    from morphval.errors import InputError

    rp = SYSTEMS["rotary_pendulum"]()
    C.check_extent(rp.grow(C.MAX_RENDER_EXTENT * rp.reference()))
    with pytest.raises(InputError, match="R: rendering holds at most"):
        C.check_extent(rp.grow(1e9))
    C.check_extent(SYSTEMS["cart_pole"]())  # nothing grows: always within


# ---- the scene ------------------------------------------------------------------------
@pytest.mark.parametrize("name", list(SYSTEMS))
def test_every_view_has_sky_floor_and_light(gl, name):
    """A gradient sky above the horizon, a floor below it, lights; nothing black."""
    import mujoco

    system = SYSTEMS[name]()
    with C.SystemView(system, "joint", W, H) as view:
        m = view.model
        assert any(m.tex_type[i] == mujoco.mjtTexture.mjTEXTURE_SKYBOX for i in range(m.ntex))
        assert m.nlight >= 1
        planes = [g for g in range(m.ngeom) if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE]
        assert planes
        q = np.zeros(len(system.coordinates))
        plan = view.plan_camera(q[None])
        view.set_state(q)
        image = view.render(plan.cameras[0]).astype(int)
    sky, ground = image[2], image[-2]  # top and bottom rows
    assert (sky[:, 2] > sky[:, 0] + 20).mean() > 0.9  # blue sky
    if name != "ball_arc":  # there the arc (a 0.5 m cylinder face) fills the lower image
        assert (np.abs(ground[:, 0] - ground[:, 2]) < 30).mean() > 0.5  # a grey floor
    assert image.mean() > 60  # no black background


def test_big_arc_drawn_smooth_under_the_ball(gl):
    """The ball's arc (R = 1000 R_o) is drawn with fine facets: the ball sits on it.
    Control: MuJoCo's 28-sided cylinder leaves a gap of many pixels."""
    def tan(img):
        img = np.asarray(img, int)
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        return (r > 60) & (r - b > 30) & (g - b > 15) & ~red_mask(img)

    def gaps():
        base = SYSTEMS["ball_arc"]()
        system = base.grow(1000 * base.reference())
        sc, out = system.scaling(), []
        for rho in np.linspace(-40, 40, 5):
            q, qd = system.from_target(np.array([0.0, rho]), np.zeros(2))
            q = sc.state_back(q, qd)[0]
            with C.SystemView(system, "joint", W, H) as view:
                plan = view.plan_camera(q[None], top_reserve=0.2)
                view.set_state(q)
                image = view.render(plan.cameras[0])
                col, _, _ = view.project(view.data.geom("ball").xpos, plan.cameras[0])
            c = int(round(col))
            bottom = np.flatnonzero(red_mask(image)[:, c]).max()
            below = np.flatnonzero(tan(image)[:, c])
            out.append(below[below > bottom].min() - bottom - 1)
        return np.array(out)

    assert gaps().max() <= 2
    fine = C.FINE_RADIUS
    try:
        C.FINE_RADIUS = float("inf")
        assert gaps().max() >= 5
    finally:
        C.FINE_RADIUS = fine


def test_ok_run_shorter_than_asked_is_frozen_with_a_notice(gl, tmp_path):
    traj = simulate(SYSTEMS["cart_pole"](), q0=[0.0, 0.3], duration=0.5)
    info = R.render_trajectory(traj, tmp_path / "short.mp4", fps=10, width=VW, height=VH,
                               duration=1.0)
    assert info["status"] == "ok" and info["frames"] == 11 and info["frozen_frames"] == 5
    frames = read_frames(tmp_path / "short.mp4")
    assert len(banner_rows(frames[3])) == 0 and len(banner_rows(frames[-1])) >= 10
    assert L.end_text(0.5, False, None) == "the run ends at t = 0.5 s (picture frozen from here)"


# ---- each panel framed on what moves (issue 17, item 6) ---------------------------
def _crane():
    """The shipped boom crane (``examples/boom_crane.py``), registered (the test asks for
    ``loaded_files``, which restores the registry afterwards)."""
    import pathlib

    from morphval.systems import load_file

    load_file(str(pathlib.Path(__file__).parent.parent / "examples" / "boom_crane.py"))
    return SYSTEMS["boom_crane"]


def _side_panels(base, value, q0, qd0):
    from morphval.output.video import frame_times

    original, target = pair.run_pair(base, value, None, q0, qd0, 2.0)
    panels, _ = R.side_panels(original, target, frame_times(2.0, 15), VW, VH)
    R.plan(panels, VW, VH, match_framing=True)
    return panels


def _framed_bodies(view):
    m = view.model
    return sorted({int(m.geom(n).bodyid[0]) if kind == "geom" else int(m.body(n).id)
                   for kind, n in view.focus.moving})


def _span(panel, i):
    """The moving bodies' pixels' box (segmentation render): its diagonal over the height."""
    panel.view.set_state(panel.q[i], panel.qd[i])
    mask = np.isin(panel.view.segmentation(panel.plan.cameras[i]), _framed_bodies(panel.view))
    rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
    if not len(rows):
        return 0.0
    return math.hypot(rows[-1] - rows[0] + 1, cols[-1] - cols[0] + 1) / VH


#: median over 7 frames of the moving parts' span (diagonal / panel height), original and
#: target, measured at 320x240 with the default growth value, before -> after this framing:
#: boom_crane 0.096, 0.150 -> 0.442, 0.454; acrobot 0.113, 0.129 -> 0.425, 0.433;
#: three_link 0.179, 0.196 -> 0.421, 0.446; rotary_double_pendulum 0.400, 0.442 -> 0.446,
#: 0.471; thesis: rotary_pendulum 0.225, 0.258 -> 0.375, 0.442; pendubot 0.129, 0.129 ->
#: 0.425, 0.421; two_link 0.275, 0.279 -> 0.421, 0.421 (least frame 0.32). ball_arc's ball
#: (one moving point, no size to fill) keeps 0.146. The bar: a third (the issue's).
FRAMED = ("boom_crane", "acrobot", "three_link", "rotary_double_pendulum", "rotary_pendulum",
          "pendubot", "two_link")


@pytest.mark.parametrize("name", FRAMED)
def test_moving_parts_span_a_third_of_each_panel(gl, loaded_files, name):
    cls = _crane() if name == "boom_crane" else SYSTEMS[name]
    q0, qd0 = ([0.0, 0.3], [0.0, 0.0]) if name == "boom_crane" else START[name]
    panels = _side_panels(cls(), None, q0, qd0)
    try:
        for p in panels:
            spans = [_span(p, i) for i in range(0, 31, 5)]
            assert np.median(spans) >= 1 / 3, (p.view.system.name, spans)
    finally:
        for p in panels:
            p.view.close()


def test_crane_boom_does_not_hide_the_cable_and_load(gl, loaded_files):
    """Every pixel the cable and load would cover alone is seen (the boom drawn 0.2 m thick
    hid 43 % of them: 70 of 123 px seen at 320x240, the load's sphere only)."""
    panels = _side_panels(_crane()(), None, [0.0, 0.3], [0.0, 0.0])
    view, panel = panels[0].view, panels[0]
    cable = view.model.body("cable").id
    try:
        for i in range(0, 31, 10):
            view.set_state(panel.q[i], panel.qd[i])
            seen = (view.segmentation(panel.plan.cameras[i]) == cable).sum()
            rgba = view.model.geom_rgba.copy()
            view.model.geom_rgba[view.model.geom_bodyid != cable, 3] = 0  # alpha 0: not drawn
            alone = (view.segmentation(panel.plan.cameras[i]) == cable).sum()
            view.model.geom_rgba[:] = rgba
            assert alone > 100 and seen >= 0.98 * alone  # 2 %: antialiased edges
    finally:
        for p in panels:
            p.view.close()


# ---- how a link is drawn -----------------------------------------------------------
def _wheel(drawn):
    from morphval.mechanism import Hinge, Link, Mechanism, Parameter, as_system

    return as_system(Mechanism(
        f"wheel_{drawn}", parameters=(Parameter("m", "kg", 2.0), Parameter("r", "m", 0.5),
                                      Parameter("l", "m", 1.0), Parameter("g", "m/s^2", 9.81)),
        bodies=(Link("wheel", length="r", mass="m", com=0, inertia="m*r**2/2", drawn=drawn),
                Link("load", length="l", mass="m", com="l")),
        joints=(Hinge("q1", parent="world", child="wheel"),
                Hinge("q2", parent="wheel", child="load", at=0, zero="down"))))()


def test_a_links_drawing_leaves_the_physics_bitwise(gl):
    import mujoco

    from morphval.systems import mjcf_util as mu

    out = {}
    for drawn in ("rod", "disk", "box"):
        system = _wheel(drawn)
        model = mu.compile_model(system.mjcf("joint"))
        data = mujoco.MjData(model)
        data.qpos[:], data.qvel[:] = (0.3, -0.7), (1.1, 0.4)
        mujoco.mj_forward(model, data)
        M = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, M)
        out[drawn] = (M, data.qacc.copy(), model.body_mass.copy(), model.body_inertia.copy())
        kinds = {model.geom(g).name: model.geom_type[g] for g in range(model.ngeom)}
        if drawn == "disk":  # a disk of the link's length as radius
            g = model.geom("wheel_disk")
            assert kinds["wheel_disk"] == mujoco.mjtGeom.mjGEOM_CYLINDER
            assert g.size[0] == pytest.approx(0.5)
        if drawn == "box":
            assert kinds["wheel_rod"] == mujoco.mjtGeom.mjGEOM_BOX
        with C.SystemView(system, "joint", W, H) as view:
            plan = view.plan_camera([[0.3, -0.7]])
            view.set_state([0.3, -0.7])
            assert (view.segmentation(plan.cameras[0]) == model.body("wheel").id).sum() > 20
    for drawn in ("disk", "box"):
        for a, b in zip(out["rod"], out[drawn]):
            assert np.array_equal(a, b)


def test_a_links_drawing_is_checked():
    from morphval.errors import InputError
    from morphval.mechanism import Link

    with pytest.raises(InputError, match="drawn.*rod, disk, box"):
        Link("wheel", length=1, mass=1, com=0, drawn="wheel")


@pytest.mark.parametrize("L1,kept", [(0.2, True), (2.0, False)])
def test_pivot_kept_in_view_only_where_near(L1, kept):
    """The pendubot's shoulder 0.4 second-link lengths from the elbow stays in view; at 4
    (its defaults) the view holding it would show link 2 at ~0.13 of the panel (measured,
    before the fill rule), so the camera frames link 2 alone."""
    S = SYSTEMS["pendubot"]
    with C.SystemView(S(S.Params(L1=L1, Lc1=L1 / 2)), "joint", W, H) as view:
        plan = view.plan_camera(np.array([[np.pi, 0.0], [np.pi, 0.4]]), top_reserve=0.2)
        assert plan.mode == "fixed" and plan.anchors == kept
