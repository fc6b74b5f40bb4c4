"""The classifier's input: exact depth views, masks and the action one-hot (geometry.encoding).

Expected pixels are worked out by hand from the conventions in the module docstring: at 64 x 64
pixel centres are x_r = 1 - (r + 0.5) / 32 (top rows, left/right columns), y_c = 1 - (c + 0.5)
/ 32 (top/front columns), z_r = 1.1 - (r + 0.5) * 0.01875 (side rows).
"""

from __future__ import annotations

import math
import os
from contextlib import contextmanager
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from geometry.encoding import (
    CHANNEL_NAMES,
    VIEW_NAMES,
    WORKSPACE,
    action_onehot,
    encode,
    object_masks,
    scene_views,
    static_views,
)
from geometry.grasp_types import ACTION_ORDER, GRASP_ORDER, ActionKind, GraspType
from geometry.scene import Box, Pose, Scene, Surface

TABLE = Surface("table", (0.0, 0.0, -0.025), (2.0, 2.0, 0.05))
TOP, FRONT, REAR, LEFT, RIGHT = range(5)
FLOOR = 0.1 / 1.2  # the table top (z = 0) in the top view


def scene_with(boxes: dict[str, tuple[tuple[float, float, float], Pose]],
               surfaces: tuple[Surface, ...] = (), table: Surface = TABLE) -> Scene:
    return Scene(table=table, surfaces=surfaces,
                 boxes=tuple(Box(n, size) for n, (size, _) in boxes.items()),
                 placements={n: pose for n, (_, pose) in boxes.items()})


def block(img: np.ndarray, rows: range, cols: range, value: float, background: np.ndarray
          ) -> None:
    """`img` equals `value` on rows x cols and `background` everywhere else."""
    expected = background.copy()
    expected[rows.start:rows.stop, cols.start:cols.stop] = value
    np.testing.assert_allclose(img, expected, atol=1e-6)


# A 0.1 x 0.1 x 0.2 box standing on the table at (0.5, 0.2): x in [0.45, 0.55], y in [0.15, 0.25],
# z in [0, 0.2]. Its pixels: x -> top rows / left columns 14..17 (x_14 = 0.546875, x_17 =
# 0.453125), right columns 46..49; y -> top/front columns 24..26, rear columns 37..39; z -> side
# rows 48..58 (z_48 = 0.190625, z_58 = 0.003125). The table (z in [-0.05, 0]) fills side rows 59
# and 60.
BOX = ((0.1, 0.1, 0.2), Pose(0.5, 0.2, 0.1))
X_ROWS, Y_COLS, Y_COLS_REAR, X_COLS_RIGHT = range(14, 18), range(24, 27), range(37, 40), \
    range(46, 50)
Z_ROWS = range(48, 59)


def test_box_on_table_lands_on_the_hand_computed_pixels_in_every_view() -> None:
    views = scene_views(scene_with({"b": BOX}))
    empty = scene_views(scene_with({}))
    assert views.shape == (5, 64, 64) and views.dtype == np.float32
    # table alone: a floor of 1/12 from the top, a band of value 1 two rows high from the sides
    np.testing.assert_allclose(empty[TOP], FLOOR, atol=1e-7)
    for v in (FRONT, REAR, LEFT, RIGHT):
        band = np.zeros((64, 64), np.float32)
        band[59:61] = 1.0
        np.testing.assert_array_equal(empty[v], band)
    block(views[TOP], X_ROWS, Y_COLS, (0.2 + 0.1) / 1.2, empty[TOP])
    block(views[FRONT], Z_ROWS, Y_COLS, (1 - 0.45) / 2, empty[FRONT])      # -x face at 0.45
    block(views[REAR], Z_ROWS, Y_COLS_REAR, (0.55 + 1) / 2, empty[REAR])   # +x face at 0.55
    block(views[LEFT], Z_ROWS, X_ROWS, (0.25 + 1) / 2, empty[LEFT])        # +y face at 0.25
    block(views[RIGHT], Z_ROWS, X_COLS_RIGHT, (1 - 0.15) / 2, empty[RIGHT])  # -y face at 0.15


def test_masks_show_only_the_chosen_box_with_depth_values() -> None:
    other = ((0.05, 0.05, 0.1), Pose(-0.3, -0.4, 0.05))
    shelf = Surface("shelf", (0.5, 0.2, 0.4), (0.3, 0.3, 0.02))
    scene = scene_with({"b": BOX, "c": other}, (shelf,))
    masks = object_masks(scene, "b", BOX[1])
    zero = np.zeros((64, 64), np.float32)
    block(masks[TOP], X_ROWS, Y_COLS, 0.25, zero)
    block(masks[FRONT], Z_ROWS, Y_COLS, 0.275, zero)
    block(masks[REAR], Z_ROWS, Y_COLS_REAR, 0.775, zero)
    block(masks[LEFT], Z_ROWS, X_ROWS, 0.625, zero)
    block(masks[RIGHT], Z_ROWS, X_COLS_RIGHT, 0.425, zero)
    # nothing else in the scene matters to the masks
    alone = scene_with({"b": BOX}, table=Surface("table", (0, 0, -0.025), (0.1, 0.1, 0.05)))
    np.testing.assert_array_equal(object_masks(alone, "b", BOX[1]), masks)


def test_encode_is_views_then_masks_for_pick_and_place() -> None:
    scene = scene_with({"b": BOX})
    enc = encode(scene, "b", BOX[1])
    assert enc.shape == (10, 64, 64) and enc.dtype == np.float32
    np.testing.assert_array_equal(enc[:5], scene_views(scene))
    np.testing.assert_array_equal(enc[5:], object_masks(scene, "b", BOX[1]))
    # a place: the held box is not in the placements, the target pose shows only in the masks
    held = scene.with_placements({})
    target = Pose(0.0, -0.5, 0.1)
    enc = encode(held, "b", target)
    np.testing.assert_array_equal(enc[:5], scene_views(scene_with({})))
    assert enc[5:].max() > 0
    assert len(CHANNEL_NAMES) == 10 and CHANNEL_NAMES[:5] == VIEW_NAMES
    assert VIEW_NAMES == ("top", "front", "rear", "left", "right")


def test_yawed_box_footprint_is_a_diamond() -> None:
    # 0.2 x 0.2 box at (0.3, -0.3) turned by 45 degrees: footprint |dx| + |dy| <= 0.1 * sqrt 2
    r = 0.1 * math.sqrt(2)
    pose = Pose(0.3, -0.3, 0.1, math.pi / 4)
    masks = object_masks(scene_with({"b": ((0.2, 0.2, 0.2), pose)}), "b", pose)
    xs = 1 - (np.arange(64) + 0.5) / 32  # top rows, left columns
    ys = 1 - (np.arange(64) + 0.5) / 32  # top and front columns
    zs = 1.1 - (np.arange(64) + 0.5) * 0.01875
    l1 = np.abs(xs[:, None] - 0.3) + np.abs(ys[None, :] + 0.3)
    np.testing.assert_allclose(masks[TOP], np.where(l1 <= r, 0.25, 0.0), atol=1e-6)
    rows = (zs >= 0) & (zs <= 0.2)
    # front: the ray at y meets the diamond first at x = 0.3 - (r - |y + 0.3|)
    gap = r - np.abs(ys + 0.3)
    front_cols = np.where(gap >= 0, (1 - (0.3 - gap)) / 2, 0.0)
    np.testing.assert_allclose(masks[FRONT], rows[:, None] * front_cols[None, :], atol=1e-6)
    # left: the ray at x (columns x = +1 -> -1) meets it first at y = -0.3 + (r - |x - 0.3|)
    gap = r - np.abs(xs - 0.3)
    left_cols = np.where(gap >= 0, (-0.3 + gap + 1) / 2, 0.0)
    np.testing.assert_allclose(masks[LEFT], rows[:, None] * left_cols[None, :], atol=1e-6)
    # the rear and right views see the far points of the same diamond, mirrored in columns
    rear_cols = np.where(r - np.abs(ys + 0.3) >= 0, (0.3 + r - np.abs(ys + 0.3) + 1) / 2, 0.0)
    np.testing.assert_allclose(masks[REAR], rows[:, None] * rear_cols[None, ::-1], atol=1e-6)


def test_yaw_turns_counterclockwise_seen_from_above() -> None:
    # a 0.4 x 0.04 bar at (0.3, 0) turned by +30 degrees points forward-left and back-right
    pose = Pose(0.3, 0.0, 0.1, math.pi / 6)
    top = object_masks(scene_with({"b": ((0.4, 0.04, 0.2), pose)}), "b", pose)[TOP]

    def pixel(x: float, y: float) -> float:  # top view: row from x, column from y
        return top[int((1 - x) * 32), int((1 - y) * 32)]

    ahead = (0.3 + 0.15 * math.cos(math.pi / 6), 0.15 * math.sin(math.pi / 6))
    assert pixel(*ahead) > 0 and pixel(0.6 - ahead[0], -ahead[1]) > 0
    assert pixel(ahead[0], -ahead[1]) == 0 and pixel(0.6 - ahead[0], ahead[1]) == 0


def test_box_under_a_shelf_is_hidden_from_the_top_but_seen_from_the_front() -> None:
    shelf = Surface("shelf", (0.5, 0.2, 0.4), (0.4, 0.4, 0.02))  # 0.19 m above the box top
    with_box = scene_views(scene_with({"b": BOX}, (shelf,)))
    without = scene_views(scene_with({}, (shelf,)))
    np.testing.assert_array_equal(with_box[TOP], without[TOP])
    assert np.allclose(with_box[TOP][X_ROWS.start, Y_COLS.start], (0.41 + 0.1) / 1.2)
    for v, cols in ((FRONT, Y_COLS), (REAR, Y_COLS_REAR), (LEFT, X_ROWS), (RIGHT, X_COLS_RIGHT)):
        diff = with_box[v] != without[v]
        assert diff.any()
        rows, cs = np.nonzero(diff)
        assert set(rows) == set(Z_ROWS) and set(cs) == set(cols)
    # the mask shows the box from the top regardless
    assert object_masks(scene_with({"b": BOX}, (shelf,)), "b", BOX[1])[TOP].max() == \
        pytest.approx(0.25)


def test_near_box_hides_far_box_and_clipping_at_the_workspace_faces() -> None:
    near = ((0.1, 0.1, 0.2), Pose(0.2, 0.2, 0.1))   # in front of BOX along x, same y and z
    views = scene_views(scene_with({"b": BOX, "n": near}))
    assert views[FRONT][Z_ROWS.start, Y_COLS.start] == pytest.approx((1 - 0.15) / 2)
    assert views[REAR][Z_ROWS.start, Y_COLS_REAR.start] == pytest.approx((0.55 + 1) / 2)
    # a solid that sticks out of the workspace is clipped: value 1 at the near face, and a tall
    # box reaching above z = 1.1 reads 1 from the top
    tall = ((0.1, 0.1, 1.4), Pose(-0.98, 0.0, 0.7))
    views = scene_views(scene_with({"t": tall}))
    assert views[TOP].max() == pytest.approx(1.0)
    assert views[FRONT].max() == pytest.approx(1.0)
    assert views[REAR][:50, 32].max() == pytest.approx((-0.93 + 1) / 2)
    # entirely outside: invisible
    gone = ((0.1, 0.1, 0.1), Pose(1.5, 0.0, 0.05))
    np.testing.assert_array_equal(scene_views(scene_with({"g": gone})), scene_views(scene_with({})))


@pytest.mark.parametrize("size", [1, 7, 32, 100])
def test_any_image_size(size: int) -> None:
    scene = scene_with({"b": BOX})
    enc = encode(scene, "b", BOX[1], size=size)
    assert enc.shape == (10, size, size) and enc.dtype == np.float32
    assert enc.min() >= 0.0 and enc.max() <= 1.0
    if size == 32:  # pixels twice as big: x rows 7..8 (x_7 = 0.53125, x_8 = 0.46875)
        top = enc[TOP]
        assert np.allclose(top[7:9, 12:14], 0.25) and np.isclose(top[6, 12], FLOOR)


def test_bad_size_and_unknown_box() -> None:
    scene = scene_with({"b": BOX})
    with pytest.raises(ValueError):
        scene_views(scene, size=0)
    with pytest.raises(KeyError):
        object_masks(scene, "nope", BOX[1])


def test_action_onehot_follows_action_index() -> None:
    seen = set()
    for k, kind in enumerate(ACTION_ORDER):
        for g, grasp in enumerate(GRASP_ORDER):
            v = action_onehot(kind, grasp)
            assert v.shape == (12,) and v.dtype == np.float32 and v.sum() == 1.0
            assert v[k * 6 + g] == 1.0
            seen.add(int(np.argmax(v)))
    assert seen == set(range(12))
    np.testing.assert_array_equal(action_onehot("place", "front"),
                                  action_onehot(ActionKind.PLACE, GraspType.FRONT))


# ----------------------------------------------------------------------------- properties

coord = st.floats(-0.8, 0.8, allow_nan=False)
length = st.floats(0.02, 0.4, allow_nan=False)
yaw = st.floats(-math.pi, math.pi, allow_nan=False)


@st.composite
def random_scene(draw: st.DrawFn) -> Scene:
    n = draw(st.integers(0, 6))
    boxes = {}
    for i in range(n):
        size = (draw(length), draw(length), draw(length))
        boxes[f"b{i}"] = (size, Pose(draw(st.floats(-1.3, 1.3)), draw(st.floats(-1.3, 1.3)),
                                     draw(st.floats(-0.3, 1.4)), draw(yaw)))
    surfaces = tuple(Surface(f"s{i}", (draw(coord), draw(coord), draw(st.floats(0.0, 1.2))),
                             (draw(length), draw(length), 0.02), draw(yaw))
                     for i in range(draw(st.integers(0, 3))))
    return scene_with(boxes, surfaces)


@settings(max_examples=40, deadline=None)
@given(random_scene(), st.integers(1, 48))
def test_values_stay_in_unit_range(scene: Scene, size: int) -> None:
    views = scene_views(scene, size)
    assert views.shape == (5, size, size) and views.dtype == np.float32
    assert np.all(np.isfinite(views)) and views.min() >= 0.0 and views.max() <= 1.0


def _clear_of_pixel_centres(lo: float, hi: float, axis_lo: float, axis_hi: float, n: int) -> bool:
    step = (axis_hi - axis_lo) / n
    return all(abs(((e - axis_lo) / step - 0.5) - round((e - axis_lo) / step - 0.5)) > 1e-6
               for e in (lo, hi))


@settings(max_examples=40, deadline=None)
@given(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6), st.floats(0.1, 0.6), length, length, length)
def test_moving_a_box_by_one_pixel_moves_its_mask_by_one_pixel(x, y, z, sx, sy, sz) -> None:
    n = 64
    assume(_clear_of_pixel_centres(x - sx / 2, x + sx / 2, *WORKSPACE.x, n))
    assume(_clear_of_pixel_centres(y - sy / 2, y + sy / 2, *WORKSPACE.y, n))
    assume(_clear_of_pixel_centres(z - sz / 2, z + sz / 2, *WORKSPACE.z, n))
    scene = scene_with({"b": ((sx, sy, sz), Pose(x, y, z))})
    dx, dz = 2.0 / n, 1.2 / n
    m = object_masks(scene, "b", Pose(x, y, z), n)
    fwd = object_masks(scene, "b", Pose(x + dx, y, z), n)
    up = object_masks(scene, "b", Pose(x, y, z + dz), n)
    # forward by one pixel: one row up in the top view, one column left in the left view, one
    # column right in the right view; the front view keeps its pixels and reads 1/n farther
    np.testing.assert_array_equal(fwd[TOP][:-1], m[TOP][1:])
    np.testing.assert_array_equal(fwd[LEFT][:, :-1], m[LEFT][:, 1:])
    np.testing.assert_array_equal(fwd[RIGHT][:, 1:], m[RIGHT][:, :-1])
    np.testing.assert_allclose(fwd[FRONT], np.where(m[FRONT] > 0, m[FRONT] - 1 / n, 0), atol=1e-5)
    np.testing.assert_allclose(fwd[REAR], np.where(m[REAR] > 0, m[REAR] + 1 / n, 0), atol=1e-5)
    # up by one pixel: every side view moves one row up, the top view reads 1/n nearer
    for v in (FRONT, REAR, LEFT, RIGHT):
        np.testing.assert_array_equal(up[v][:-1], m[v][1:])
    np.testing.assert_allclose(up[TOP], np.where(m[TOP] > 0, m[TOP] + 1 / n, 0), atol=1e-5)


@settings(max_examples=25, deadline=None)
@given(random_scene(), st.floats(-0.7, 0.7), st.floats(-0.7, 0.7), yaw)
def test_masks_do_not_depend_on_the_rest_of_the_scene(scene: Scene, x, y, a) -> None:
    target = Box("target", (0.06, 0.05, 0.1))
    pose = Pose(x, y, 0.05, a)
    full = Scene(scene.table, scene.surfaces, (*scene.boxes, target), (), scene.placements)
    bare = Scene(TABLE, (), (target,), (), {})
    np.testing.assert_array_equal(object_masks(full, "target", pose),
                                  object_masks(bare, "target", pose))


@given(random_scene(), st.integers(1, 48))
def test_the_views_are_the_static_views_and_the_masks_of_the_boxes(scene: Scene, size) -> None:
    """Every view is a pixel-wise max over the solids, so the scene's views are the max of its
    table-and-surfaces views and its boxes' masks, value for value (the planner composes them
    so, from kept parts)."""
    composed = static_views(scene, size)
    for name, pose in scene.placements.items():
        composed = np.maximum(composed, object_masks(scene, name, pose, size))
    np.testing.assert_array_equal(composed, scene_views(scene, size))


# ----------------------------------------------------------------------------- PyBullet oracle


@contextmanager
def _quiet_stdout():
    fd = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(fd, 1)
        os.close(fd)


def _grown(scene: Scene, d: float) -> Scene:
    """Every solid of `scene` larger by `d` on each side."""
    def grow(size):
        return tuple(v + 2 * d for v in size)
    return Scene(replace(scene.table, size=grow(scene.table.size)),
                 tuple(replace(s, size=grow(s.size)) for s in scene.surfaces),
                 tuple(replace(b, size=grow(b.size)) for b in scene.boxes), (),
                 dict(scene.placements))


def _pybullet_views(scene: Scene, n: int) -> np.ndarray:
    """The five views by casting one PyBullet ray per pixel at collision boxes of the scene.

    Rays start `pad` outside the workspace's near face (solids must stay inside the workspace)
    and end at its far face; value = 1 - (distance from the near face) / (workspace depth).
    """
    with _quiet_stdout():
        import pybullet as p
        cid = p.connect(p.DIRECT)
    try:
        solids = [(s.center, s.size, s.yaw) for s in scene.all_surfaces()]
        solids += [(q.position, scene.box(b).size, q.yaw) for b, q in scene.placements.items()]
        for center, size, a in solids:
            shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=[v / 2 for v in size],
                                           physicsClientId=cid)
            p.createMultiBody(0, shape, basePosition=center,
                              baseOrientation=p.getQuaternionFromEuler([0, 0, a]),
                              physicsClientId=cid)
        pad = 0.05
        c = (np.arange(n) + 0.5) / n
        xs, ys, zs = 1 - 2 * c, 1 - 2 * c, 1.1 - 1.2 * c   # high -> low
        (x0, x1), (y0, y1), (z0, z1) = WORKSPACE.x, WORKSPACE.y, WORKSPACE.z
        # per view: ray start and end for pixel (r, k), and the workspace depth along the ray
        grids = {
            TOP: lambda r, k: ((xs[r], ys[k], z1 + pad), (xs[r], ys[k], z0), z1 - z0),
            FRONT: lambda r, k: ((x0 - pad, ys[k], zs[r]), (x1, ys[k], zs[r]), x1 - x0),
            REAR: lambda r, k: ((x1 + pad, ys[::-1][k], zs[r]), (x0, ys[::-1][k], zs[r]),
                                x1 - x0),
            LEFT: lambda r, k: ((xs[k], y1 + pad, zs[r]), (xs[k], y0, zs[r]), y1 - y0),
            RIGHT: lambda r, k: ((xs[::-1][k], y0 - pad, zs[r]), (xs[::-1][k], y1, zs[r]),
                                 y1 - y0),
        }
        out = np.zeros((5, n, n))
        for view, ray in grids.items():
            rays = [ray(r, k) for r in range(n) for k in range(n)]
            flat = out[view].reshape(-1)
            for i in range(0, n * n, 4096):
                chunk = rays[i:i + 4096]
                hits = p.rayTestBatch([a for a, _, _ in chunk], [b for _, b, _ in chunk],
                                      physicsClientId=cid)
                for j, (h, (_, _, span)) in enumerate(zip(hits, chunk, strict=False)):
                    if h[0] >= 0:
                        flat[i + j] = 1 - (h[2] * (span + pad) - pad) / span
        return out
    finally:
        p.disconnect(cid)


def _assert_matches_pybullet(scene: Scene, n: int, min_hits: int, max_off: float) -> None:
    """Our views equal PyBullet's up to 1e-4, except on pixels whose ray passes within 1 mm of a
    solid's edge, where a hit or a miss is decided by rounding (PyBullet's ray test also has a
    small collision margin: it reports grazing hits just outside a box, on rounded edges).
    Such a pixel is one that growing the solids by 1 mm or shrinking them by 1 mm makes see
    something else (a change larger than the 2 mm face shift explains), or where PyBullet
    agrees with the grown or shrunk scene; at most `max_off` of the pixels may be such."""
    ours = scene_views(scene, n)
    theirs = _pybullet_views(_as_drawn(scene), n)
    grown = scene_views(_grown(scene, 0.001), n)
    shrunk = scene_views(_grown(scene, -0.001), n)
    for view in range(5):
        name = VIEW_NAMES[view]
        assert (theirs[view] > 0).sum() >= min_hits, name
        off = np.abs(ours[view] - theirs[view]) > 1e-4
        assert off.sum() <= max_off * n * n, name
        edge = np.abs(grown[view] - shrunk[view]) > 2.5e-3
        explained = edge | (np.abs(grown[view] - theirs[view]) < 2e-3) | \
            (np.abs(shrunk[view] - theirs[view]) < 2e-3)
        assert explained[off].all(), (name, np.argwhere(off & ~explained))


def _as_drawn(scene: Scene) -> Scene:
    """The scene with its table as the views draw it: over the workspace's x-y extent."""
    t = scene.table
    return replace(scene, table=Surface(t.name, (0.0, 0.0, t.top - t.size[2] / 2),
                                        (2.0, 2.0, t.size[2]), 0.0, t.color))


def test_a_smaller_table_is_drawn_to_the_workspace_edge() -> None:
    """Every training scene's table covers the workspace, so the views draw any table so: a
    1.6 m table off centre, turned, gives the views of the 2 m one at the same height."""
    boxes = {"b": BOX, "c": ((0.05, 0.05, 0.1), Pose(-0.3, 0.4, 0.05, 0.2))}
    small = scene_with(boxes, table=Surface("table", (0.3, 0.1, -0.03), (1.6, 1.2, 0.06), 0.3))
    full = scene_with(boxes, table=Surface("table", (0.0, 0.0, -0.03), (2.0, 2.0, 0.06)))
    np.testing.assert_array_equal(scene_views(small), scene_views(full))
    # the top view's floor is the table top everywhere the boxes do not stand
    top = scene_views(small)[TOP]
    assert np.isclose(np.median(top), FLOOR) and (top >= FLOOR - 1e-6).all()


def test_views_match_pybullet_ray_casts() -> None:
    table = Surface("table", (0.05, -0.02, -0.025), (1.7, 1.6, 0.05), 0.1)
    shelves = (Surface("shelf", (0.55, 0.1, 0.33), (0.32, 0.5, 0.02), 0.4),
               Surface("tray", (-0.2, 0.6, 0.17), (0.25, 0.3, 0.03), -0.7))
    boxes = {
        "a": ((0.05, 0.07, 0.12), Pose(0.5, 0.13, 0.06, 0.3)),
        "b": ((0.09, 0.04, 0.2), Pose(0.3, -0.42, 0.1, 1.1)),
        "c": ((0.06, 0.06, 0.08), Pose(-0.21, 0.58, 0.225, 2.0)),
        "d": ((0.1, 0.05, 0.07), Pose(0.57, 0.02, 0.375, -0.6)),
        "e": ((0.04, 0.04, 0.3), Pose(-0.5, -0.3, 0.15, 0.77)),
    }
    _assert_matches_pybullet(scene_with(boxes, shelves, table), 48, min_hits=50,
                             max_off=0.01)


@settings(max_examples=8, deadline=None)
@given(st.lists(st.tuples(st.floats(-0.75, 0.75), st.floats(-0.75, 0.75), st.floats(0.05, 0.9),
                          length, length, length, yaw), min_size=1, max_size=6))
def test_random_scenes_match_pybullet_ray_casts(solids) -> None:
    table = Surface("table", (0.0, 0.0, -0.025), (1.8, 1.8, 0.05))
    boxes = {f"b{i}": ((sx, sy, sz), Pose(x, y, z, a)) for i, (x, y, z, sx, sy, sz, a)
             in enumerate(solids)}
    _assert_matches_pybullet(scene_with(boxes, (), table), 24, min_hits=1, max_off=0.05)


# ------------------------------------------------------------------ the local zoom

def test_local_zoom_adds_ten_channels_centred_on_the_box() -> None:
    from geometry.encoding import channel_names, local_workspace

    scene = scene_with({"a": BOX, "b": ((0.06, 0.06, 0.1), Pose(0.5, 0.36, 0.05))})
    plain = encode(scene, "a", BOX[1])
    zoomed = encode(scene, "a", BOX[1], local=0.32)
    assert zoomed.shape == (20, 64, 64) and len(channel_names(0.32)) == 20
    assert channel_names(0.0) == CHANNEL_NAMES
    np.testing.assert_array_equal(zoomed[:10], plain)
    # cube x, y in 0.5 / 0.2 +- 0.32, z in 0.1 +- 0.32: 1 cm a pixel; pixel centres at
    # x_r = 0.82 - (r + 0.5) * 0.01, so the box (x, y in centre +- 0.05) covers rows/cols 27..36
    ws = local_workspace(BOX[1], 0.32)
    assert ws.x == pytest.approx((0.18, 0.82)) and ws.z == pytest.approx((-0.22, 0.42))
    top_mask = zoomed[10 + N_LOCAL_MASK_TOP]
    value = (0.2 + 0.22) / 0.64   # the box top (z = 0.2) in the cube's depth scale
    block(top_mask, range(27, 37), range(27, 37), value, np.zeros((64, 64)))
    # the other box (y in 0.33..0.39) is in the zoom's top view, left of box a (y is
    # column-descending): columns c with 0.52 - (c + 0.5) * 0.01 in [0.33, 0.39] -> 13..18,
    # rows (x in 0.47..0.53) 29..34
    top = zoomed[10]
    b_value = (0.1 + 0.22) / 0.64
    assert np.allclose(top[29:35, 13:19], b_value) and np.allclose(top[27:37, 27:37], value)
    # the table top (z = 0) is the floor of the zoom's top view elsewhere
    assert np.isclose(top[0, 0], 0.22 / 0.64)


N_LOCAL_MASK_TOP = 5  # "local mask top" is channel 10 + 5


def test_local_zoom_leaves_out_what_is_outside_the_cube() -> None:
    far = ((0.1, 0.1, 0.1), Pose(-0.6, -0.5, 0.05))
    scene = scene_with({"a": BOX, "far": far})
    alone = scene_with({"a": BOX})
    np.testing.assert_array_equal(encode(scene, "a", BOX[1], local=0.32)[10:],
                                  encode(alone, "a", BOX[1], local=0.32)[10:])
    with pytest.raises(ValueError):
        encode(scene, "a", BOX[1], local=-0.1)
