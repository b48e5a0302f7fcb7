"""Labels burnt into the frames (PIL's default font) and the texts they show."""
from __future__ import annotations

import functools

import numpy as np

from ..systems import System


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
    ref = system.reference_length
    return f"{name} = {_num(value)} m = {_num(value / system.reference())} {ref}"


def _time_text(t: float, dimensionless: bool, gamma: float | None) -> str:
    if dimensionless:
        return f"t/gamma = {t:7.3f}   t = {t * gamma:.3g} s"
    if gamma:
        return f"t = {t:.3f} s   t/gamma = {t / gamma:.4g}"
    return f"t = {t:.3f} s"
