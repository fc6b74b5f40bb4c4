"""Scene files: load, validate and save the YAML a user writes next to a PDDL problem.

Format (every section is optional; lengths in metres, angles in radians, yaw about +z):

```yaml
table: {size: [2.0, 2.0, 0.05]}      # top at z = 0; optional keys size (default 2 x 2 x 0.05),
                                     # center: [x, y] (default [0, 0]), yaw, color
surfaces:                            # fixed slabs that float where they are put (shelves, trays)
  shelf1: {center: [0.6, 0.0, 0.30], size: [0.3, 0.6, 0.02], yaw: 0.0}   # yaw, color optional
boxes:                               # movable boxes: full size in their own frame
  b1: {size: [0.05, 0.05, 0.12], color: red}   # color: a name, [r, g, b] or [r, g, b, a] in 0..1
poses:                               # named places a box can stand (PDDL pose objects)
  p1: {surface: table, x: 0.5, y: 0.1, yaw: 0.0}   # (x, y) must lie on the surface's top
  p2: {surface: shelf1, x: 0.6, y: 0.1}            # z follows from the surface and the box
placements:                          # where boxes stand when the scene is used alone
  b1: p1                             # a pose name, or {x, y, z, yaw} with z the box centre,
                                     # or {surface, x, y, yaw} like an unnamed pose
```

Values must be physically meaningful (`SIZE`, `POSITION`, `YAW`): every size (of a box, a
surface or the table) from 0.001 to 5 m, every coordinate of a position (the table's and the
surfaces' centres, poses' and placements' x, y, z) from -10 to 10 m (the robot's base is at the
origin), every yaw from -2 pi to 2 pi; a number outside them, inf or nan is an error.

Names must be unique across the table, surfaces, boxes and poses (`table` is the table's); the
same key twice in one mapping is an error too. Every error is an `InputError` located at
`file:line:col` with the key path (`boxes.b1.size[2]`) and what was expected. After the
sections are read, `validate_placements` checks that no two placed boxes intersect, that no box
cuts into a surface, and that every placed box rests on a surface top (or on another box).
Graspability (a side wider than the gripper) is not checked here: that is the grasp module's.

Public API: `load_scene(path)`, `scene_from_text(text, source=None)`, `scene_from_dict(data,
source=None)`, `save_scene(scene, path)` (a round trip gives an equal scene), `scene_to_text(
scene)`, `validate_placements(scene) -> list[PlacementProblem]`, `color_label(rgba)`.
`LocatedReader` below (public) also reads `bridge.yaml` files (`afp_pddl.tamp.binding`), so
its behaviour is shared: keep it stable. How bytes become YAML values (encoding, size, alias and
nesting bounds) is `geometry.yaml_reader`'s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

import yaml

from geometry.errors import ECHO_CHARS, InputError, Location, shorten
from geometry.scene import RGBA, Box, NamedPose, Pose, Scene, Surface
from geometry.yaml_reader import LocatedNode, compose_located, from_python, load_located

DEFAULT_TABLE_SIZE = (2.0, 2.0, 0.05)
TOUCH_TOLERANCE = 1e-6  # m: solids may touch (a box on a shelf); deeper overlap is intersection
NAMED_COLORS: dict[str, RGBA] = {
    "red": (0.8, 0.2, 0.2, 1.0), "green": (0.2, 0.7, 0.3, 1.0), "blue": (0.2, 0.3, 0.85, 1.0),
    "yellow": (0.9, 0.8, 0.2, 1.0), "orange": (0.95, 0.55, 0.15, 1.0),
    "purple": (0.55, 0.3, 0.7, 1.0), "cyan": (0.2, 0.75, 0.8, 1.0),
    "magenta": (0.85, 0.25, 0.7, 1.0), "white": (0.95, 0.95, 0.95, 1.0),
    "black": (0.1, 0.1, 0.1, 1.0), "gray": (0.5, 0.5, 0.5, 1.0), "grey": (0.5, 0.5, 0.5, 1.0),
    "brown": (0.6, 0.5, 0.4, 1.0),
}
_SECTIONS = ("table", "surfaces", "boxes", "poses", "placements")


@dataclass(frozen=True)
class Bounds:
    """The closed range a number of the file must lie in, and how to name it in an error."""

    low: float
    high: float
    what: str
    unit: str = " m"


# What is physically meaningful for a tabletop arm (the Panda reaches about 0.85 m): every size
# (box, surface or table side) from 1 mm to 5 m, every position coordinate (surface centres,
# pose and placement x, y, z) within 10 m of the robot's base, every yaw within one turn.
SIZE = Bounds(0.001, 5.0, "a size")
POSITION = Bounds(-10.0, 10.0, "a position coordinate")
YAW = Bounds(-2 * math.pi, 2 * math.pi, "a yaw in radians (one turn either way)", "")


# ----------------------------------------------------------------------------- typed reading


class LocatedReader:
    """Reads typed values from located nodes; every failure names file, place and key path."""

    def __init__(self, source: str | None):
        self.source = source

    def error(self, node: LocatedNode, path: str, message: str) -> InputError:
        key = shorten(path, 2 * ECHO_CHARS) if path else None
        return InputError(message, Location(self.source, node.line, node.col), key=key)

    def mapping(self, node: LocatedNode, path: str, allowed: tuple[str, ...] | None = None,
                required: tuple[str, ...] = ()) -> dict[str, tuple[LocatedNode, LocatedNode]]:
        """A mapping (null counts as empty); keys outside `allowed` and missing keys are errors."""
        if node.value is None:
            entries: dict[str, tuple[LocatedNode, LocatedNode]] = {}
        elif isinstance(node.value, dict):
            entries = node.value
        else:
            what = "a mapping" + (f" with keys {', '.join(allowed)}" if allowed else " of names")
            raise self.error(node, path, f"expected {what}, got {_describe(node.value)}")
        if allowed is not None:
            for key, (knode, _) in entries.items():
                if key not in allowed:
                    raise self.error(knode, _join(path, key),
                                     f"unknown key; expected one of {', '.join(allowed)}")
        for key in required:
            if key not in entries:
                raise self.error(node, path, f"missing key {key!r}")
        return entries

    def number(self, node: LocatedNode, path: str, *, positive: bool = False,
               bounds: Bounds | None = None) -> float:
        """A finite number (an integer within float range too); `positive` and `bounds` narrow
        what is accepted."""
        v = node.value
        try:
            ok = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
        except OverflowError:  # an integer beyond float range
            raise self.error(node, path, f"expected a finite number, got an integer of "
                                         f"{len(str(abs(v)))} digits") from None
        if not ok:
            raise self.error(node, path, f"expected a finite number, got {_describe(v)}")
        if positive and v <= 0:
            raise self.error(node, path, f"expected a positive number, got {v}")
        if bounds is not None and not bounds.low <= v <= bounds.high:
            raise self.error(node, path, f"expected {bounds.what} from {bounds.low:g} to "
                                         f"{bounds.high:g}{bounds.unit}, got {float(v):g}")
        return float(v)

    def vector(self, node: LocatedNode, path: str, n: int, *, positive: bool = False,
               bounds: Bounds | None = None) -> tuple[float, ...]:
        if not isinstance(node.value, list) or len(node.value) != n:
            raise self.error(node, path, f"expected a list of {n} numbers, got "
                                         f"{_describe(node.value)}")
        return tuple(self.number(v, f"{path}[{i}]", positive=positive, bounds=bounds)
                     for i, v in enumerate(node.value))

    def vector3(self, node: LocatedNode, path: str, *, positive: bool = False,
                bounds: Bounds | None = None) -> tuple[float, float, float]:
        """`vector` of three numbers, typed as a 3-tuple."""
        return cast(tuple[float, float, float],
                    self.vector(node, path, 3, positive=positive, bounds=bounds))

    def name(self, node: LocatedNode, path: str) -> str:
        text = _as_name(node)
        if text is None:
            raise self.error(node, path, f"expected a name, got {_describe(node.value)}")
        return text

    def color(self, node: LocatedNode, path: str) -> RGBA:
        v = node.value
        if isinstance(v, str):
            rgba = NAMED_COLORS.get(v.lower())
            if rgba is None:
                raise self.error(node, path, f"unknown colour {v!r}; expected one of "
                                             f"{', '.join(NAMED_COLORS)} or [r, g, b(, a)]")
            return rgba
        if not isinstance(v, list) or len(v) not in (3, 4):
            raise self.error(node, path, "expected a colour name or a list [r, g, b] or "
                                         f"[r, g, b, a] of numbers in 0..1, got {_describe(v)}")
        comps = [self.number(c, f"{path}[{i}]") for i, c in enumerate(v)]
        for i, (c, cn) in enumerate(zip(comps, v, strict=True)):
            if not 0.0 <= c <= 1.0:
                raise self.error(cn, f"{path}[{i}]", f"expected a number in 0..1, got {c}")
        return (comps[0], comps[1], comps[2], comps[3] if len(comps) == 4 else 1.0)


def _as_name(node: LocatedNode) -> str | None:
    """The node as a name: a string, or any other scalar as written (`yes`, `1`); else None."""
    if isinstance(node.value, str):
        return node.value if node.value.strip() else None
    if isinstance(node.value, (bool, int, float)):
        return node.raw if node.raw is not None else str(node.value)
    return None


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _describe(v: Any) -> str:
    if v is None:
        return "nothing"
    if isinstance(v, dict):
        return "a mapping"
    if isinstance(v, list):
        return f"a list of {len(v)}"
    if isinstance(v, bool):
        return f"{str(v).lower()} (a boolean)"
    if isinstance(v, str):
        return repr(shorten(v))
    return f"{shorten(repr(v))} ({type(v).__name__})"


# ----------------------------------------------------------------------------- building a Scene


def _parse(root: LocatedNode | None, source: str | None) -> Scene:
    r = LocatedReader(source)
    if root is None:
        raise InputError("empty scene file; expected a mapping with some of the keys "
                         f"{', '.join(_SECTIONS)}", Location(source, 1, 1))
    top = r.mapping(root, "", _SECTIONS)
    seen: dict[str, tuple[str, LocatedNode]] = {"table": ("the table", root)}

    def claim(name: str, what: str, knode: LocatedNode, path: str) -> None:
        if name in seen:
            prev_what, prev = seen[name]
            where = f" (line {prev.line})" if prev.line is not None and prev is not root else ""
            raise r.error(knode, path, f"name {name!r} is already used by {prev_what}{where}; "
                                       "names must be unique across surfaces, boxes and poses")
        seen[name] = (what, knode)

    table = _table(r, top["table"][1] if "table" in top else LocatedNode({}))

    surfaces = []
    for name, (knode, node) in _section(r, top, "surfaces").items():
        path = f"surfaces.{name}"
        claim(name, f"surface {name!r}", knode, path)
        f = r.mapping(node, path, ("center", "size", "yaw", "color"), ("center", "size"))
        surfaces.append(Surface(
            name=name,
            center=r.vector3(f["center"][1], f"{path}.center", bounds=POSITION),
            size=r.vector3(f["size"][1], f"{path}.size", positive=True, bounds=SIZE),
            yaw=r.number(f["yaw"][1], f"{path}.yaw", bounds=YAW) if "yaw" in f else 0.0,
            **({"color": r.color(f["color"][1], f"{path}.color")} if "color" in f else {}),
        ))
    by_surface = {s.name: s for s in (table, *surfaces)}

    boxes = []
    for name, (knode, node) in _section(r, top, "boxes").items():
        path = f"boxes.{name}"
        claim(name, f"box {name!r}", knode, path)
        f = r.mapping(node, path, ("size", "color"), ("size",))
        boxes.append(Box(
            name=name, size=r.vector3(f["size"][1], f"{path}.size", positive=True, bounds=SIZE),
            **({"color": r.color(f["color"][1], f"{path}.color")} if "color" in f else {}),
        ))
    by_box = {b.name: b for b in boxes}

    poses = []
    for name, (knode, node) in _section(r, top, "poses").items():
        path = f"poses.{name}"
        claim(name, f"pose {name!r}", knode, path)
        poses.append(_on_surface(r, node, path, by_surface, name))
    by_pose = {p.name: p for p in poses}

    scene = Scene(table=table, surfaces=tuple(surfaces), boxes=tuple(boxes), poses=tuple(poses),
                  source=source)
    placements: dict[str, Pose] = {}
    where: dict[str, LocatedNode] = {}
    for name, (knode, node) in _section(r, top, "placements").items():
        path = f"placements.{name}"
        if name not in by_box:
            raise r.error(knode, path, f"unknown box {name!r}; expected one of "
                                       f"{_names(by_box)}")
        placements[name] = _placement(r, node, path, scene, by_surface, by_pose, name)
        where[name] = node
    scene = scene.with_placements(placements)

    problems = validate_placements(scene)
    if problems:
        first = problems[0]
        more = f" (and {len(problems) - 1} more problem(s))" if len(problems) > 1 else ""
        raise r.error(where[first.box], f"placements.{first.box}", first.message + more)
    return scene


def _section(r: LocatedReader, top: dict, key: str) -> dict[str, tuple[LocatedNode, LocatedNode]]:
    return r.mapping(top[key][1], key) if key in top else {}


def _names(d: dict) -> str:
    return ", ".join(d) if d else "(none defined)"


def _table(r: LocatedReader, node: LocatedNode) -> Surface:
    f = r.mapping(node, "table", ("size", "center", "yaw", "color"))
    size = (r.vector3(f["size"][1], "table.size", positive=True, bounds=SIZE) if "size" in f
            else DEFAULT_TABLE_SIZE)
    cx, cy = (r.vector(f["center"][1], "table.center", 2, bounds=POSITION) if "center" in f
              else (0.0, 0.0))
    extra = {"color": r.color(f["color"][1], "table.color")} if "color" in f else {}
    return Surface(name="table", center=(cx, cy, -size[2] / 2.0), size=size,
                   yaw=r.number(f["yaw"][1], "table.yaw", bounds=YAW) if "yaw" in f else 0.0,
                   **extra)


def _on_surface(r: LocatedReader, node: LocatedNode, path: str, by_surface: dict[str, Surface],
                name: str) -> NamedPose:
    """A {surface, x, y, yaw} mapping, checked to put its point on the surface's top."""
    f = r.mapping(node, path, ("surface", "x", "y", "yaw"), ("surface", "x", "y"))
    snode = f["surface"][1]
    sname = r.name(snode, f"{path}.surface")
    if sname not in by_surface:
        raise r.error(snode, f"{path}.surface",
                      f"unknown surface {sname!r}; expected one of {_names(by_surface)}")
    pose = NamedPose(name=name, surface=sname,
                     x=r.number(f["x"][1], f"{path}.x", bounds=POSITION),
                     y=r.number(f["y"][1], f"{path}.y", bounds=POSITION),
                     yaw=r.number(f["yaw"][1], f"{path}.yaw", bounds=YAW) if "yaw" in f else 0.0)
    s = by_surface[sname]
    u, v = s.to_local(pose.x, pose.y)
    if abs(u) > s.size[0] / 2 + TOUCH_TOLERANCE or abs(v) > s.size[1] / 2 + TOUCH_TOLERANCE:
        raise r.error(f["x"][1], path, f"point ({pose.x:g}, {pose.y:g}) is off surface "
                                       f"{sname!r}, whose top is {s.size[0]:g} x {s.size[1]:g} "
                                       f"m around ({s.center[0]:g}, {s.center[1]:g}) with yaw "
                                       f"{s.yaw:g}; expected a point on it")
    return pose


def _placement(r: LocatedReader, node: LocatedNode, path: str, scene: Scene, by_surface: dict,
               by_pose: dict, box: str) -> Pose:
    name = _as_name(node)
    if name is not None:
        if name not in by_pose:
            raise r.error(node, path, f"unknown pose {name!r}; expected one of "
                                      f"{_names(by_pose)}, or a mapping {{x, y, z, yaw}}")
        return scene.resolve(name, box)
    if isinstance(node.value, dict) and "surface" in node.value:
        return scene.resolve(_on_surface(r, node, path, by_surface, f"<{box}>"), box)
    if not isinstance(node.value, dict):
        raise r.error(node, path, "expected a pose name, {x, y, z, yaw} (z: the box centre) or "
                                  f"{{surface, x, y, yaw}}, got {_describe(node.value)}")
    f = r.mapping(node, path, ("x", "y", "z", "yaw"), ("x", "y", "z"))
    x, y, z = (r.number(f[k][1], f"{path}.{k}", bounds=POSITION) for k in "xyz")
    return Pose(x, y, z, r.number(f["yaw"][1], f"{path}.yaw", bounds=YAW) if "yaw" in f else 0.0)


# ----------------------------------------------------------------------------- placement checks


@dataclass(frozen=True)
class PlacementProblem:
    """Why a box cannot stand where `scene.placements` puts it.

    kind: "unknown_box" (no such box), "box_overlap" (intersects box `other`), "surface_overlap"
    (cuts into surface `other`) or "unsupported" (its bottom rests on no surface or box top).
    """

    box: str
    kind: str
    other: str | None
    message: str

    def __str__(self) -> str:
        return self.message


@dataclass(frozen=True)
class _Solid:
    name: str
    cx: float
    cy: float
    z0: float
    z1: float
    hx: float
    hy: float
    yaw: float

    def corners(self) -> list[tuple[float, float]]:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return [(self.cx + c * u - s * v, self.cy + s * u + c * v)
                for u, v in ((self.hx, self.hy), (-self.hx, self.hy), (-self.hx, -self.hy),
                             (self.hx, -self.hy))]

    def contains_xy(self, x: float, y: float) -> bool:
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx, dy = x - self.cx, y - self.cy
        return (abs(c * dx + s * dy) <= self.hx + TOUCH_TOLERANCE
                and abs(-s * dx + c * dy) <= self.hy + TOUCH_TOLERANCE)


def _box_solid(scene: Scene, name: str, pose: Pose) -> _Solid:
    sx, sy, sz = scene.box(name).size
    return _Solid(name, pose.x, pose.y, pose.z - sz / 2, pose.z + sz / 2, sx / 2, sy / 2, pose.yaw)


def _surface_solid(s: Surface) -> _Solid:
    return _Solid(s.name, s.center[0], s.center[1], s.bottom, s.top, s.size[0] / 2,
                  s.size[1] / 2, s.yaw)


def _penetration(a: _Solid, b: _Solid) -> float:
    """How deep two upright yawed cuboids overlap (<= 0: apart or touching), by separating axes."""
    depth = min(a.z1, b.z1) - max(a.z0, b.z0)
    if depth <= 0:
        return depth
    ca, cb = a.corners(), b.corners()
    for yaw in (a.yaw, b.yaw):
        for ax, ay in ((math.cos(yaw), math.sin(yaw)), (-math.sin(yaw), math.cos(yaw))):
            pa = [x * ax + y * ay for x, y in ca]
            pb = [x * ax + y * ay for x, y in cb]
            depth = min(depth, min(max(pa), max(pb)) - max(min(pa), min(pb)))
            if depth <= 0:
                return depth
    return depth


def validate_placements(scene: Scene) -> list[PlacementProblem]:
    """Every problem with `scene.placements`, in placement order (empty: all boxes stand well).

    Boxes may touch each other and surfaces (up to `TOUCH_TOLERANCE` of overlap) but not cut
    into them; a box must rest on a surface top or another box's top under its centre. Meant for
    the scene loader, the dataset sampler and the bridge; it never raises.
    """
    problems: list[PlacementProblem] = []
    known = {b.name for b in scene.boxes}
    solids: list[_Solid] = []
    for name, pose in scene.placements.items():
        if name not in known:
            problems.append(PlacementProblem(name, "unknown_box", None,
                                             f"no box named {name!r} in the scene"))
        else:
            solids.append(_box_solid(scene, name, pose))
    surfaces = [_surface_solid(s) for s in scene.all_surfaces()]
    for i, a in enumerate(solids):
        for b in solids[:i]:
            d = _penetration(a, b)
            if d > TOUCH_TOLERANCE:
                problems.append(PlacementProblem(
                    a.name, "box_overlap", b.name,
                    f"box {a.name!r} intersects box {b.name!r} (by {d * 100:.3g} cm)"))
        for s in surfaces:
            d = _penetration(a, s)
            if d > TOUCH_TOLERANCE:
                problems.append(PlacementProblem(
                    a.name, "surface_overlap", s.name,
                    f"box {a.name!r} cuts into surface {s.name!r} (by {d * 100:.3g} cm)"))
        supports = [*surfaces, *(b for b in solids if b is not a)]
        if not any(abs(a.z0 - s.z1) <= TOUCH_TOLERANCE and s.contains_xy(a.cx, a.cy)
                   for s in supports):
            problems.append(PlacementProblem(
                a.name, "unsupported", None,
                f"box {a.name!r} does not rest on anything: its bottom is at z = {a.z0:.4g} and "
                f"no surface or box top is there under its centre ({a.cx:.4g}, {a.cy:.4g})"))
    order = {name: i for i, name in enumerate(scene.placements)}
    problems.sort(key=lambda p: order[p.box])
    return problems


# ----------------------------------------------------------------------------- public API


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene file; raises InputError located in the file on any problem."""
    return _parse(load_located(path, "scene file"), str(path))


def scene_from_text(text: str, source: str | None = None) -> Scene:
    """Parse and validate scene YAML given as text (`source` names it in errors)."""
    return _parse(compose_located(text, source), source)


def scene_from_dict(data: dict, source: str | None = None) -> Scene:
    """Build and validate a scene from already-parsed data in the file format (keys as above).

    Errors carry the key path but no line numbers.
    """
    return _parse(from_python(data), source)


def _flow(value: Any) -> str:
    if isinstance(value, str):
        return _key(value)
    return yaml.safe_dump(value, default_flow_style=True, width=10_000, sort_keys=False).strip()


def _key(name: str) -> str:
    return yaml.safe_dump([name], default_flow_style=True, width=10_000).strip()[1:-1]


def color_label(rgba: RGBA) -> str:
    """A colour's name when it is one of `NAMED_COLORS`, else its components `r, g, b, a`."""
    value = _color_value(rgba)
    return value if isinstance(value, str) else ", ".join(f"{c:.3g}" for c in value)


def _color_value(rgba: RGBA) -> Any:
    for cname, c in NAMED_COLORS.items():
        if tuple(rgba) == c:
            return cname
    return list(rgba)


def _solid_entry(s: Surface) -> dict:
    d: dict[str, Any] = {"center": list(s.center), "size": list(s.size)}
    if s.yaw:
        d["yaw"] = s.yaw
    if s.color != Surface.__dataclass_fields__["color"].default:
        d["color"] = _color_value(s.color)
    return d


def scene_to_text(scene: Scene) -> str:
    """The scene in the file format, one flow-style line per object (exact floats)."""
    t = scene.table
    if t.top != 0.0:
        raise ValueError(f"the table's top must be at z = 0 (it is at {t.top})")
    table: dict[str, Any] = {"size": list(t.size)}
    if t.center[:2] != (0.0, 0.0):
        table["center"] = list(t.center[:2])
    if t.yaw:
        table["yaw"] = t.yaw
    if t.color != Surface.__dataclass_fields__["color"].default:
        table["color"] = _color_value(t.color)
    lines = [f"table: {_flow(table)}"]

    def section(title: str, entries: list[tuple[str, Any]]) -> None:
        if entries:
            lines.append(f"{title}:")
            lines.extend(f"  {_key(k)}: {_flow(v)}" for k, v in entries)

    section("surfaces", [(s.name, _solid_entry(s)) for s in scene.surfaces])
    section("boxes", [(b.name, {"size": list(b.size), "color": _color_value(b.color)})
                      for b in scene.boxes])
    section("poses", [(p.name, {"surface": p.surface, "x": p.x, "y": p.y} |
                       ({"yaw": p.yaw} if p.yaw else {})) for p in scene.poses])
    placed = []
    for name, pose in scene.placements.items():
        named = next((p.name for p in scene.poses if scene.resolve(p, name) == pose), None)
        placed.append((name, named if named is not None else
                       {"x": pose.x, "y": pose.y, "z": pose.z, "yaw": pose.yaw}))
    section("placements", placed)
    return "\n".join(lines) + "\n"


def save_scene(scene: Scene, path: str | Path) -> None:
    """Write `scene` so that `load_scene(path)` gives an equal scene (up to `source`)."""
    Path(path).write_text(scene_to_text(scene), encoding="utf-8")
