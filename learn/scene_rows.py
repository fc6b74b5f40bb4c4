"""The "rows" scene layout: what pick-and-place problems contain and the paper's random scenes
rarely do. Every scene has a tray (a low, often long and narrow surface) with a tight row of
boxes on it, 0.005-0.03 m apart, so that a neighbour blocks the fingers of some grasps; with
`SamplerConfig.rack_share` a second level over the tray (a two-level rack, its bottom just above
the row's tallest box); and one or two boxes under a low plate whose bottom is
`SamplerConfig.cover_clearance` above the box's top (on the table or on a lower surface), so
that grasps from above fail and side grasps may pass. The other boxes are placed as in the
paper (random, near, under), with the layout's tighter gaps.

Scenes are random in every parameter (positions, sizes, heights, gaps): the distribution is
of the same kinds as benchmark scenes, never the benchmark scenes themselves. Deterministic per
seed, collision-free by the same 2.5-D tests as `learn.scene_sampler`.
"""

from __future__ import annotations

import math

import numpy as np

from geometry.scene import Box, Pose, Scene, Surface
from learn.scene_sampler import (
    ROBOT_KEEPOUT,
    PlacementType,
    SamplerConfig,
    SamplingError,
    _half_extent,
    _pose_valid,
    _sample_box,
    _sample_surface,
    _surface_color,
    _surfaces_ok,
    _uniform,
    _wrap,
    box_solid,
    sample_placement,
    solids_intersect,
    surface_solid,
)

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
    order = (PlacementType.RANDOM, PlacementType.NEAR, PlacementType.UNDER)
    kind = order[int(rng.choice(len(order), p=weights))]
    grown = _with_box(scene, box)
    pose = sample_placement(rng, grown, box, kind, cfg)
    if pose is None and kind is not PlacementType.RANDOM:
        kind = PlacementType.RANDOM
        pose = sample_placement(rng, grown, box, kind, cfg)
    if pose is None:
        raise SamplingError(f"seed {seed}: no free pose for box {box.name}")
    return _with_box(grown, box, pose), kind
