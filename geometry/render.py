"""Pictures for people: a 3-D snapshot of a scene with the Panda, and a contact sheet of channels.

`render_scene` builds its own PyBullet DIRECT client (visual shapes only, no physics), renders
one frame with the TinyRenderer (software, works headless) and disconnects, so it touches no
other world. `contact_sheet` draws image channels (the classifier's 10, or any number) into a
PNG grid with matplotlib's Agg canvas, without pyplot's global state; the dataset `show`
command imports it too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from geometry.bullet import c_output_silenced, p, pybullet_data
from geometry.encoding import CHANNEL_NAMES
from geometry.robot import HOME_Q  # the pose shown when no q is given
from geometry.robot import URDF as PANDA_URDF
from geometry.scene import Scene, Surface

_FINGER_JOINTS = (9, 10)
_FINGER_OPEN = 0.04
_SHELF_COLOR = (0.78, 0.74, 0.66, 1.0)  # shelves drawn lighter than the table unless coloured
_POSE_MARK = (0.035, 0.035, 0.002)  # free named poses: thin yellow squares on their surface


def _quat(yaw: float) -> list[float]:
    return [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]


def _add_box(cid: int, center: Sequence[float], size: Sequence[float], yaw: float,
             rgba: Sequence[float]) -> None:
    shape = p.createVisualShape(p.GEOM_BOX, halfExtents=[s / 2 for s in size],
                                rgbaColor=list(rgba), physicsClientId=cid)
    p.createMultiBody(baseMass=0, baseVisualShapeIndex=shape, basePosition=list(center),
                      baseOrientation=_quat(yaw), physicsClientId=cid)


def render_scene(scene: Scene, out_png: str | Path,
                 robot_q: Sequence[float] | np.ndarray | None = None, *,
                 width: int = 640, height: int = 480) -> Path:
    """Write a PNG snapshot of `scene` with the Panda at `robot_q` (7 joints; default HOME_Q).

    Drawn: the table, the surfaces (default-coloured shelves a little lighter than the table),
    every placed box in its colour, and each named pose that no box occupies as a thin yellow
    square. The camera looks at the robot from the front right, above the table.
    """
    q = HOME_Q if robot_q is None else tuple(float(v) for v in robot_q)
    if len(q) != 7:
        raise ValueError(f"robot_q must have 7 joint values, got {len(q)}")
    with c_output_silenced():
        cid = p.connect(p.DIRECT)
    try:
        default = Surface.__dataclass_fields__["color"].default
        for s in scene.all_surfaces():
            color = _SHELF_COLOR if s.name != scene.table.name and s.color == default else s.color
            _add_box(cid, s.center, s.size, s.yaw, color)
        for name, pose in scene.placements.items():
            box = scene.box(name)
            _add_box(cid, pose.position, box.size, pose.yaw, box.color)
        occupied = {(pose.x, pose.y) for pose in scene.placements.values()}
        for np_ in scene.poses:
            if (np_.x, np_.y) not in occupied:
                top = scene.surface(np_.surface).top
                _add_box(cid, (np_.x, np_.y, top + _POSE_MARK[2] / 2), _POSE_MARK, np_.yaw,
                         (0.95, 0.85, 0.2, 1.0))
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)
        robot = p.loadURDF(PANDA_URDF, [0, 0, 0], useFixedBase=True, physicsClientId=cid)
        for j, v in enumerate(q):
            p.resetJointState(robot, j, v, physicsClientId=cid)
        for j in _FINGER_JOINTS:
            p.resetJointState(robot, j, _FINGER_OPEN, physicsClientId=cid)
        view = p.computeViewMatrix(cameraEyePosition=[1.75, -1.25, 1.35],
                                   cameraTargetPosition=[0.25, 0.05, 0.25],
                                   cameraUpVector=[0, 0, 1], physicsClientId=cid)
        proj = p.computeProjectionMatrixFOV(fov=50, aspect=width / height, nearVal=0.05,
                                            farVal=10.0, physicsClientId=cid)
        _, _, rgba, _, _ = p.getCameraImage(
            width, height, view, proj, renderer=p.ER_TINY_RENDERER, shadow=1,
            lightDirection=[1.0, -0.6, 2.0], physicsClientId=cid)
    finally:
        p.disconnect(cid)
    image = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
    return _save_rgb(image, out_png)


def _save_rgb(image: np.ndarray, out_png: str | Path) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    h, w = image.shape[:2]
    fig = Figure(figsize=(w / 100, h / 100), dpi=100)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(image, interpolation="nearest")
    ax.set_axis_off()
    out = Path(out_png)
    fig.savefig(out, dpi=100)
    return out


def contact_sheet(channels: np.ndarray, out_png: str | Path,
                  titles: Sequence[str] | None = None, *, title: str | None = None,
                  ncols: int = 5) -> Path:
    """Write the channels of a (C, H, W) array as a grid of grey images (0 black, 1 white).

    `titles` names each channel (default: the encoding's channel names when C = 10, else
    "channel i"); `title` goes above the grid (for example the action and its label). Values
    are shown on the fixed range [0, 1], so pictures of different scenes compare.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    arr = np.asarray(channels)
    if arr.ndim != 3:
        raise ValueError(f"channels must be a (C, H, W) array, got shape {arr.shape}")
    n = arr.shape[0]
    if titles is None:
        titles = CHANNEL_NAMES if n == len(CHANNEL_NAMES) else [f"channel {i}" for i in range(n)]
    if len(titles) != n:
        raise ValueError(f"{len(titles)} titles for {n} channels")
    cols = max(1, min(ncols, n))
    rows = max(1, math.ceil(n / cols))
    fig = Figure(figsize=(2.2 * cols, 2.45 * rows + (0.4 if title else 0.0)), dpi=100)
    FigureCanvasAgg(fig)
    for i in range(rows * cols):
        ax = fig.add_subplot(rows, cols, i + 1)
        ax.set_xticks([])
        ax.set_yticks([])
        if i < n:
            ax.imshow(arr[i], cmap="gray", vmin=0.0, vmax=1.0, interpolation="nearest")
            ax.set_title(titles[i], fontsize=9)
        else:
            ax.set_axis_off()
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    out = Path(out_png)
    fig.savefig(out, dpi=100)
    return out
