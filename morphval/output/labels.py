"""Labels burnt into the frames (PIL's default font) and the texts they show."""
from __future__ import annotations

import functools

import numpy as np

from ..systems import System


def font(height: int):
    from PIL import ImageFont

    size = max(9, round(height / 26))
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1: fixed bitmap font
        return ImageFont.load_default()


@functools.lru_cache(maxsize=4096)
def text_width(text: str, font) -> float:
    """Pixels ``text`` takes, with a margin (remembered: ``wrap`` measures the same
    headline's words on every frame)."""
    from PIL import Image, ImageDraw

    return ImageDraw.Draw(Image.new("RGB", (8, 8))).textlength(text, font=font) + 2


def wrap(lines, font, width: int) -> list:
    """``lines`` (empty ones dropped) broken at spaces to fit ``width`` pixels less the
    margins; a word wider than that is cut, never run off the frame."""
    room = max(width - 8, 16)
    out = []
    for line in (s for s in lines if s):
        current = ""
        for word in line.split(" "):
            trial = f"{current} {word}" if current else word
            if text_width(trial, font) <= room:
                current = trial
                continue
            if current:
                out.append(current)
            current = word
            while len(current) > 1 and text_width(current, font) > room:
                k = len(current) - 1
                while k > 1 and text_width(current[:k], font) > room:
                    k -= 1
                out.append(current[:k])
                current = current[k:]
        if current:
            out.append(current)
    return out


def burn_label(frame: np.ndarray, lines, font) -> np.ndarray:
    """``lines`` of white text, outlined in black, top left (nothing else is covered),
    each wrapped to the frame's width."""
    from PIL import Image, ImageDraw

    lines = wrap(lines, font, frame.shape[1])
    if not lines:
        return frame
    step = label_step(font)
    band = min(frame.shape[0], 6 + step * len(lines))
    image = Image.fromarray(np.ascontiguousarray(frame[:band]))  # draw on the top band only
    draw = ImageDraw.Draw(image)
    for i, s in enumerate(lines):
        _text(draw, (4, 3 + i * step), s, font, (255, 255, 255), stroke=(0, 0, 0))
    out = frame.copy() if not frame.flags.writeable else frame
    out[:band] = np.asarray(image)
    return out


def _text(draw, xy, text: str, font, fill, stroke=None) -> None:
    """``draw.text(xy, text, fill, font, stroke_width=1, stroke_fill=stroke)`` (no stroke
    where ``stroke`` is None) for one line at whole pixels, pixel for pixel: the outline's
    mask, then the fill's, each drawn in its ink, as PIL draws them; the masks remembered
    (``_mask``), for a label's headline is the same on every frame."""
    from PIL import ImageFont

    if not isinstance(font, ImageFont.FreeTypeFont):  # Pillow's bitmap font: no masks kept
        draw.text(xy, text, fill=fill, font=font, stroke_width=0 if stroke is None else 1,
                  stroke_fill=stroke)
        return
    passes = [] if stroke is None else [(draw._getink(stroke)[0], 1)]
    for ink, width in passes + [(draw._getink(fill)[0], 0)]:
        mask, (dx, dy) = _mask(text, font, draw.fontmode, width, ink)
        draw.draw.draw_bitmap((xy[0] + dx, xy[1] + dy), mask, ink)


@functools.lru_cache(maxsize=1024)
def _mask(text: str, font, mode: str, stroke_width: int, ink: int):
    """PIL's mask of ``text`` and its offset, as ``ImageDraw.text`` renders them at a
    whole-pixel position (anchor 'la', no fraction)."""
    return font.getmask2(text, mode, None, None, None, stroke_width, "la", ink, (0.0, 0.0),
                         stroke_filled=True)


#: the banner of a run that stopped: white on dark red
BANNER_RGB = (150, 20, 20)


def burn_banner(frame: np.ndarray, lines, font) -> np.ndarray:
    """``lines`` of white text on a dark red band across the bottom of ``frame`` (the
    notice that a run stopped and its state is frozen), wrapped to the width."""
    from PIL import Image, ImageDraw

    lines = wrap(lines, font, frame.shape[1])
    if not lines:
        return frame
    step = label_step(font)
    band = min(frame.shape[0], 6 + step * len(lines))
    out = frame.copy() if not frame.flags.writeable else frame
    tile = (0.25 * out[-band:] + 0.75 * np.array(BANNER_RGB)).astype(np.uint8)
    image = Image.fromarray(np.ascontiguousarray(tile))
    draw = ImageDraw.Draw(image)
    for i, s in enumerate(lines):
        _text(draw, (4, 3 + i * step), s, font, (255, 255, 255))
    out[-band:] = np.asarray(image)
    return out


def band_height(n_lines: int, font) -> int:
    """Pixels a label or banner of ``n_lines`` lines takes."""
    return 6 + label_step(font) * n_lines if n_lines else 0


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


def stop_text(status: str, at: float | None, cause: str | None, dimensionless: bool,
              gamma: float | None) -> str:
    """E.g. 'diverged at t = 0.818 s: <cause> (picture frozen from here)' (``at`` in the
    run's clock: seconds, or t/gamma for a dimensionless or morphed run)."""
    if at is None:
        when = ""
    elif dimensionless and gamma:
        when = f" at t = {at * gamma:.4g} s (t/gamma = {at:.4g})"
    else:
        when = f" at t = {at:.4g} s"
    return f"{status}{when}: {cause or 'no cause given'} (picture frozen from here)"


def end_text(at: float, dimensionless: bool, gamma: float | None) -> str:
    """The notice of a run that ended ``ok`` before the length asked for."""
    when = (f"t = {at * gamma:.4g} s (t/gamma = {at:.4g})" if dimensionless and gamma
            else f"t = {at:.4g} s")
    return f"the run ends at {when} (picture frozen from here)"


def time_text(t: float, dimensionless: bool, gamma: float | None) -> str:
    if dimensionless:
        return f"t/gamma = {t:7.3f}   t = {t * gamma:.3g} s"
    if gamma:
        return f"t = {t:.3f} s   t/gamma = {t / gamma:.4g}"
    return f"t = {t:.3f} s"
