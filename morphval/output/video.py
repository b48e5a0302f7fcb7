"""H.264 video out: output checks, an atomic writer and the frame clock."""
from __future__ import annotations

import contextlib
import math
import os

import numpy as np


def check_output(path, fps, width, height) -> str:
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


class VideoOut:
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
        """Finish the file and give it its name; or, when the frames' loop failed (an
        interrupt, a render error), discard it: the temporary file is removed, and
        ffmpeg's own failure to close (a Ctrl-C reaches it too, and it stops mid-frame)
        is not allowed to hide the exception that ended the loop."""
        try:
            if exc_type is None:
                self.writer.__exit__(None, None, None)
                os.replace(self.tmp, self.path)
            else:
                with contextlib.suppress(Exception):
                    self.writer.__exit__(exc_type, *rest)
        finally:
            if os.path.exists(self.tmp):
                os.remove(self.tmp)


def frame_times(t_end: float, fps: float) -> np.ndarray:
    """0, 1/fps, ... up to t_end, to the nearest frame (a last frame past the end shows the end)."""
    n = int(round(t_end * fps)) + 1
    return np.arange(n) / fps
