"""Offscreen MuJoCo rendering that shares one OpenGL context per thread.

``mujoco.Renderer`` opens a new OpenGL context for every renderer, and on a
software driver (Mesa llvmpipe through EGL) the first MuJoCo context in a new
GL context costs ~0.18 CPU s (measured at 320x240), more than rendering sixty
frames: a side-by-side video opens two, and every view that is also segmented
opened a second. ``Renderer`` here does what ``mujoco.Renderer``'s classic path
does (``mjv_updateScene``, ``mjr_render``, ``mjr_readPixels``, the vertical
flip; the segmentation's id decoding), pixel for pixel, but each model's
``MjrContext`` (textures, its own offscreen framebuffer) lives in the one GL
context of the calling thread, made once (an EGL context is current in one
thread at a time). MuJoCo's fonts are made at their smallest scale: nothing
here draws MuJoCo text (labels are burnt in with PIL), and the 150 % fonts
cost ~0.03 s per context.
"""
from __future__ import annotations

import threading

import mujoco
import numpy as np

#: the scene's room for geoms (mujoco.Renderer's default)
MAX_GEOM = 10000

_local = threading.local()


def _context():
    """The calling thread's GL context, made current (created on first use)."""
    from mujoco.rendering.classic import gl_context

    gl = getattr(_local, "gl", None)
    if gl is None:
        # MuJoCo draws into each MjrContext's own framebuffer (offwidth x offheight):
        # the context's own surface is never drawn to
        gl = _local.gl = gl_context.GLContext(16, 16)
    gl.make_current()
    return gl


class Renderer:
    """One model's scene and MuJoCo context in the thread's GL context: RGB images,
    or segmentation (object id, object type per pixel)."""

    def __init__(self, model: mujoco.MjModel, height: int, width: int):
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(f"image {width}x{height} exceeds the model's offscreen buffer "
                             f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}")
        self.model, self.height, self.width = model, int(height), int(width)
        self._gl = _context()
        self.scene = mujoco.MjvScene(model=model, maxgeom=MAX_GEOM)
        self._con = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_50.value)
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)

    def update_scene(self, data: mujoco.MjData, camera: mujoco.MjvCamera,
                     option: mujoco.MjvOption) -> None:
        mujoco.mjv_updateScene(self.model, data, option, None, camera,
                               mujoco.mjtCatBit.mjCAT_ALL.value, self.scene)

    def _read(self) -> np.ndarray:
        """Render the scene into this context's framebuffer; its RGB pixels, top row first."""
        if self._con is None:
            raise RuntimeError("render cannot be called after close")
        self._gl.make_current()
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._con)
        mujoco.mjr_render(self._rect, self.scene, self._con)
        rgb = np.empty((self.height, self.width, 3), np.uint8)
        mujoco.mjr_readPixels(rgb, None, self._rect, self._con)
        return np.flipud(rgb)

    def render(self) -> np.ndarray:
        """The scene as height x width x 3 uint8."""
        return np.ascontiguousarray(self._read())

    def segmentation(self) -> np.ndarray:
        """height x width x 2 int32: each pixel's (object id, object type), -1 for none
        (the scene drawn in id colours, as mujoco.Renderer's segmentation)."""
        flags = self.scene.flags.copy()
        try:
            self.scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
            self.scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
            rgb = self._read().astype(np.uint32)
        finally:
            np.copyto(self.scene.flags, flags)
        segid = rgb[..., 0] + rgb[..., 1] * 2 ** 8 + rgb[..., 2] * 2 ** 16
        n = self.scene.ngeom
        table = np.full((n + 1, 2), -1, np.int32)  # segid 0: background
        shown = [g for g in self.scene.geoms[:n] if g.segid != -1]
        rows = np.array([g.segid + 1 for g in shown], int)
        table[rows, 0] = [g.objid for g in shown]
        table[rows, 1] = [g.objtype for g in shown]
        return table[segid]

    def close(self) -> None:
        if self._con is not None:
            self._gl.make_current()
            self._con.free()
            self._con = None
