"""The classifier's input: five exact depth views of the scene, five of one box, the action one-hot.

This is THE one module that turns a scene into AFP-Net's input. The dataset generator (learn) and
the planner (afp_pddl) both call `encode`, so training and planning can never disagree about an
image. Everything is computed analytically from the scene model (no camera, no ray casting): every
solid in a scene (the table, the support surfaces, the boxes) is an upright cuboid with a yaw, so
each view is a max over per-solid closed-form images, vectorised with numpy.

Workspace box (fixed; `WORKSPACE`)
    x in [-1, 1] m, y in [-1, 1] m, z in [-0.1, 1.1] m, robot base at the origin on the table top.
    Why: the Panda reaches about 0.855 m from its shoulder (0.333 m above the base) to the flange
    and about 0.1 m more to the fingertips, so a box it can touch has its centre within about
    0.95 m of the base axis horizontally and below about 1.1 m; x and y are symmetric because
    boxes and shelves may stand anywhere around the robot. z starts 0.1 m *below* the table top so
    that the table (top at z = 0) has a visible, non-zero value in the top view (1/12) and is not
    confused with "nothing" (beyond the table's edge). At 64 x 64 a pixel is 3.125 cm in x and y
    and 1.875 cm in z. Solids that stick out of the box are clipped to it.

Views, channel order top, front, rear, left, right (`VIEW_NAMES`); each is `size` x `size`,
row 0 at the top of the picture, column 0 at its left, as a person standing at that side of the
workspace and looking in would see it (pictures are not mirrored). "Front", "rear", "left" and
"right" are seen from the robot and name the side of the objects that a view shows, the same way
as the grasp types in `geometry.grasp_types` (a `front` grasp approaches a box's -x face, and the
front view shows the -x faces):

    =======  ===============================  =============================  ==================
    view     camera at, looking along         row 0 -> last row              column 0 -> last
    =======  ===============================  =============================  ==================
    top      z = 1.1, looking along -z        x = +1 -> x = -1 (forward up)  y = +1 -> y = -1
    front    x = -1, looking along +x         z = 1.1 -> z = -0.1            y = +1 -> y = -1
    rear     x = +1, looking along -x         z = 1.1 -> z = -0.1            y = -1 -> y = +1
    left     y = +1, looking along -y         z = 1.1 -> z = -0.1            x = +1 -> x = -1
    right    y = -1, looking along +y         z = 1.1 -> z = -0.1            x = -1 -> x = +1
    =======  ===============================  =============================  ==================

Pixel (r, c) samples the one ray through its centre: with n = size, the centre of row r in the
top view is x = 1 - (r + 0.5) * 2 / n, and so on for every axis of the table above. A solid is
hit by a ray when the ray's line meets the closed cuboid. The value is the depth of the first
hit, normalised to 1 at the near face of the workspace box (where the camera is) and decreasing
linearly to 0 at its far face; 0 where the ray hits nothing ("nothing" = 0 everywhere). Examples:
a box top at height h gives (h + 0.1) / 1.2 in the top view; a box whose -x face is at x = a gives
(1 - a) / 2 in the front view. The table is included like any other surface: in the top view it
is a constant floor of 1/12 over its footprint, in the side views a band two pixel rows high (at
64 x 64) with value 1 where it reaches the near face. Surfaces float (shelves, trays), so a box
under a shelf is hidden in the top view but shown from the sides. Because a pixel samples the
ray through its centre, a slab thinner than a pixel (1.875 cm in z at 64 x 64) can fall between
two rows and not show in the side views; `afp-pddl scene check` warns about such surfaces.

The table: drawn over the workspace's whole x-y extent (2 m x 2 m around the robot), at its own
top height and thickness, whatever its real size. Every training scene's table covers the
workspace exactly, so a smaller table (a 1.6 m one, a bench beside the robot) would show an
edge that the network never saw, and its predictions degrade there: a feasible top grasp of a
box alone on a 1.6 m table got p = 0.06, against 0.98 with the table drawn to the edge. The
table's edge tells nothing about what the arm can do, since boxes stand on surfaces and the
scene file's poses say where those are.

Masks (`object_masks`) are the same five views of one box alone at a given pose, with the same
depth values (not just 0/1), so the box's size, height and position are all visible in every mask
even where the scene hides it. `encode` = views + masks, 10 channels (`CHANNEL_NAMES`). For a pick
the caller passes the box's current pose (the box is in `scene.placements`, so it also appears in
the views); for a place the held box is absent from `scene.placements` and `pose` is the target.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from geometry.grasp_types import N_ACTIONS, ActionKind, GraspType, action_index
from geometry.scene import Pose, Scene, Surface


@dataclass(frozen=True)
class Workspace:
    """The axis-aligned box that the views picture (metres, world frame)."""

    x: tuple[float, float] = (-1.0, 1.0)
    y: tuple[float, float] = (-1.0, 1.0)
    z: tuple[float, float] = (-0.1, 1.1)


WORKSPACE = Workspace()
DEFAULT_SIZE = 64
VIEW_NAMES: tuple[str, ...] = ("top", "front", "rear", "left", "right")
CHANNEL_NAMES: tuple[str, ...] = VIEW_NAMES + tuple(f"mask {v}" for v in VIEW_NAMES)
N_VIEWS = len(VIEW_NAMES)
N_CHANNELS = len(CHANNEL_NAMES)

_PARALLEL = 1e-12  # |direction component| below which a ray counts as parallel to a cuboid face


@dataclass(frozen=True)
class _Cuboids:
    """K upright cuboids as arrays of shape (K, 1): centre x, y; z extent; half sizes; yaw."""

    cx: np.ndarray
    cy: np.ndarray
    z0: np.ndarray
    z1: np.ndarray
    hx: np.ndarray
    hy: np.ndarray
    cos: np.ndarray
    sin: np.ndarray

    @staticmethod
    def of(solids: list[tuple[float, float, float, float, float, float, float]]) -> _Cuboids:
        """From rows (cx, cy, cz, sx, sy, sz, yaw): centres and full sizes."""
        a = np.asarray(solids, dtype=np.float64).reshape(-1, 7)

        def col(i: int) -> np.ndarray:
            return a[:, i:i + 1]

        return _Cuboids(
            cx=col(0), cy=col(1), z0=col(2) - col(5) / 2, z1=col(2) + col(5) / 2,
            hx=col(3) / 2, hy=col(4) / 2, cos=np.cos(col(6)), sin=np.sin(col(6)),
        )


@lru_cache(maxsize=16)
def _axes(size: int, ws: Workspace = WORKSPACE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixel-centre coordinates along x, y, z, each from the high end to the low end."""
    def centres(lo: float, hi: float) -> np.ndarray:
        c = hi - (np.arange(size, dtype=np.float64) + 0.5) * (hi - lo) / size
        c.setflags(write=False)
        return c
    return centres(*ws.x), centres(*ws.y), centres(*ws.z)


def _slab(slope: np.ndarray, inter: np.ndarray, half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The interval of t where |slope * t + inter| <= half (empty when lo > hi)."""
    parallel = np.abs(slope) < _PARALLEL
    safe = np.where(parallel, 1.0, slope)
    t1 = (-half - inter) / safe
    t2 = (half - inter) / safe
    inside = np.abs(inter) <= half
    lo = np.where(parallel, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(parallel, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return lo, hi


def _line_intervals(cub: _Cuboids, along_x: bool, across: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Where horizontal lines meet each cuboid's footprint: (K, n) arrays t_lo, t_hi.

    The lines run along world x at y = `across` (along_x) or along world y at x = `across`; t is
    the world coordinate along the line. A footprint is a rotated rectangle, convex, so the
    intersection is one interval: the intersection of the two slabs |u| <= hx and |v| <= hy of the
    cuboid's own frame (u = c dx + s dy, v = -s dx + c dy).
    """
    c, s = cub.cos, cub.sin
    if along_x:  # point (t, y): dx = t - cx, dy = y - cy
        dy = across[None, :] - cub.cy
        lo_u, hi_u = _slab(c, s * dy - c * cub.cx, cub.hx)
        lo_v, hi_v = _slab(-s, c * dy + s * cub.cx, cub.hy)
    else:  # point (x, t): dx = x - cx, dy = t - cy
        dx = across[None, :] - cub.cx
        lo_u, hi_u = _slab(s, c * dx - s * cub.cy, cub.hx)
        lo_v, hi_v = _slab(c, -s * dx - c * cub.cy, cub.hy)
    return np.maximum(lo_u, lo_v), np.minimum(hi_u, hi_v)


def _row_ranges(desc: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per solid, the index range [r0, r1) of the entries of the descending `desc` in [lo, hi]."""
    asc = desc[::-1]
    n = len(desc)
    return (n - np.searchsorted(asc, hi.ravel(), "right"),
            n - np.searchsorted(asc, lo.ravel(), "left"))


def _side_pair(cub: _Cuboids, rows_z: np.ndarray, along_x: bool, across: np.ndarray,
               rng: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """The two opposite side views along one horizontal axis, columns in `across` order.

    Returns (view from the low end looking toward +axis, view from the high end looking toward
    -axis), both (n_rows, n_cols); the caller flips columns where its convention says so.
    A solid covers the rows whose z lies in its extent (a contiguous range), and on each of those
    rows the same per-column value, so the image is a running max over row bands.
    """
    lo, hi = rng
    t_lo, t_hi = _line_intervals(cub, along_x, across)
    seen = (t_lo <= t_hi) & (t_hi >= lo) & (t_lo <= hi)
    span = hi - lo
    from_low = np.where(seen, (hi - np.maximum(t_lo, lo)) / span, 0.0)    # entry from the low end
    from_high = np.where(seen, (np.minimum(t_hi, hi) - lo) / span, 0.0)   # entry from the high end
    r0, r1 = _row_ranges(rows_z, cub.z0, cub.z1)
    img_low = np.zeros((len(rows_z), len(across)))
    img_high = np.zeros((len(rows_z), len(across)))
    for k in np.flatnonzero((r0 < r1) & seen.any(axis=1)):
        band = slice(r0[k], r1[k])
        np.maximum(img_low[band], from_low[k], out=img_low[band])
        np.maximum(img_high[band], from_high[k], out=img_high[band])
    return img_low, img_high


def _top(cub: _Cuboids, xs: np.ndarray, ys: np.ndarray, zrange: tuple[float, float]
         ) -> np.ndarray:
    """Top view: per pixel, the highest (clipped) top over the footprints holding its centre.

    Each image row is a line along y at one x, which meets a footprint in one interval, so a
    pixel is inside a footprint iff its y lies in that row's interval. Each solid is drawn into
    the block of rows and columns its footprint spans.
    """
    zlo, zhi = zrange
    t_lo, t_hi = _line_intervals(cub, False, xs)            # (K, rows): y interval per row
    hit = t_lo <= t_hi
    seen = ((cub.z1 >= zlo) & (cub.z0 <= zhi)).ravel()
    value = (np.minimum(cub.z1, zhi) - zlo).ravel() / (zhi - zlo)
    img = np.zeros((len(xs), len(ys)))
    for k in np.flatnonzero(seen & hit.any(axis=1)):
        rows = np.flatnonzero(hit[k])                       # contiguous: the footprint is convex
        a, b = rows[0], rows[-1] + 1
        lo_k, hi_k = t_lo[k, a:b, None], t_hi[k, a:b, None]
        lo_c, hi_c = _row_ranges(ys, lo_k.min(), hi_k.max())
        c0, c1 = int(lo_c[0]), int(hi_c[0])
        if c0 >= c1:
            continue
        y = ys[None, c0:c1]
        block = img[a:b, c0:c1]
        np.maximum(block, np.where((y >= lo_k) & (y <= hi_k), value[k], 0.0), out=block)
    return img


def _views(cub: _Cuboids, size: int, ws: Workspace = WORKSPACE) -> np.ndarray:
    if size < 1:
        raise ValueError(f"image size must be a positive integer, got {size}")
    xs, ys, zs = _axes(size, ws)  # each from the high end to the low end
    out = np.empty((N_VIEWS, size, size), dtype=np.float32)
    out[0] = _top(cub, xs, ys, ws.z)
    # along x, columns y = +1 -> -1: the front view's order; the rear view's is reversed
    front, rear = _side_pair(cub, zs, True, ys, ws.x)
    out[1] = front
    out[2] = rear[:, ::-1]
    # along y, columns x = +1 -> -1: the left view's order; the right view's is reversed.
    # The left camera is at y = +1 (the high end), the right camera at y = -1 (the low end).
    right, left = _side_pair(cub, zs, False, xs, ws.y)
    out[3] = left
    out[4] = right[:, ::-1]
    return out


def _table_row(table: Surface) -> tuple[float, float, float, float, float, float, float]:
    """The table as the views draw it: over the fixed workspace's whole x-y extent, at its own
    top and thickness (see the module docstring, "The table")."""
    (x0, x1), (y0, y1) = WORKSPACE.x, WORKSPACE.y
    tz = table.size[2]
    return ((x0 + x1) / 2.0, (y0 + y1) / 2.0, table.top - tz / 2.0, x1 - x0, y1 - y0, tz, 0.0)


def _static_rows(scene: Scene) -> list[tuple[float, float, float, float, float, float, float]]:
    return [_table_row(scene.table)] + [(*s.center, *s.size, s.yaw) for s in scene.surfaces]


def _solid_rows(scene: Scene) -> list[tuple[float, float, float, float, float, float, float]]:
    rows = _static_rows(scene)
    for name, pose in scene.placements.items():
        rows.append((*pose.position, *scene.box(name).size, pose.yaw))
    return rows


def local_workspace(pose: Pose, half: float) -> Workspace:
    """The cube of half-extent `half` (m) centred on the box centre at `pose`, axis-aligned with
    the world (the box's yaw is not followed), so a local view keeps the orientation of the
    global view of the same name and only zooms in: at 64 px and half = 0.32 a pixel is 1 cm."""
    x, y, z = pose.position
    return Workspace((x - half, x + half), (y - half, y + half), (z - half, z + half))


def scene_views(scene: Scene, size: int = DEFAULT_SIZE, ws: Workspace = WORKSPACE) -> np.ndarray:
    """float32 (5, size, size): depth of the table, the surfaces and every placed box.

    Channel order top, front, rear, left, right; orientation and values as in the module
    docstring, of the box `ws` (the fixed workspace by default). Boxes absent from
    `scene.placements` (a held box) are not drawn.
    """
    return _views(_Cuboids.of(_solid_rows(scene)), size, ws)


def static_views(scene: Scene, size: int = DEFAULT_SIZE, ws: Workspace = WORKSPACE) -> np.ndarray:
    """float32 (5, size, size): `scene_views` of the table and the surfaces, without the boxes.

    Every view is a pixel-wise max over the solids' own images, so `scene_views(scene)` is the
    pixel-wise max of this and `object_masks` of every placed box, value for value. A caller
    that meets many box configurations of one scene (a planner) keeps this and the masks, and
    composes a configuration's views from them instead of drawing every solid again.
    """
    return _views(_Cuboids.of(_static_rows(scene)), size, ws)


def object_masks(scene: Scene, box_name: str, pose: Pose, size: int = DEFAULT_SIZE,
                 ws: Workspace = WORKSPACE) -> np.ndarray:
    """float32 (5, size, size): the five views of the box `box_name` alone at `pose`.

    Same depth values as `scene_views` would give an otherwise empty workspace, so the mask shows
    the box's footprint, height and distance in every view whatever hides it in the scene.
    Raises KeyError if the scene has no such box.
    """
    box = scene.box(box_name)
    return _views(_Cuboids.of([(*pose.position, *box.size, pose.yaw)]), size, ws)


def channel_names(local: float = 0.0) -> tuple[str, ...]:
    """The channel names of `encode(..., local=local)`: 10, or 20 with the local zoom."""
    return CHANNEL_NAMES + (tuple(f"local {c}" for c in CHANNEL_NAMES) if local > 0 else ())


def encode(scene: Scene, box_name: str, pose: Pose, size: int = DEFAULT_SIZE,
           local: float = 0.0) -> np.ndarray:
    """float32 (10, size, size): `scene_views(scene)` then `object_masks(scene, box_name, pose)`.

    Pick: `pose` is the box's current placement (also in `scene.placements`). Place: the held box
    is absent from `scene.placements` and `pose` is the target. Nothing else is implied.

    local > 0 appends the same ten channels again for the cube `local_workspace(pose, local)`
    around the box (20 channels): the fixed workspace is 3.1 cm a pixel at 64 px, too coarse for
    the 1-3 cm gaps that decide many side grasps; the zoom shows them at ~1 cm while the global
    views still show the arm's whole surroundings (an extension of the paper's encoding).
    """
    if local < 0:
        raise ValueError(f"local zoom half-extent must be >= 0, got {local}")
    out = np.empty((N_CHANNELS * (2 if local > 0 else 1), size, size), dtype=np.float32)
    out[:N_VIEWS] = scene_views(scene, size)
    out[N_VIEWS:N_CHANNELS] = object_masks(scene, box_name, pose, size)
    if local > 0:
        ws = local_workspace(pose, local)
        out[N_CHANNELS:N_CHANNELS + N_VIEWS] = scene_views(scene, size, ws)
        out[N_CHANNELS + N_VIEWS:] = object_masks(scene, box_name, pose, size, ws)
    return out


def action_onehot(kind: ActionKind, grasp: GraspType) -> np.ndarray:
    """float32 (12,): 1 at `action_index(kind, grasp)` (pick x 6 grasps, then place x 6)."""
    v = np.zeros(N_ACTIONS, dtype=np.float32)
    v[action_index(ActionKind(kind), GraspType(grasp))] = 1.0
    return v
