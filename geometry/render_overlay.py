"""Labels and captions over rendered views: one picture of several views, as an RGB array.

`compose` lays the views side by side under a caption band, and draws each `Label` where its
3-D anchor projects in each view (through that view's `Camera`), with Pillow (matplotlib's
own dependency) and matplotlib's DejaVu fonts: fast enough for every frame of an animation.
Box names sit above the box's top, pose names below the pose's point on its surface, so a box
standing at a pose shows both names without one covering the other.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geometry.render_camera import Camera

CAPTION_LINE_PX = 17
"""Height of one caption line (px)."""

_STYLES = {
    # style: (text colour, background, font weight, vertical alignment)
    "box": ("black", (1.0, 1.0, 1.0, 0.78), "bold", "bottom"),
    "held": ("black", (1.0, 0.86, 0.2, 0.92), "bold", "bottom"),
    "alert": ("white", (0.85, 0.05, 0.45, 0.92), "bold", "bottom"),
    "pose": ((0.15, 0.15, 0.15), (0.95, 0.95, 0.8, 0.6), "normal", "top"),
    "target": ("white", (0.85, 0.05, 0.45, 0.85), "normal", "top"),
}
STYLES = tuple(_STYLES)


@dataclass(frozen=True)
class Label:
    """A name drawn at a 3-D anchor: `style` is one of `STYLES` (box, held, alert: above the
    anchor; pose, target: below it)."""

    text: str
    anchor: tuple[float, float, float]
    style: str = "box"

    def __post_init__(self) -> None:
        if self.style not in _STYLES:
            raise ValueError(f"label style {self.style!r}: expected one of {', '.join(STYLES)}")


def caption_height(lines: int) -> int:
    """Pixels of a caption band of `lines` lines (0 for none)."""
    return 0 if lines <= 0 else 8 + CAPTION_LINE_PX * lines


@functools.lru_cache(maxsize=16)
def _font(px: int, bold: bool):
    import matplotlib
    from PIL import ImageFont

    name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
    path = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / name
    try:
        return ImageFont.truetype(str(path), px)
    except OSError:
        return ImageFont.load_default()


def _rgb(c) -> tuple[int, ...]:
    if isinstance(c, str):
        return {"black": (0, 0, 0), "white": (255, 255, 255)}[c]
    return tuple(int(round(v * 255)) for v in c)


def compose(views: Sequence[np.ndarray], cameras: Sequence[Camera], labels: Sequence[Label],
            caption: Sequence[str] = (), titles: Sequence[str] = (), *,
            font_px: float = 10.0) -> np.ndarray:
    """The views (H x W x 3 uint8 each, all one size) side by side under the caption lines,
    with the labels drawn in every view; an RGB uint8 array."""
    from PIL import Image, ImageDraw

    if len(views) != len(cameras) or not views:
        raise ValueError(f"{len(views)} views for {len(cameras)} cameras")
    h, w = views[0].shape[:2]
    band = caption_height(len(caption))
    canvas = Image.new("RGB", (w * len(views), h + band), (255, 255, 255))
    draw = ImageDraw.Draw(canvas, "RGBA")
    fs = max(6, int(round(font_px)))
    for i, (img, cam) in enumerate(zip(views, cameras, strict=True)):
        canvas.paste(Image.fromarray(np.ascontiguousarray(img)), (i * w, band))
        if i < len(titles):
            draw.text((i * w + 5, band + 4), titles[i], fill=(70, 70, 70), font=_font(fs, False))
        _draw_labels(draw, cam, labels, fs, (i * w, band), (w, h))
    for k, line in enumerate(caption):
        size = fs + 3 if k == 0 else fs + 1
        y = 4 + CAPTION_LINE_PX * k + (CAPTION_LINE_PX - size) // 2
        draw.text((8, y), line, fill=(0, 0, 0) if k == 0 else (50, 50, 50),
                  font=_font(size, k == 0))
    return np.asarray(canvas).copy()


def _draw_labels(draw, cam: Camera, labels: Sequence[Label], fs: int, origin, size) -> None:
    if not labels:
        return
    px, inside = cam.project([lb.anchor for lb in labels])
    taken: list[tuple[float, float, float, float]] = []
    for lb, (x, y), ok in zip(labels, px, inside, strict=True):
        if not ok:
            continue
        color, face, weight, va = _STYLES[lb.style]
        font = _font(fs, weight == "bold")
        x0, t, r, b = draw.textbbox((0, 0), lb.text, font=font)
        tw, th = r - x0, b - t
        cx = origin[0] + min(max(x, tw / 2 + 3), size[0] - tw / 2 - 3)
        top = origin[1] + (y - 4 - th - 2 if va == "bottom" else y + 4)
        top = _free_row(taken, cx - tw / 2 - 3, cx + tw / 2 + 3, top, th + 4,
                        -1 if va == "bottom" else 1)
        top = min(max(top, origin[1] + 2), origin[1] + size[1] - th - 4)
        box = (cx - tw / 2 - 3, top - 1, cx + tw / 2 + 3, top + th + 3)
        taken.append(box)
        draw.rounded_rectangle(box, radius=3, fill=(*_rgb(face[:3]), int(face[3] * 255)))
        draw.text((cx - tw / 2 - x0, top + 1 - t), lb.text, fill=_rgb(color), font=font)


def _free_row(taken, x0: float, x1: float, top: float, h: float, step: int) -> float:
    """`top`, moved up (step -1) or down (+1) until a label of height `h` there overlaps none
    of the `taken` boxes (at most a few label heights away)."""
    for _ in range(6):
        hit = [b for b in taken if b[0] < x1 and x0 < b[2] and b[1] < top + h and top < b[3]]
        if not hit:
            break
        top = (min(b[1] for b in hit) - h) if step < 0 else max(b[3] for b in hit) + 1
    return top


def save_png(image: np.ndarray, out_png: str | Path) -> Path:
    """Write an RGB uint8 array as a PNG."""
    from PIL import Image

    out = Path(out_png)
    Image.fromarray(np.ascontiguousarray(image)).save(out, format="PNG", optimize=True)
    return out
