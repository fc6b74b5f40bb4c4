"""An animation of a verified plan's trajectory: GIF (Pillow) or MP4 (imageio's ffmpeg plugin).

`plan_moments` walks every segment of every step of a `VerifyResult` (transit, approach, lift;
transfer, descend, retreat) and says, for each joint configuration, where the standing boxes
are and what the hand holds: a picked box stands until its lift begins and rides in the hand
with the segment's grasp until the place's retreat. `write_animation` sub-samples those
moments to `fps * seconds` frames (each step gets frames in proportion to its length, at least
two, and its last configuration is always shown, so no step vanishes), draws each with a
`SceneRenderer` (both views, box names but not pose names, which would crowd frames this
small; the step's caption names the pose) and writes the file with imageio.

Sizes: a 2-3 step plan at the defaults (480 px wide, 8 fps, 6 s) is a few hundred kB.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geometry.grasp_types import ActionKind
from geometry.render import Moment, SceneRenderer
from geometry.render_overlay import caption_height
from geometry.scene import Scene
from geometry.state import Held
from geometry.verify import VerifyResult

FORMATS = (".gif", ".mp4")


@dataclass(frozen=True)
class Animation:
    """What `write_animation` wrote: the file, its frame count, duration (s) and size (bytes)."""

    path: Path
    frames: int
    seconds: float
    bytes: int


def plan_moments(result: VerifyResult) -> list[list[Moment]]:
    """Per feasible step, the moment of each joint configuration of its trajectory."""
    start = result.start
    if start is None:
        raise ValueError("the result has no start state")
    before = start.placements
    out: list[list[Moment]] = []
    for sr in result.step_results:
        if not sr.result.feasible or sr.state is None:
            break
        after = sr.state.placements
        moments: list[Moment] = []
        for seg in sr.result.segments:
            held = None
            if seg.holding is not None and seg.grasp is not None:
                held = Held(seg.holding, seg.grasp)
                placed = {b: q for b, q in before.items() if b != seg.holding}
            elif sr.step.kind is ActionKind.PLACE:
                placed = after
            else:
                placed = before
            moments += [Moment(placed, tuple(map(float, q)), held) for q in seg.path]
        out.append(moments)
        before = after
    return out


def sample(steps: Sequence[Sequence[Moment]], frames: int) -> list[tuple[int, Moment]]:
    """About `frames` (step index, moment) pairs spread over the steps by their length: at
    least two per step, its last moment always among them."""
    total = sum(len(s) for s in steps) or 1
    out: list[tuple[int, Moment]] = []
    for k, moments in enumerate(steps):
        if not moments:
            continue
        n = max(2, round(frames * len(moments) / total))
        idx = np.unique(np.linspace(0, len(moments) - 1, min(n, len(moments))).round().astype(int))
        out += [(k, moments[i]) for i in idx]
    return out


def write_animation(scene: Scene, result: VerifyResult, out: str | Path,
                    captions: Sequence[str] = (), *, fps: float = 8.0, seconds: float = 6.0,
                    width: int = 480, height: int = 220, hold_last: float = 1.0) -> Animation:
    """Write the trajectory of `result` (in `scene`, its boxes as at the plan's start) to `out`
    (.gif, or .mp4 with imageio-ffmpeg installed); see the module docstring. `captions[k]` is
    the first caption line of step k (default "step k+1"); the second says what the hand
    holds. The last frame stays `hold_last` seconds."""
    path = Path(out)
    if path.suffix.lower() not in FORMATS:
        raise ValueError(f"animation file {path}: expected a name ending in "
                         f"{' or '.join(FORMATS)}")
    if fps <= 0 or seconds <= 0:
        raise ValueError("fps and seconds must be positive")
    steps = plan_moments(result)
    if not any(steps):
        raise ValueError("the result has no feasible step to animate")
    chosen = sample(steps, max(2, int(round(fps * seconds))))
    n = len(steps)
    view_h = height - caption_height(2)
    frames = []
    with SceneRenderer(scene, width // 2, view_h) as r:
        for k, m in chosen:
            title = captions[k] if k < len(captions) else f"step {k + 1} of {n}"
            hand = (f"holding {m.held.box} ({m.held.grasp.type.value})" if m.held is not None
                    else "hand empty")
            frames.append(r.picture(m, (title, hand), poses=False,
                                    font_px=max(6.0, width / 60)))
    frames += [frames[-1]] * int(round(hold_last * fps))
    _write(path, frames, fps)
    return Animation(path, len(frames), len(frames) / fps, path.stat().st_size)


def _write(path: Path, frames: list[np.ndarray], fps: float) -> None:
    import imageio.v3 as iio

    if path.suffix.lower() == ".gif":
        iio.imwrite(path, np.stack(frames), extension=".gif", duration=1000.0 / fps, loop=0)
        return
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise ValueError(f"writing {path.name} (MP4) needs the imageio-ffmpeg package "
                         "(pip install imageio-ffmpeg); a .gif name needs nothing more") from None
    even = [f[: f.shape[0] // 2 * 2, : f.shape[1] // 2 * 2] for f in frames]
    iio.imwrite(path, np.stack(even), extension=".mp4", fps=fps, codec="libx264")
