"""Pictures for people: a scene with the Panda in two labelled views, and a contact sheet.

`SceneRenderer` builds its own PyBullet DIRECT client (visual shapes only, no physics) with the
scene's surfaces, boxes, pose markers and the Panda, and renders `Moment`s (where the boxes
stand, the arm, what the hand holds) with the TinyRenderer (software, works headless): an
oblique and a top view fitted to the scene's extent (`geometry.render_camera`), with box and
pose names and a caption drawn over them (`geometry.render_overlay`). It touches no other
world, and one renderer draws many moments (an animation) without rebuilding anything.
`render_scene` writes one such picture. Names, captions and the parts to highlight are plain
strings from the caller: this module knows nothing of PDDL.

`contact_sheet` draws image channels (the classifier's 10, or any number) into a PNG grid with
matplotlib's Agg canvas, without pyplot's global state; the dataset `show` command imports it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from geometry.bullet import c_output_silenced, p, pybullet_data
from geometry.encoding import CHANNEL_NAMES
from geometry.grasps import invert, matrix_pose, pose_matrix
from geometry.render_camera import Camera, scene_cameras
from geometry.render_overlay import Label, caption_height, compose, save_png
from geometry.robot import HAND_LINK, HOME_Q, LINK_NAMES, TCP_LINK
from geometry.robot import URDF as PANDA_URDF
from geometry.scene import Pose, Scene, Surface
from geometry.state import Held

RGBA = tuple[float, float, float, float]

_FINGER_JOINTS = (9, 10)
_FINGER_OPEN = 0.04
_SHELF_COLOR = (0.78, 0.74, 0.66, 1.0)  # shelves drawn lighter than the table unless coloured
_POSE_MARK = (0.03, 0.03, 0.002)  # free named poses: thin yellow squares on their surface
_POSE_COLOR = (0.95, 0.8, 0.1, 1.0)
_ARM_COLOR = (0.88, 0.88, 0.9, 1.0)
_HAND_COLOR = (0.3, 0.3, 0.36, 1.0)  # hand and fingers darker: the grasp shows
_HIDDEN = (0.0, 0.0, -50.0)       # where a box that is not in the world waits, out of view
HIGHLIGHT: RGBA = (1.0, 0.1, 0.8, 1.0)
"""The tint of the parts a picture points at (what collided)."""
TARGET: RGBA = (1.0, 0.1, 0.8, 1.0)
"""The colour of a target footprint (where a place was meant to put a box)."""
VIEW_TITLES = ("oblique", "top (robot at the bottom)")


@dataclass(frozen=True)
class Moment:
    """What one picture shows: where the standing boxes are, the arm's 7 joints, the held box
    (drawn in the hand, where the grasp puts it), and a target footprint to mark, if any."""

    placements: Mapping[str, Pose]
    q: Sequence[float] | np.ndarray = field(default_factory=lambda: tuple(HOME_Q))
    held: Held | None = None
    target: tuple[str, Pose] | None = None   # (box, pose): its footprint drawn at the pose


def _quat(yaw: float) -> list[float]:
    return [0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]


def _joints(q) -> tuple[float, ...]:
    values = tuple(float(v) for v in (HOME_Q if q is None else q))
    if len(values) != 7:
        raise ValueError(f"robot_q must have 7 joint values, got {len(values)}")
    return values


class SceneRenderer:
    """Draws moments of one scene (see the module docstring). Close it, or use `with`."""

    def __init__(self, scene: Scene, view_width: int, view_height: int) -> None:
        if view_width < 8 or view_height < 8:
            raise ValueError(f"views of {view_width} x {view_height} px are too small to draw")
        self.scene = scene
        self.cameras: tuple[Camera, ...] = scene_cameras(scene, view_width, view_height)
        with c_output_silenced():
            self.cid = p.connect(p.DIRECT)
        self._parts: dict[str, tuple[int, int]] = {}     # name -> (body, link)
        self._colors: dict[tuple[int, int], list[float]] = {}
        self._tinted: list[tuple[int, int]] = []
        default = Surface.__dataclass_fields__["color"].default
        for s in scene.all_surfaces():
            color = _SHELF_COLOR if s.name != scene.table.name and s.color == default else s.color
            self._parts[s.name] = (self._add_box(s.center, s.size, s.yaw, color), -1)
        self._boxes = {b.name: self._add_box(_HIDDEN, b.size, 0.0, b.color) for b in scene.boxes}
        self._parts.update({n: (body, -1) for n, body in self._boxes.items()})
        self._marks = {}
        for np_ in scene.poses:
            top = scene.surface(np_.surface).top
            self._marks[np_.name] = (self._add_box(_HIDDEN, _POSE_MARK, 0.0, _POSE_COLOR),
                                     (np_.x, np_.y, top + _POSE_MARK[2] / 2), np_.yaw)
        self._target = self._add_box(_HIDDEN, (1.0, 1.0, 0.003), 0.0, TARGET)
        self._target_size: tuple[float, float] | None = None
        p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.cid)
        # the collision meshes, drawn: the shapes the planner checks, and 4x faster to render
        # than the visual meshes (whose triangles cost ~0.2 s a view whatever the image size)
        self.robot = p.loadURDF(PANDA_URDF, [0, 0, 0], useFixedBase=True,
                                flags=p.URDF_IGNORE_VISUAL_SHAPES, physicsClientId=self.cid)
        for j in _FINGER_JOINTS:
            p.resetJointState(self.robot, j, _FINGER_OPEN, physicsClientId=self.cid)
        for link, name in LINK_NAMES.items():
            self._parts[name] = (self.robot, link)
        for shape in p.getVisualShapeData(self.robot, physicsClientId=self.cid):
            link = shape[1]
            color = _HAND_COLOR if link >= HAND_LINK else _ARM_COLOR
            self._colors[(self.robot, link)] = list(color)
            p.changeVisualShape(self.robot, link, rgbaColor=list(color), physicsClientId=self.cid)

    def _add_box(self, center, size, yaw: float, rgba) -> int:
        shape = p.createVisualShape(p.GEOM_BOX, halfExtents=[s / 2 for s in size],
                                    rgbaColor=list(rgba), physicsClientId=self.cid)
        body = p.createMultiBody(baseMass=0, baseVisualShapeIndex=shape,
                                 basePosition=list(center), baseOrientation=_quat(yaw),
                                 physicsClientId=self.cid)
        self._colors[(body, -1)] = list(rgba)
        return body

    def close(self) -> None:
        if self.cid >= 0:
            p.disconnect(self.cid)
            self.cid = -1

    def __enter__(self) -> SceneRenderer:  # noqa: PYI034
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def known_part(self, name: str) -> bool:
        """Whether `name` is a surface, a box or a link of the robot (one that can be tinted)."""
        return name in self._parts

    # ---- one moment ----------------------------------------------------------------------

    def pose_of_held(self, held: Held) -> tuple[np.ndarray, np.ndarray]:
        """World (position, quaternion) of the held box with the arm where it is now."""
        s = p.getLinkState(self.robot, TCP_LINK, computeForwardKinematics=True,
                           physicsClientId=self.cid)
        T = pose_matrix(s[4], s[5]) @ invert(held.grasp.box_T_hand)
        return matrix_pose(T)

    def _pose(self, m: Moment) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Set the arm and every box for `m`; the world pose of each box in view."""
        for j, v in enumerate(_joints(m.q)):
            p.resetJointState(self.robot, j, v, physicsClientId=self.cid)
        where: dict[str, tuple[np.ndarray, np.ndarray]] = {
            n: (np.asarray(pose.position), np.asarray(_quat(pose.yaw)))
            for n, pose in m.placements.items()}
        if m.held is not None:
            where[m.held.box] = self.pose_of_held(m.held)
        for name, body in self._boxes.items():
            pos, quat = where.get(name, (np.asarray(_HIDDEN), np.asarray(_quat(0.0))))
            p.resetBasePositionAndOrientation(body, pos.tolist(), quat.tolist(),
                                              physicsClientId=self.cid)
        occupied = [pose for pose in m.placements.values()]
        for body, at, yaw in self._marks.values():
            free = all(math.hypot(at[0] - q.x, at[1] - q.y) > 0.01 for q in occupied)
            p.resetBasePositionAndOrientation(body, list(at if free else _HIDDEN), _quat(yaw),
                                              physicsClientId=self.cid)
        self._place_target(m)
        return where

    def _place_target(self, m: Moment) -> None:
        if m.target is None:
            p.resetBasePositionAndOrientation(self._target, list(_HIDDEN), _quat(0.0),
                                              physicsClientId=self.cid)
            return
        box, pose = m.target
        sx, sy, sz = self.scene.box(box).size
        if self._target_size != (sx, sy):
            p.removeBody(self._target, physicsClientId=self.cid)
            self._target = self._add_box(_HIDDEN, (sx, sy, 0.003), 0.0, TARGET)
            self._target_size = (sx, sy)
        p.resetBasePositionAndOrientation(self._target, [pose.x, pose.y, pose.z - sz / 2 + 0.002],
                                          _quat(pose.yaw), physicsClientId=self.cid)

    def _tint(self, names: Iterable[str]) -> None:
        for key in self._tinted:
            p.changeVisualShape(key[0], key[1], rgbaColor=self._colors[key],
                                physicsClientId=self.cid)
        self._tinted = []
        for name in names:
            found = self._parts.get(name)
            if found is not None:
                p.changeVisualShape(found[0], found[1], rgbaColor=list(HIGHLIGHT),
                                    physicsClientId=self.cid)
                self._tinted.append(found)

    def views(self, m: Moment, highlight: Iterable[str] = ()) -> list[np.ndarray]:
        """The raw views of `m` (H x W x 3 uint8, one per camera), `highlight` tinted."""
        self._pose(m)
        self._tint(highlight)
        out = []
        for cam in self.cameras:
            _, _, rgba, _, _ = p.getCameraImage(
                cam.width, cam.height, list(cam.view), list(cam.proj),
                renderer=p.ER_TINY_RENDERER, shadow=1, lightDirection=[1.0, -0.6, 2.0],
                physicsClientId=self.cid)
            out.append(np.asarray(rgba, dtype=np.uint8).reshape(cam.height, cam.width, 4)
                       [:, :, :3].copy())
        return out

    def labels(self, m: Moment, highlight: Iterable[str] = (), *,
               poses: bool = True) -> list[Label]:
        """Box names above each box (the held one with its grasp type), pose names below each
        pose's point, the names in `highlight` (in the alert style, robot links and surfaces
        too) and the target's box name."""
        alert = set(highlight)
        out = []
        for name, (pos, _) in self._pose(m).items():
            top = (float(pos[0]), float(pos[1]), float(pos[2]) + self.scene.box(name).size[2] / 2)
            held = m.held if m.held is not None and m.held.box == name else None
            text = name if held is None else f"{name} (held, {held.grasp.type.value})"
            style = "alert" if name in alert else "box" if held is None else "held"
            out.append(Label(text, top, style))
        for np_ in self.scene.poses if poses else ():
            z = self.scene.surface(np_.surface).top
            out.append(Label(np_.name, (np_.x, np_.y, z), "pose"))
        surfaces = {s.name: s for s in self.scene.all_surfaces()}
        for name in sorted(alert):
            part = self._parts.get(name)
            if name in surfaces:
                s = surfaces[name]
                out.append(Label(name, (s.center[0], s.center[1], s.top), "alert"))
            elif part is not None and part[0] == self.robot:
                out.append(Label(name, self._link_position(part[1]), "alert"))
        if m.target is not None:
            box, pose = m.target
            out.append(Label(f"target of {box}", (pose.x, pose.y, pose.z), "target"))
        return out

    def _link_position(self, link: int) -> tuple[float, float, float]:
        if link < 0:
            pos = p.getBasePositionAndOrientation(self.robot, physicsClientId=self.cid)[0]
        else:
            pos = p.getLinkState(self.robot, link, computeForwardKinematics=True,
                                 physicsClientId=self.cid)[4]
        return (float(pos[0]), float(pos[1]), float(pos[2]))

    def picture(self, m: Moment, caption: Sequence[str] = (), highlight: Iterable[str] = (),
                *, labels: bool = True, poses: bool = True, font_px: float = 10.0
                ) -> np.ndarray:
        """The labelled views of `m` side by side under `caption`: an RGB uint8 array
        (`labels` False: no names at all; `poses` False: box names only)."""
        names = list(highlight)
        views = self.views(m, names)
        marks = self.labels(m, names, poses=poses) if labels else []
        return compose(views, self.cameras, marks, caption, VIEW_TITLES, font_px=font_px)


def render_scene(scene: Scene, out_png: str | Path,
                 robot_q: Sequence[float] | np.ndarray | None = None, *,
                 held: Held | None = None, caption: Sequence[str] = (),
                 highlight: Iterable[str] = (), target: tuple[str, Pose] | None = None,
                 width: int = 960, height: int = 400) -> Path:
    """Write a PNG of `scene` with the Panda at `robot_q` (7 joints; default HOME_Q).

    The picture is `width` x `height` pixels: the oblique and the top view side by side under
    the caption lines. Drawn: the table, the surfaces (default-coloured shelves a little lighter
    than the table), every placed box in its colour with its name, `held` in the hand, each
    named pose with its name (a thin yellow square where no box stands), the parts named in
    `highlight` (surfaces, boxes, robot links) tinted, and `target`'s footprint.
    """
    moment = Moment(dict(scene.placements), _joints(robot_q), held, target)
    view_h = height - caption_height(len(caption))
    with SceneRenderer(scene, width // 2, view_h) as r:
        image = r.picture(moment, caption, highlight, font_px=_font_px(width))
    if image.shape[1] != width:   # an odd width: pad the last column
        image = np.pad(image, ((0, 0), (0, width - image.shape[1]), (0, 0)), constant_values=255)
    return save_png(image, out_png)


@dataclass(frozen=True)
class PictureSpec:
    """One picture of a set: the file, the moment, its caption lines, the parts to tint."""

    path: Path
    moment: Moment
    caption: tuple[str, ...] = ()
    highlight: tuple[str, ...] = ()


def render_pictures(scene: Scene, specs: Sequence[PictureSpec], *, width: int = 960,
                    height: int = 400) -> list[Path]:
    """Write a set of pictures of one scene (e.g. every step of a plan) with one renderer:
    the same framing (fitted to `scene`) and size in all of them, the caption band as tall as
    the longest caption. Cheaper than `render_scene` per picture (one world, built once)."""
    if not specs:
        return []
    lines = max(len(sp.caption) for sp in specs)
    view_h = height - caption_height(lines)
    out = []
    with SceneRenderer(scene, width // 2, view_h) as r:
        for sp in specs:
            caption = (*sp.caption, *("",) * (lines - len(sp.caption)))
            image = r.picture(sp.moment, caption, sp.highlight, font_px=_font_px(width))
            if image.shape[1] != width:
                image = np.pad(image, ((0, 0), (0, width - image.shape[1]), (0, 0)),
                               constant_values=255)
            out.append(save_png(image, sp.path))
    return out


def _font_px(width: int) -> float:
    """Label size for a picture `width` px wide: readable, and small on small pictures."""
    return float(min(11.0, max(6.0, width / 90)))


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
