"""Random training scenes as in the paper: a large table with the Panda at its centre, 0-4
floating support surfaces (plates, shelves) of random size, height and pose, and boxes of random
sizes placed by the three placement types (random pose on a random surface, near another box,
under a surface). Every scene is collision-free (boxes vs boxes vs surfaces vs the robot's base
column and its home-configuration arm) and deterministic per seed
(`numpy.random.default_rng(seed)`, never the global RNG).

The sampler is pure geometry on the `geometry.scene` dataclasses (no PyBullet): boxes stand
upright with a yaw only, so every solid is a rotated rectangle in (x, y) times an interval in z,
and two solids intersect iff their footprints overlap (separating-axis test) and their z
intervals overlap. Touching (a box standing on its surface) is not an intersection.

Robot keep-out (world frame, robot base at the origin on the table top): the Panda's base column
is kept clear by `BASE_KEEPOUT`, and the arm in `geometry.robot.HOME_Q` (elbow up over the base,
hand about 0.3 m in front at z ~0.4-0.6 m) by `HOME_ARM_KEEPOUT`, so that every action can be
checked from the home configuration without the start itself colliding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from geometry.scene import Box, Pose, Scene, Surface

# the collision geometry; its "X as X" names are re-exported for the sampler's callers
from learn.scene_solids import BASE_KEEPOUT as BASE_KEEPOUT
from learn.scene_solids import HOME_ARM_KEEPOUT as HOME_ARM_KEEPOUT
from learn.scene_solids import (
    ROBOT_KEEPOUT,
    box_solid,
    footprint_inside,
    footprints_overlap,
    solids_intersect,
    surface_solid,
)
from learn.scene_solids import Solid as Solid
from learn.scene_solids import scene_collisions as scene_collisions

SAMPLER_VERSION = 1


class PlacementType(str, Enum):  # noqa: UP042 (a StrEnum would change str()/format() of a member)
    """The paper's three placement types, also used for the place targets of the labels."""

    RANDOM = "random"  # random pose on a random support surface (the table included)
    NEAR = "near"      # beside another box on the same surface, a small gap apart
    UNDER = "under"    # on the table (or a lower surface) under a floating surface


PLACEMENT_ORDER: tuple[PlacementType, ...] = (
    PlacementType.RANDOM, PlacementType.NEAR, PlacementType.UNDER,
)



@dataclass(frozen=True)
class SamplerConfig:
    """Ranges of the random scene parameters (metres, radians). The defaults follow the paper's
    description (a large table, up to 4 shelves within the Panda's reach of ~0.85 m, boxes that
    are graspable on at least one horizontal side)."""

    table_size: tuple[float, float, float] = (2.0, 2.0, 0.05)
    max_surfaces: int = 4
    surface_radius: tuple[float, float] = (0.38, 0.72)  # distance of a surface centre from base
    surface_depth: tuple[float, float] = (0.16, 0.40)   # along the direction to the robot
    surface_width: tuple[float, float] = (0.22, 0.70)   # across it
    surface_thickness: tuple[float, float] = (0.015, 0.04)
    surface_top: tuple[float, float] = (0.10, 0.55)     # height of the upper face above the table
    surface_yaw_noise: float = 0.5                      # around facing the robot
    box_narrow_side: tuple[float, float] = (0.03, 0.065)  # under the 0.07 m grasp width
    box_other_side: tuple[float, float] = (0.03, 0.12)   # may exceed it
    box_height: tuple[float, float] = (0.05, 0.18)
    table_radius: tuple[float, float] = (0.30, 0.80)    # where boxes go on the table
    near_gap: tuple[float, float] = (0.005, 0.06)       # gap between "near" boxes
    under_clearance: float = 0.02                       # min space above a box under a surface
    placement_weights: tuple[float, float, float] = (0.5, 0.25, 0.25)  # random, near, under
    attempts: int = 200                                 # per box placement before giving up
    # Cupboards (an extension of the paper, 0 = the paper's scenes, byte for byte): each surface
    # after the first is, with this probability, stacked over an earlier one with the same
    # footprint, `cupboard_gap` top to top, so boxes stand on a shelf under another shelf.
    cupboard_share: float = 0.0
    cupboard_gap: tuple[float, float] = (0.17, 0.36)
    cupboard_top: float = 0.80                          # highest top of a stacked shelf
    # UNDER placements also on a lower surface (a cupboard's lower shelf), not only the table
    under_on_surfaces: bool = False
    # RANDOM poses on the table uniform over the ring's area rather than in radius (False: the
    # paper's), so a wide ring is not crowded towards the base
    table_area_uniform: bool = False
    # The "rows" layout's scene builder (`sample_rows_scene`; False: the paper's builder): a tray
    # with a tight row of up to `row_max` boxes, with `rack_share` a level over it, and boxes
    # under low plates `cover_clearance` (bottom minus box top) above them
    rows_and_covers: bool = False
    row_max: int = 5
    row_yaw_noise: float = 0.05
    rack_share: float = 0.5
    tray_radius: tuple[float, float] = (0.38, 0.62)
    tray_depth: tuple[float, float] = (0.12, 0.30)
    tray_width: tuple[float, float] = (0.25, 0.70)
    tray_top: tuple[float, float] = (0.01, 0.15)
    cover_size: tuple[float, float] = (0.14, 0.32)
    cover_clearance: tuple[float, float] = (0.008, 0.20)


DEFAULT_CONFIG = SamplerConfig()

# Named scene distributions that `dataset generate --layout` offers. "paper" is the paper's
# (and every dataset made before layouts existed); "cupboards" adds stacked shelves and boxes
# under them on lower shelves, as in the Reorder and Unpack benchmark scenes; "reach" puts boxes
# on the table from the edge of the base's keep-out (0.2 m) to 1.2 m, well past the Panda's
# ~0.85 m reach, uniformly over the ring's area (the 2 m table keeps them inside the pictured
# workspace, so beyond ~1 m only towards its corners), with at most 2 shelves reaching out to
# 0.85 m, so that the ring the arm cannot reach is labelled rather than extrapolated into;
# "rows" (`sample_rows_scene`) puts a tight row of boxes on a tray, often under a rack's second
# level, and boxes under plates just above their tops, with tight gaps for "near" boxes.
REACH_TABLE_RADIUS = (0.20, 1.20)
REACH_SURFACE_RADIUS = (0.38, 0.85)
LAYOUTS: dict[str, SamplerConfig] = {
    "paper": DEFAULT_CONFIG,
    "cupboards": SamplerConfig(cupboard_share=0.6, under_on_surfaces=True),
    "reach": SamplerConfig(table_radius=REACH_TABLE_RADIUS, table_area_uniform=True,
                           surface_radius=REACH_SURFACE_RADIUS, max_surfaces=2),
    "rows": SamplerConfig(rows_and_covers=True, near_gap=(0.005, 0.03), under_clearance=0.01,
                          under_on_surfaces=True, max_surfaces=2, table_radius=(0.30, 0.75)),
}
DEFAULT_LAYOUT = "paper"


def layout_config(layout: str) -> SamplerConfig:
    """The sampler configuration of a named layout; ValueError naming the known ones."""
    try:
        return LAYOUTS[layout]
    except KeyError:
        raise ValueError(f"unknown scene layout {layout!r}; expected one of "
                         f"{', '.join(LAYOUTS)}") from None


class SamplingError(RuntimeError):
    """No valid scene for these parameters within the attempt budget (should not happen with
    the default configuration)."""


# ---------------------------------------------------------------- sampling

def _uniform(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(lo_hi[0], lo_hi[1]))


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _sample_surface(rng: np.random.Generator, name: str, cfg: SamplerConfig) -> Surface:
    r = _uniform(rng, cfg.surface_radius)
    theta = float(rng.uniform(-math.pi, math.pi))
    depth, width = _uniform(rng, cfg.surface_depth), _uniform(rng, cfg.surface_width)
    thick = _uniform(rng, cfg.surface_thickness)
    top = _uniform(rng, cfg.surface_top)
    yaw = _wrap(theta + float(rng.uniform(-cfg.surface_yaw_noise, cfg.surface_yaw_noise)))
    return Surface(name, (r * math.cos(theta), r * math.sin(theta), top - thick / 2.0),
                   (depth, width, thick), yaw, _surface_color(rng))


def _surface_color(rng: np.random.Generator) -> tuple[float, float, float, float]:
    grey = float(rng.uniform(0.45, 0.7))
    return (grey, grey * 0.85, grey * 0.7, 1.0)


def _sample_box(rng: np.random.Generator, name: str, cfg: SamplerConfig) -> Box:
    narrow, other = _uniform(rng, cfg.box_narrow_side), _uniform(rng, cfg.box_other_side)
    sx, sy = (narrow, other) if rng.random() < 0.5 else (other, narrow)
    color = tuple(float(c) for c in rng.uniform(0.1, 0.95, size=3)) + (1.0,)
    return Box(name, (sx, sy, _uniform(rng, cfg.box_height)), color)


def _pose_valid(scene: Scene, box: Box, pose: Pose, support: Surface, cfg: SamplerConfig,
                exclude: str) -> bool:
    """`box` at `pose` stands fully on `support` and hits nothing else in `scene`."""
    solid = box_solid(box, pose)
    corners = solid.corners_xy()
    if not footprint_inside(corners, support, margin=0.005):
        return False
    if support.name == scene.table.name:
        radii = np.hypot(corners[:, 0], corners[:, 1])
        if radii.min() < cfg.table_radius[0] or math.hypot(pose.x, pose.y) > cfg.table_radius[1]:
            return False
    others = [surface_solid(s) for s in scene.surfaces]
    others += [box_solid(scene.box(n), p) for n, p in scene.placements.items() if n != exclude]
    return not any(solids_intersect(solid, o) for o in (*others, *ROBOT_KEEPOUT))


def _on(support: Surface, box: Box, u: float, v: float, yaw: float) -> Pose:
    x, y = support.to_world(u, v)
    return Pose(x, y, support.top + box.size[2] / 2.0, _wrap(yaw))


def _try_random(rng, scene: Scene, box: Box, cfg: SamplerConfig) -> tuple[Pose, Surface]:
    support = scene.all_surfaces()[int(rng.integers(len(scene.all_surfaces())))]
    yaw = float(rng.uniform(-math.pi, math.pi))
    if support.name == scene.table.name:
        if cfg.table_area_uniform:
            lo, hi = cfg.table_radius
            r = math.sqrt(float(rng.uniform(lo * lo, hi * hi)))
        else:
            r = _uniform(rng, cfg.table_radius)
        th = float(rng.uniform(-math.pi, math.pi))
        x, y = r * math.cos(th), r * math.sin(th)
        return Pose(x, y, support.top + box.size[2] / 2.0, yaw), support
    u = float(rng.uniform(-support.size[0] / 2.0, support.size[0] / 2.0))
    v = float(rng.uniform(-support.size[1] / 2.0, support.size[1] / 2.0))
    return _on(support, box, u, v, yaw), support


def _support_of(scene: Scene, box: Box, pose: Pose) -> Surface:
    bottom = pose.z - box.size[2] / 2.0
    for s in scene.all_surfaces():
        if abs(s.top - bottom) < 1e-6 and footprint_inside(
                np.array([[pose.x, pose.y]]), s):
            return s
    return scene.table


def _try_near(rng, scene: Scene, box: Box, cfg: SamplerConfig, exclude: str):
    placed = [(n, p) for n, p in scene.placements.items() if n != exclude]
    if not placed:
        return None
    name, ref = placed[int(rng.integers(len(placed)))]
    other = scene.box(name)
    yaw = ref.yaw + float(rng.normal(0.0, 0.15))
    side = int(rng.integers(4))  # +x, -x, +y, -y of the reference box
    gap = _uniform(rng, cfg.near_gap)
    # half extents of both boxes along the chosen axis, measured in the reference's frame
    along = 0 if side < 2 else 1
    dist = other.size[along] / 2.0 + gap + _half_extent(box, yaw - ref.yaw, along)
    sign = 1.0 if side % 2 == 0 else -1.0
    slide = float(rng.uniform(-0.5, 0.5)) * other.size[1 - along]
    local = [0.0, 0.0]
    local[along], local[1 - along] = sign * dist, slide
    c, s = math.cos(ref.yaw), math.sin(ref.yaw)
    x = ref.x + c * local[0] - s * local[1]
    y = ref.y + s * local[0] + c * local[1]
    support = _support_of(scene, other, ref)
    return Pose(x, y, support.top + box.size[2] / 2.0, _wrap(yaw)), support


def _half_extent(box: Box, rel_yaw: float, axis: int) -> float:
    """Half extent of `box` (yawed by rel_yaw relative to a frame) along that frame's axis."""
    c, s = abs(math.cos(rel_yaw)), abs(math.sin(rel_yaw))
    hx, hy = box.size[0] / 2.0, box.size[1] / 2.0
    return c * hx + s * hy if axis == 0 else s * hx + c * hy


def _try_under(rng, scene: Scene, box: Box, cfg: SamplerConfig):
    """A pose under a random cover high enough for the box: on the table, or with
    `cfg.under_on_surfaces` on the highest surface under that point with room for the box
    (e.g. a cupboard's lower shelf)."""
    need = box.size[2] + cfg.under_clearance
    covers = [s for s in scene.surfaces if s.bottom - scene.table.top >= need]
    if not covers:
        return None
    cover = covers[int(rng.integers(len(covers)))]
    # a point under the cover's footprint
    u = float(rng.uniform(-0.4, 0.4)) * cover.size[0]
    v = float(rng.uniform(-0.4, 0.4)) * cover.size[1]
    yaw = cover.yaw + float(rng.normal(0.0, 0.3))
    x, y = cover.to_world(u, v)
    support = scene.table
    if cfg.under_on_surfaces:
        point = np.array([[x, y]])
        below = [s for s in scene.surfaces
                 if s.name != cover.name and s.top <= cover.bottom - need
                 and footprint_inside(point, s)]
        support = max(below, key=lambda s: s.top, default=scene.table)
    return Pose(x, y, support.top + box.size[2] / 2.0, _wrap(yaw)), support


def _stacked_surface(rng: np.random.Generator, name: str, below: Surface,
                     cfg: SamplerConfig) -> Surface:
    """A shelf over `below` with its footprint and yaw, `cfg.cupboard_gap` higher (top to top)."""
    thick = _uniform(rng, cfg.surface_thickness)
    top = below.top + _uniform(rng, cfg.cupboard_gap)
    color = _surface_color(rng)
    x, y, _ = below.center
    return Surface(name, (x, y, top - thick / 2.0), (below.size[0], below.size[1], thick),
                   below.yaw, color)


def sample_placement(rng: np.random.Generator, scene: Scene, box: Box, kind: PlacementType,
                     cfg: SamplerConfig = DEFAULT_CONFIG, attempts: int | None = None
                     ) -> Pose | None:
    """A collision-free pose of `box` of placement type `kind` in `scene` (ignoring where `box`
    itself stands now, if it is placed), or None if none was found in `attempts` tries (e.g.
    UNDER with no surface high enough, NEAR with no other box)."""
    for _ in range(attempts or cfg.attempts):
        if kind is PlacementType.RANDOM:
            got = _try_random(rng, scene, box, cfg)
        elif kind is PlacementType.NEAR:
            got = _try_near(rng, scene, box, cfg, exclude=box.name)
        else:
            got = _try_under(rng, scene, box, cfg)
        if got is None:
            return None
        pose, support = got
        if _pose_valid(scene, box, pose, support, cfg, exclude=box.name):
            return pose
    return None


def _surfaces_ok(new: Surface, surfaces: list[Surface]) -> bool:
    solid = surface_solid(new)
    if any(solids_intersect(solid, k) for k in ROBOT_KEEPOUT):
        return False
    corners = solid.corners_xy()
    if np.hypot(corners[:, 0], corners[:, 1]).max() > 1.0:  # stay on the table and in view
        return False
    for s in surfaces:
        other = surface_solid(s)
        if not footprints_overlap(corners, other.corners_xy()):
            continue
        # stacked plates need room between them for a box, or they are one slab
        (lo, hi), (olo, ohi) = solid.z_range, other.z_range
        if not (lo >= ohi + 0.12 or olo >= hi + 0.12):
            return False
    return True


def sample_scene(seed: int, n_boxes: int = 2, cfg: SamplerConfig = DEFAULT_CONFIG) -> Scene:
    """One random, collision-free scene; the same seed always gives the same scene."""
    return sample_scene_typed(seed, n_boxes, cfg)[0]


def sample_scene_typed(seed: int, n_boxes: int = 2, cfg: SamplerConfig = DEFAULT_CONFIG
                       ) -> tuple[Scene, dict[str, PlacementType]]:
    """`sample_scene`, plus the placement type by which each box was placed.

    Boxes are named b0, b1, ... and surfaces s0, s1, ...; each box is placed by a placement type
    drawn with `cfg.placement_weights` (NEAR needs a box placed before it, UNDER a surface high
    enough; when the drawn type is impossible or fails, RANDOM is used instead).
    """
    if n_boxes < 1:
        raise ValueError("n_boxes must be at least 1")
    if cfg.rows_and_covers:
        return sample_rows_scene(seed, n_boxes, cfg)
    rng = np.random.default_rng(seed)
    tx, ty, tz = cfg.table_size
    table = Surface("table", (0.0, 0.0, -tz / 2.0), (tx, ty, tz), 0.0, (0.75, 0.65, 0.5, 1.0))
    surfaces: list[Surface] = []
    n_surfaces = int(rng.integers(0, cfg.max_surfaces + 1))
    for i in range(n_surfaces):
        for _ in range(cfg.attempts):
            if cfg.cupboard_share > 0 and surfaces and rng.random() < cfg.cupboard_share:
                cand = _stacked_surface(rng, f"s{i}", surfaces[int(rng.integers(len(surfaces)))],
                                        cfg)
                if cand.top > cfg.cupboard_top:
                    continue
            else:
                cand = _sample_surface(rng, f"s{i}", cfg)
            if _surfaces_ok(cand, surfaces):
                surfaces.append(cand)
                break
    scene = Scene(table=table, surfaces=tuple(surfaces), source=f"sample_scene(seed={seed})")
    types: dict[str, PlacementType] = {}
    for i in range(n_boxes):
        box = _sample_box(rng, f"b{i}", cfg)
        scene, types[box.name] = _place_paper_way(rng, scene, box, cfg, seed)
    return scene, types


def clearance_above(scene: Scene, box: Box, pose: Pose) -> float | None:
    """Free height between the top of `box` at `pose` and the lowest surface above its centre
    (None when nothing covers it): what decides whether a top grasp can fit in."""
    top = pose.z + box.size[2] / 2.0
    covers = [s.bottom for s in scene.surfaces if s.bottom >= top - 1e-9
              and footprint_inside(np.array([[pose.x, pose.y]]), s)]
    return min(covers) - top if covers else None


def without_box(scene: Scene, box_name: str) -> Scene:
    """The scene with `box_name` taken out of the placements (the box the hand holds)."""
    return scene.with_placements({n: p for n, p in scene.placements.items() if n != box_name})


# ---------------------------------------------------------------- the "rows" layout
#
# The "rows" scene layout: what pick-and-place problems contain and the paper's random scenes
# rarely do. Every scene has a tray (a low, often long and narrow surface) with a tight row of
# boxes on it, 0.005-0.03 m apart, so that a neighbour blocks the fingers of some grasps; with
# `SamplerConfig.rack_share` a second level over the tray (a two-level rack, its bottom just above
# the row's tallest box); and one or two boxes under a low plate whose bottom is
# `SamplerConfig.cover_clearance` above the box's top (on the table or on a lower surface), so
# that grasps from above fail and side grasps may pass. The other boxes are placed as in the
# paper (random, near, under), with the layout's tighter gaps.
#
# Scenes are random in every parameter (positions, sizes, heights, gaps): the distribution is
# of the same kinds as benchmark scenes, never the benchmark scenes themselves. Deterministic per
# seed, collision-free by the same 2.5-D tests as `learn.scene_sampler`.

EDGE_MARGIN = 0.01  # a row's end boxes keep this far from the tray's edges


def _with_box(scene: Scene, box: Box, pose: Pose | None = None) -> Scene:
    placements = dict(scene.placements)
    if pose is not None:
        placements[box.name] = pose
    boxes = scene.boxes if any(b.name == box.name for b in scene.boxes) else (*scene.boxes, box)
    return Scene(table=scene.table, surfaces=scene.surfaces, boxes=boxes,
                 placements=placements, source=scene.source)


def _with_surface(scene: Scene, surface: Surface) -> Scene:
    return Scene(table=scene.table, surfaces=(*scene.surfaces, surface), boxes=scene.boxes,
                 placements=dict(scene.placements), source=scene.source)


def _sample_tray(rng: np.random.Generator, name: str, cfg: SamplerConfig) -> Surface:
    """A low surface facing the robot, its long side (width, local y) across the view."""
    r = _uniform(rng, cfg.tray_radius)
    theta = float(rng.uniform(-math.pi, math.pi))
    depth, width = _uniform(rng, cfg.tray_depth), _uniform(rng, cfg.tray_width)
    top = _uniform(rng, cfg.tray_top)
    thick = min(_uniform(rng, cfg.surface_thickness), 0.8 * top)  # a low tray stays thin
    yaw = _wrap(theta + float(rng.uniform(-cfg.surface_yaw_noise, cfg.surface_yaw_noise)))
    return Surface(name, (r * math.cos(theta), r * math.sin(theta), top - thick / 2.0),
                   (depth, width, thick), yaw, _surface_color(rng))


def _cover_ok(scene: Scene, cover: Surface, cfg: SamplerConfig) -> bool:
    """`cover` stays on the table and in view, under `cfg.cupboard_top`, and hits nothing."""
    solid = surface_solid(cover)
    if cover.top > cfg.cupboard_top:
        return False
    if np.hypot(*solid.corners_xy().T).max() > 1.0:
        return False
    others = [surface_solid(s) for s in scene.surfaces]
    others += [box_solid(scene.box(n), p) for n, p in scene.placements.items()]
    return not any(solids_intersect(solid, o) for o in (*others, *ROBOT_KEEPOUT))


def _place_row(rng: np.random.Generator, scene: Scene, tray: Surface, n: int, start: int,
               cfg: SamplerConfig) -> tuple[Scene, list[str]]:
    """Up to `n` new boxes in a row along `tray`'s long side, `cfg.near_gap` apart; boxes that
    do not fit on the tray are left out (the caller places them otherwise)."""
    boxes = [_sample_box(rng, f"b{start + i}", cfg) for i in range(n)]
    yaws = [tray.yaw + float(rng.normal(0.0, cfg.row_yaw_noise)) for _ in boxes]
    gaps = [_uniform(rng, cfg.near_gap) for _ in boxes[1:]]
    halves = [_half_extent(b, y - tray.yaw, 1) for b, y in zip(boxes, yaws, strict=True)]
    while boxes:
        length = 2.0 * sum(halves) + sum(gaps[:len(boxes) - 1])
        slack = tray.size[1] - 2.0 * EDGE_MARGIN - length
        if slack >= 0.0:
            break
        boxes, yaws, halves = boxes[:-1], yaws[:-1], halves[:-1]
    if not boxes:
        return scene, []
    v = -tray.size[1] / 2.0 + EDGE_MARGIN + float(rng.uniform(0.0, slack))
    placed: list[str] = []
    for i, (box, yaw, half) in enumerate(zip(boxes, yaws, halves, strict=True)):
        v += half
        room = max(0.0, tray.size[0] / 2.0 - _half_extent(box, yaw - tray.yaw, 0)
                   - EDGE_MARGIN)
        u = float(rng.uniform(-room, room)) * 0.5
        x, y = tray.to_world(u, v)
        pose = Pose(x, y, tray.top + box.size[2] / 2.0, _wrap(yaw))
        grown = _with_box(scene, box)
        if not _pose_valid(grown, box, pose, tray, cfg, exclude=box.name):
            break
        scene = _with_box(grown, box, pose)
        placed.append(box.name)
        v += half + (gaps[i] if i < len(gaps) else 0.0)
    return scene, placed


def _add_rack_level(rng: np.random.Generator, scene: Scene, tray: Surface, row: list[str],
                    name: str, cfg: SamplerConfig) -> Scene:
    """An upper level with `tray`'s footprint, its bottom `cfg.cover_clearance` above the
    tallest box of `row` (unchanged scene when it would not fit)."""
    tallest = max((scene.placements[b].z + scene.box(b).size[2] / 2.0 for b in row),
                  default=tray.top + 0.12)
    thick = _uniform(rng, cfg.surface_thickness)
    bottom = tallest + _uniform(rng, cfg.cover_clearance)
    x, y, _ = tray.center
    level = Surface(name, (x, y, bottom + thick / 2.0), (tray.size[0], tray.size[1], thick),
                    tray.yaw, _surface_color(rng))
    return _with_surface(scene, level) if _cover_ok(scene, level, cfg) else scene


def _place_under_low_cover(rng: np.random.Generator, scene: Scene, box: Box, name: str,
                           cfg: SamplerConfig) -> Scene | None:
    """`box` on the table or a surface, with a new plate over it whose bottom is
    `cfg.cover_clearance` above the box's top; None when no such pair fits in the attempts."""
    for _ in range(cfg.attempts // 4):
        supports = scene.all_surfaces()
        support = supports[0] if rng.random() < 0.5 else supports[int(rng.integers(len(supports)))]
        yaw = float(rng.uniform(-math.pi, math.pi))
        if support.name == scene.table.name:
            r = _uniform(rng, cfg.table_radius)
            th = float(rng.uniform(-math.pi, math.pi))
            pose = Pose(r * math.cos(th), r * math.sin(th), support.top + box.size[2] / 2.0, yaw)
        else:
            u = float(rng.uniform(-0.5, 0.5)) * support.size[0]
            v = float(rng.uniform(-0.5, 0.5)) * support.size[1]
            x, y = support.to_world(u, v)
            pose = Pose(x, y, support.top + box.size[2] / 2.0, yaw)
        grown = _with_box(scene, box)
        if not _pose_valid(grown, box, pose, support, cfg, exclude=box.name):
            continue
        placed = _with_box(grown, box, pose)
        sx, sy = _uniform(rng, cfg.cover_size), _uniform(rng, cfg.cover_size)
        pyaw = _wrap(yaw + float(rng.normal(0.0, 0.2)))
        # the plate's centre within reach of covering the whole box
        rel = pyaw - yaw
        hx = max(0.0, sx / 2.0 - _half_extent(box, rel, 0) - EDGE_MARGIN)
        hy = max(0.0, sy / 2.0 - _half_extent(box, rel, 1) - EDGE_MARGIN)
        du, dv = float(rng.uniform(-hx, hx)), float(rng.uniform(-hy, hy))
        c, s = math.cos(pyaw), math.sin(pyaw)
        thick = _uniform(rng, cfg.surface_thickness)
        bottom = pose.z + box.size[2] / 2.0 + _uniform(rng, cfg.cover_clearance)
        plate = Surface(name, (pose.x - c * du + s * dv, pose.y - s * du - c * dv,
                               bottom + thick / 2.0), (sx, sy, thick), pyaw, _surface_color(rng))
        if _cover_ok(placed, plate, cfg):
            return _with_surface(placed, plate)
    return None


def sample_rows_scene(seed: int, n_boxes: int, cfg: SamplerConfig
                      ) -> tuple[Scene, dict[str, PlacementType]]:
    """One scene of the "rows" layout (module doc) and each box's placement type: the first box
    of the row RANDOM, the rest of it NEAR, boxes under a low plate UNDER."""
    rng = np.random.default_rng(seed)
    tx, ty, tz = cfg.table_size
    table = Surface("table", (0.0, 0.0, -tz / 2.0), (tx, ty, tz), 0.0, (0.75, 0.65, 0.5, 1.0))
    surfaces: list[Surface] = []
    for _ in range(cfg.attempts):
        tray = _sample_tray(rng, "s0", cfg)
        if _surfaces_ok(tray, surfaces):
            surfaces.append(tray)
            break
    else:
        raise SamplingError(f"seed {seed}: no room for a tray")
    for _i in range(int(rng.integers(0, cfg.max_surfaces + 1))):
        for _ in range(cfg.attempts):
            cand = _sample_surface(rng, f"s{len(surfaces)}", cfg)
            if _surfaces_ok(cand, surfaces):
                surfaces.append(cand)
                break
    scene = Scene(table=table, surfaces=tuple(surfaces), source=f"sample_scene(seed={seed})")
    types: dict[str, PlacementType] = {}
    n_row = int(rng.integers(2, min(n_boxes, cfg.row_max) + 1)) if n_boxes >= 2 else 1
    scene, row = _place_row(rng, scene, tray, n_row, 0, cfg)
    types.update({b: PlacementType.NEAR if i else PlacementType.RANDOM
                  for i, b in enumerate(row)})
    if row and rng.random() < cfg.rack_share:
        scene = _add_rack_level(rng, scene, tray, row, f"s{len(scene.surfaces)}", cfg)
    n_under = int(rng.integers(1, 3))
    for i in range(len(row), n_boxes):
        box = _sample_box(rng, f"b{i}", cfg)
        if n_under > 0:
            n_under -= 1
            got = _place_under_low_cover(rng, scene, box, f"s{len(scene.surfaces)}", cfg)
            if got is not None:
                scene, types[box.name] = got, PlacementType.UNDER
                continue
        scene, types[box.name] = _place_paper_way(rng, scene, box, cfg, seed)
    return scene, types


def _place_paper_way(rng: np.random.Generator, scene: Scene, box: Box, cfg: SamplerConfig,
                     seed: int) -> tuple[Scene, PlacementType]:
    """`box` placed by a placement type drawn as in the paper (RANDOM when that fails)."""
    weights = np.asarray(cfg.placement_weights, dtype=float)
    weights = weights / weights.sum()
    kind = PLACEMENT_ORDER[int(rng.choice(len(PLACEMENT_ORDER), p=weights))]
    grown = _with_box(scene, box)
    pose = sample_placement(rng, grown, box, kind, cfg)
    if pose is None and kind is not PlacementType.RANDOM:
        kind = PlacementType.RANDOM
        pose = sample_placement(rng, grown, box, kind, cfg)
    if pose is None:
        raise SamplingError(f"seed {seed}: no free pose for box {box.name}")
    return _with_box(grown, box, pose), kind
