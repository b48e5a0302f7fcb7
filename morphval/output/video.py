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
    """H.264 mp4 through imageio-ffmpeg's ffmpeg, written atomically: RGB frames piped to
    it as raw video by the command mediapy's ``VideoWriter`` builds for these settings,
    argument for argument (the same bytes, without importing mediapy, which imports
    IPython and pyplot: ~2 CPU s in each process that renders)."""

    def __init__(self, path: str, fps: float, width: int, height: int):
        self.path, self.fps, self.width, self.height = path, fps, width, height
        self.tmp = f"{path[:-4]}.partial-{os.getpid()}.mp4"
        self.frames = 0

    def __enter__(self):
        import subprocess

        import imageio_ffmpeg

        self.ffmpeg = subprocess.Popen(
            [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-f", "rawvideo",
             "-vcodec", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{self.width}x{self.height}",
             "-r", f"{self.fps}", "-i", "-", "-an", "-vcodec", "h264", "-pix_fmt", "yuv420p",
             "-vb", "0", "-crf", "18", "-preset", "veryfast", "-movflags", "+faststart",
             "-y", self.tmp], stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        return self

    def add(self, frame: np.ndarray) -> None:
        frame = np.ascontiguousarray(frame)
        if frame.dtype != np.uint8 or frame.shape != (self.height, self.width, 3):
            raise ValueError(f"frame {frame.shape} {frame.dtype} is not "
                             f"{self.height} x {self.width} x 3 uint8")
        self.ffmpeg.stdin.write(frame.tobytes())
        self.frames += 1

    def __exit__(self, exc_type, *rest):
        """Finish the file and give it its name; or, when the frames' loop failed (an
        interrupt, a render error), discard it: ffmpeg is stopped, the temporary file
        removed, and ffmpeg's own failure to close (a Ctrl-C reaches it too, and it stops
        mid-frame) is not allowed to hide the exception that ended the loop."""
        try:
            with contextlib.suppress(BrokenPipeError):  # ffmpeg stopped: its code says
                self.ffmpeg.stdin.close()
            if exc_type is not None:
                self.ffmpeg.kill()
            code = self.ffmpeg.wait()
            said = self.ffmpeg.stderr.read().decode(errors="replace")
            self.ffmpeg.stderr.close()
            if exc_type is None:
                if code:
                    raise RuntimeError(f"Error writing '{self.tmp}': {said}")
                os.replace(self.tmp, self.path)
        finally:
            if os.path.exists(self.tmp):
                os.remove(self.tmp)


def frame_times(t_end: float, fps: float) -> np.ndarray:
    """0, 1/fps, ... up to t_end, to the nearest frame (a last frame past the end shows the end)."""
    n = int(round(t_end * fps)) + 1
    return np.arange(n) / fps
