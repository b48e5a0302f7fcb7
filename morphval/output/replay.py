"""Headless video of rollouts: one system, or a morphing system beside its target.

``render_trajectory`` replays a ``Trajectory`` (any engine; form ``full``,
``dimensionless`` or ``morphed``) through its system's MuJoCo model and writes
an H.264 mp4. ``render_side_by_side`` takes a grown system's rollout and its
target's (``studies.pair`` makes them from the same dimensionless state) and
writes both views side by side at matched dimensionless time; it runs no
simulation itself.

Replay. A trajectory is mapped back to the dimensional coordinates of the
system behind its form (``Trajectory.dimensional``: for a morphed one, the
target at the limit, on whose model it is shown). Each frame
(every 1/fps of trajectory time: seconds for ``full``, t/gamma otherwise)
linearly interpolates the samples, places the model (joint variant: qpos = J
q of ``plant.reduction``; contact variant: ``contact_set_state``) and runs
``mj_forward``.

A run that stopped early (status ``diverged``, ``invalid`` or any other than
``ok``) is still shown for the whole ``duration`` asked for (default: the
trajectory's end): every frame is rendered, the state frozen at the last
finite sample, and from the stop on a dark red banner across the bottom says
"<status> at t = ... s: <cause>" (the camera keeps that band clear); a run
that ended ``ok`` short of the length asked for is frozen the same way, its
banner saying where it ends. The result says ``status``, ``diverged_at`` and
``cause``, so no caller mistakes a frozen picture for motion.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .. import errors, progress
from ..sim.trajectory import Trajectory
from ..systems import System
from .camera import CameraPlan, SystemView
from .labels import (font, time_text, band_height, burn_banner, burn_label, end_text,
                     growth_text, stop_text, wrap)
from .video import check_output, VideoOut, frame_times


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
    status: str
    stopped_at: float | None  # from when the picture is frozen (None: never)
    stop_label: str
    plan: CameraPlan | None = None

    def lines(self, i: int) -> list:
        return list(self.headline) + [time_text(self.times[i], self.dimensionless, self.gamma)]

    def banner(self, i: int) -> list:
        """The stop notice, from the frame at which the run stopped on."""
        if self.stopped_at is None or self.times[i] < self.stopped_at - 1e-9:
            return []
        return [self.stop_label]


def _gamma(system: System) -> float | None:
    return system.scaling().gamma if system.dimensionless_applies() else None


def _panel(traj: Trajectory, times, variant, width, height, headline,
           behind: bool = False) -> _Panel:
    """``traj``'s dimensional states at the frame ``times`` (its own clock), on the
    model of the system that stands behind its form (``Trajectory.model_system``)."""
    if not isinstance(traj, Trajectory):
        raise ValueError(f"traj must be a sim.trajectory.Trajectory, got {type(traj).__name__}")
    shown, dimensionless = traj.model_system, traj.form != "full"
    t = np.asarray(traj.t, float)
    dim = traj.dimensional()
    q, qd = np.asarray(dim.q, float), np.asarray(dim.qd, float)
    n = len(shown.coordinates)
    if t.ndim != 1 or len(t) == 0 or q.shape != (len(t), n) or qd.shape != (len(t), n):
        raise ValueError(f"trajectory needs t (k,) and q, qd (k, {n}) with k >= 1 samples")
    finite = np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(qd), axis=1) & np.isfinite(t)
    if not finite[0]:
        raise ValueError("trajectory holds non-finite states from its start")
    stopped = traj.status != "ok"
    if not finite.all():
        if not stopped:
            raise ValueError("trajectory holds non-finite states but its status is 'ok'")
        keep = int(np.argmin(finite))  # a run that stopped: frozen at its last finite state
        t, q, qd = t[:keep], q[:keep], qd[:keep]
    qi = np.column_stack([np.interp(times, t, q[:, j]) for j in range(n)])
    qdi = np.column_stack([np.interp(times, t, qd[:, j]) for j in range(n)])
    variant = variant or traj.variant
    if variant not in shown.variants:
        variant = "joint"
    view = SystemView(shown, variant, width, height, behind=behind)
    gamma = _gamma(shown)
    at, end = traj.diverged_at, float(t[-1])
    if stopped:  # frozen from the stop (or the last finite sample, if earlier) on
        frozen = min(end, float(at)) if at is not None else end
        label = stop_text(traj.status, at, traj.cause, dimensionless, gamma)
    elif times[-1] > end + 1e-9:  # an ok run shorter than the length asked for
        frozen, label = end, end_text(end, dimensionless, gamma)
    else:
        frozen, label = None, ""
    return _Panel(view, qi, qdi, np.asarray(times), dimensionless, gamma, headline,
                  traj.status, frozen, label)


def plan(panels, width, height, match_framing=False):
    """Plan every panel's cameras (``_Panel.plan``), the label's and the banner's bands
    kept clear; ``match_framing``: one half-height, in reference lengths, for all
    panels. Returns the label's font."""
    face = font(height)
    last = len(panels[0].times) - 1
    top = max(len(wrap(p.lines(i), face, width)) for p in panels for i in (0, last))
    bottom = max(len(wrap(p.banner(last), face, width)) for p in panels)
    reserve = min(0.3, band_height(top, face) / height)
    bottom_reserve = min(0.25, band_height(bottom, face) / height)
    for p in panels:
        p.plan = p.view.plan_camera(p.q, p.qd, top_reserve=reserve,
                                    bottom_reserve=bottom_reserve)
    if match_framing:  # one half-height, in reference lengths, for all panels
        common = max(p.plan.half_ref for p in panels)
        for p in panels:
            p.plan = p.view.plan_camera(p.q, p.qd, at_least=common, top_reserve=reserve,
                                        bottom_reserve=bottom_reserve)
    return face


def _write(panels, path, fps, width, height, match_framing=False) -> dict:
    """Plan cameras, render every frame of every panel, hstack, encode."""
    font = plan(panels, width, height, match_framing)
    frames = len(panels[0].times)
    started = time.perf_counter()
    names = " | ".join(p.view.system.name for p in panels)
    try:
        with VideoOut(path, fps, width * len(panels), height) as out, \
                progress.bar(frames, desc=f"render {names}", unit="frame") as bar:
            for i in range(frames):
                images = []
                for k, p in enumerate(panels):
                    p.view.set_state(p.q[i], p.qd[i])
                    image = burn_label(p.view.render(p.plan.cameras[i]), p.lines(i), font)
                    image = burn_banner(image, p.banner(i), font)
                    if k:  # a thin divider
                        image = image.copy()
                        image[:, :2] = 255
                    images.append(image)
                out.add(np.hstack(images) if len(images) > 1 else images[0])
                bar.update()
    finally:
        for p in panels:
            p.view.close()
    wall = time.perf_counter() - started
    return {"path": path, "frames": frames, "fps": fps, "width": width * len(panels),
            "height": height, "seconds": frames / fps, "render_seconds": wall,
            "render_fps": frames / wall if wall > 0 else float("inf"),
            "frozen_frames": [int(np.sum(p.times > p.stopped_at + 1e-9))
                              if p.stopped_at is not None else 0 for p in panels],
            "camera": [{"system": p.view.system.name, "mode": p.plan.mode,
                        "half_height_m": p.plan.half, "half_height_ref": p.plan.half_ref,
                        "distance_m": p.plan.distance, "anchors": p.plan.anchors}
                       for p in panels]}


def _duration(duration, traj_end: float) -> float:
    """The requested length in the trajectory's clock (default: its end)."""
    if duration is None:
        return traj_end
    return errors.real("duration", duration, lo=0.0, lo_open=True)


def render_trajectory(traj: Trajectory, path, *, fps: float = 30, width: int = 480,
                      height: int = 360, label: str | None = None,
                      variant: str | None = None, duration: float | None = None) -> dict:
    """Replay ``traj`` to an mp4.

    Frames come every 1/fps of the trajectory's clock (seconds for form
    ``full``, t/gamma otherwise), so a dimensionless rollout plays one
    dimensionless time unit per second; a morphed one is shown on the target's
    model at the limit. ``duration`` (same clock) is the length asked for,
    default the trajectory's end: a run that stopped early (diverged, invalid)
    is shown frozen and labelled up to it, never cut short (see the module
    docstring). ``variant`` defaults to the trajectory's; ``label`` replaces
    the headline (system and growth parameter). Returns path, frames, fps,
    width, height, seconds (of video), the run's ``status``, ``diverged_at``
    and ``cause``, how many frames are frozen, the render speed and camera.
    """
    path = check_output(path, fps, width, height)
    if not isinstance(traj, Trajectory):
        raise ValueError(f"traj must be a sim.trajectory.Trajectory, got {type(traj).__name__}")
    if len(traj.t) == 0:
        raise ValueError("trajectory is empty")
    system = traj.system
    length = _duration(duration, float(traj.t[-1]))
    times = frame_times(length, fps)
    if label is None:
        head = system.title + ("" if traj.form == "full" else f" ({traj.form})")
        headline = [head, growth_text(system)]
        if traj.form == "morphed":
            headline[1] = f"morphed: {system.target.title}, {system.growth_parameter} -> inf"
    else:
        headline = [label]
    panel = _panel(traj, times, variant, width, height, headline)
    result = _write([panel], path, fps, width, height)
    result.update(status=traj.status, diverged_at=traj.diverged_at, cause=traj.cause,
                  duration=length, frozen_frames=result["frozen_frames"][0])
    return result


def render_side_by_side(original: Trajectory, target: Trajectory, path, *, fps: float = 30,
                        width: int = 480, height: int = 360,
                        duration: float | None = None) -> dict:
    """A grown original's rollout (left) beside its target's (right), at matched t/gamma.

    ``original`` is a dimensionless rollout of a morphing system at some growth
    value, ``target`` a rollout in its target's dimensionless coordinates (the
    base's morphed form, or the target's dimensionless one): ``studies.pair``
    makes both. ``width`` x ``height`` is each panel; the video is twice as
    wide. Both panels share one half-height in reference lengths. ``duration``
    (t/gamma) defaults to the longer rollout's end; a rollout that stopped
    early is shown frozen and labelled up to it. Returns as
    ``render_trajectory`` (``status`` ``ok`` only when both are; ``diverged_at``
    and ``cause`` of the first that stopped), plus each rollout's status.
    """
    path = check_output(path, fps, width, height)
    for name, traj in (("original", original), ("target", target)):
        if not isinstance(traj, Trajectory) or traj.form == "full" or len(traj.t) == 0:
            raise ValueError(f"{name} must be a non-empty dimensionless or morphed Trajectory")
    system = original.system
    if system.target is None or original.form != "dimensionless":
        raise ValueError(f"original must be a dimensionless rollout of a morphing system, "
                         f"got {system.name} ({original.form})")
    shown_target = target.model_system
    if shown_target.name != system.target.name:
        raise ValueError(f"target is a rollout of {shown_target.name}, not of {system.name}'s "
                         f"target {system.target.name}")
    length = _duration(duration, max(float(original.t[-1]), float(target.t[-1])))
    panels, behind = side_panels(original, target, frame_times(length, fps), width, height)
    result = _write(panels, path, fps, width, height, match_framing=True)
    for key, traj, shown in (("original", original, system), ("target", target, shown_target)):
        result[key] = {"system": shown.name, "params": shown.params.asdict(),
                       "status": traj.status, "diverged_at": traj.diverged_at,
                       "cause": traj.cause, "controller": traj.controller}
    stopped = [r for r in (original, target) if r.status != "ok"]
    first = min(stopped, key=lambda r: r.diverged_at if r.diverged_at is not None
                else float("inf")) if stopped else None
    result.update(status=first.status if first else "ok",
                  diverged_at=first.diverged_at if first else None,
                  cause=first.cause if first else None, duration=length)
    result["family"] = target.family
    result["original_seen_from_behind"] = behind
    return result


def side_panels(original: Trajectory, target: Trajectory, times, width: int, height: int):
    """([original's panel, target's panel], whether the original is seen from behind)
    at the frame ``times`` (t/gamma), as ``render_side_by_side`` shows them."""
    system, shown_target = original.system, target.model_system
    behind = _mirrored(system, shown_target)
    left = _panel(original, times, "joint", width, height,
                  [system.title + (" (seen from behind)" if behind else ""), growth_text(system)],
                  behind=behind)
    right = _panel(target, times, "joint", width, height,
                   [f"{shown_target.title} (target)", f"{system.growth_parameter} -> inf"])
    return [left, right], behind


def _mirrored(original: System, target: System) -> bool:
    """Whether the original's picture is the mirror image of the target's.

    The morph matches coordinates, not pictures: the two-link arm's rho and q2
    turn counterclockwise where the cart's rho and theta go right
    (target_signs (1, 1)), so its motion is the target's mirrored. Probed by
    nudging each dimensionless coordinate of the target (and the original by
    ``from_target`` of it) from zero and comparing which way the first moving
    point goes on screen.
    """
    votes = []
    n = len(target.coordinates)
    with SystemView(original) as vo, SystemView(target) as vt:
        so, st = original.scaling(), target.scaling()
        zero = np.zeros(n)
        for j in range(n):
            nudge = 1e-3 * np.eye(n)[j]
            shift_o = vo.screen_shift(so.state_back(zero, zero)[0],
                                      so.state_back(original.from_target(nudge, zero)[0], zero)[0])
            shift_t = vt.screen_shift(st.state_back(zero, zero)[0],
                                      st.state_back(nudge, zero)[0])
            votes.append((abs(shift_t), np.sign(shift_o) * np.sign(shift_t)))
    return max(votes)[1] < 0


__all__ = ["render_side_by_side", "render_trajectory"]
