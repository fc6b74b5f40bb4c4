"""`afp-pddl scene check SCENE.yaml` and `afp-pddl scene render SCENE.yaml --out DIR`.

`check` validates a scene file and prints what it holds as tables on stdout (exit 0), or the
located error on stderr (exit 2). It also warns, at the file:line:col of the box or pose, about
what no plan can use (`geometry.scene_checks`: boxes no grasp type can hold, boxes that cannot
stand at a pose, poses out of the arm's reach); `--strict` makes those errors (exit 2). `plan`
runs the same checks on the scene it loads (`report_scene_warnings`).

`render` writes `DIR/scene.png` (two labelled views with the Panda at its home pose; with
`--problem`, the boxes where the problem's :init puts them) and
`DIR/encoding-<box>.png` (the 10 classifier channels for that box at its placement; default:
the first placed box), and prints the paths it wrote.
"""

from __future__ import annotations

import argparse
import logging
import re
import sys
from collections.abc import Sequence
from pathlib import Path

from afp_pddl.cli.exit_codes import ExitCode
from geometry.encoding import DEFAULT_SIZE, WORKSPACE
from geometry.errors import InputError, Location
from geometry.grasp_types import GRASP_ORDER, GraspType
from geometry.scene import Scene
from geometry.scene_file import color_label, compose_located, load_scene

log = logging.getLogger(__name__)


def register(subparsers: argparse._SubParsersAction) -> None:
    scene = subparsers.add_parser("scene", help="check scene files and draw pictures of them",
                                  description="Check scene files and draw pictures of them.")
    sub = scene.add_subparsers(dest="scene_command", metavar="SUBCOMMAND", required=True)

    check = sub.add_parser("check", help="validate a scene file and print what it holds",
                           description="Validate a scene file and print its surfaces, boxes, "
                                       "poses and placements; warn about boxes no grasp type "
                                       "can hold, boxes that cannot stand at a pose and poses "
                                       "out of the arm's reach. Exit 0 if valid, 2 if not (or "
                                       "with --strict, if there are such warnings).")
    check.add_argument("scene", type=Path, metavar="SCENE.yaml")
    check.add_argument("--strict", action="store_true",
                       help="treat the warnings about unusable boxes and poses (no grasp type "
                            "can hold, cannot stand, out of reach) as errors (exit 2)")
    check.set_defaults(func=run_check)

    render = sub.add_parser("render", help="write a snapshot and an encoding contact sheet",
                            description="Write DIR/scene.png (the scene with the Panda) and "
                                        "DIR/encoding-BOX.png (the classifier's 10 channels "
                                        "for BOX at its placement).")
    render.add_argument("scene", type=Path, metavar="SCENE.yaml")
    render.add_argument("--out", type=Path, required=True, metavar="DIR",
                        help="output folder (created if missing)")
    render.add_argument("--box", metavar="NAME",
                        help="box whose masks to draw (default: the first placed box)")
    render.add_argument("--size", type=int, default=DEFAULT_SIZE, metavar="N",
                        help=f"image size of the encoding in pixels (default {DEFAULT_SIZE})")
    render.add_argument("--problem", type=Path, metavar="P.pddl",
                        help="place the boxes where this problem's :init puts them (through the "
                             "domain's bridge)")
    render.add_argument("--domain", type=Path, metavar="D.pddl",
                        help="the problem's domain (default: domain.pddl beside the problem)")
    render.add_argument("--bridge", type=Path, metavar="B",
                        help="domain binding (default: bridge.yaml beside the domain)")
    render.set_defaults(func=run_render)


def _g(v: float) -> str:
    return f"{v:.4g}"


def _vec(v: Sequence[float], sep: str = ", ") -> str:
    return sep.join(_g(x) for x in v)


def _table(title: str, header: Sequence[str], rows: list[Sequence[str]]) -> list[str]:
    lines = [f"{title} ({len(rows)})"]
    if not rows:
        return lines
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    fmt = "  " + "  ".join(f"{{:<{w}}}" for w in widths)
    lines.append(fmt.format(*header).rstrip())
    lines.extend(fmt.format(*r).rstrip() for r in rows)
    return lines


def describe(scene: Scene) -> str:
    """The scene as plain-text tables: surfaces, boxes, poses, placements."""
    out = [f"scene {scene.source or '<input>'}: ok"]
    out += _table("surfaces", ("name", "center", "size", "yaw", "top"),
                  [(s.name, _vec(s.center), _vec(s.size, " x "), _g(s.yaw), _g(s.top))
                   for s in scene.all_surfaces()])
    out += _table("boxes", ("name", "size", "color", "placed"),
                  [(b.name, _vec(b.size, " x "), color_label(b.color),
                    "yes" if b.name in scene.placements else "no") for b in scene.boxes])
    at = {}
    for box, pose in scene.placements.items():
        for np_ in scene.poses:
            if scene.resolve(np_, box) == pose:
                at[box] = np_.name
    out += _table("poses", ("name", "surface", "x", "y", "yaw", "occupied by"),
                  [(p.name, p.surface, _g(p.x), _g(p.y), _g(p.yaw),
                    ", ".join(b for b, n in at.items() if n == p.name) or "-")
                   for p in scene.poses])
    out += _table("placements", ("box", "pose", "x", "y", "z", "yaw"),
                  [(b, at.get(b, "-"), _g(q.x), _g(q.y), _g(q.z), _g(q.yaw))
                   for b, q in scene.placements.items()])
    return "\n".join(out)


def _outside_workspace(scene: Scene) -> list[str]:
    (x0, x1), (y0, y1), (z0, z1) = WORKSPACE.x, WORKSPACE.y, WORKSPACE.z
    notes = []
    for name, q in scene.placements.items():
        if not (x0 <= q.x <= x1 and y0 <= q.y <= y1 and z0 <= q.z <= z1):
            notes.append(f"box {name!r} at ({_g(q.x)}, {_g(q.y)}, {_g(q.z)})")
    for p in scene.poses:
        if not (x0 <= p.x <= x1 and y0 <= p.y <= y1):
            notes.append(f"pose {p.name!r} at ({_g(p.x)}, {_g(p.y)})")
    return [f"{n} is outside the encoding's workspace box (x {WORKSPACE.x}, y {WORKSPACE.y}, "
            f"z {WORKSPACE.z}): the classifier cannot see it" for n in notes]


def _too_thin(scene: Scene, size: int = DEFAULT_SIZE) -> list[str]:
    """Surfaces thinner than a side-view pixel can fall between pixel centres and not show."""
    pixel = (WORKSPACE.z[1] - WORKSPACE.z[0]) / size
    return [f"surface {s.name!r} is {_g(s.size[2] * 100)} cm thick, thinner than a pixel row of "
            f"the side views at {size} x {size} ({_g(pixel * 100)} cm): it may not show in them"
            for s in scene.surfaces if s.size[2] < pixel]


def _key_location(source: str | None, key: str) -> Location:
    """Where `boxes.NAME` or `poses.NAME` is written in the scene file (the file alone when the
    key cannot be found)."""
    if source is None:
        return Location(None)
    try:
        root = compose_located(Path(source).read_text(encoding="utf-8"), source)
    except (OSError, UnicodeDecodeError, InputError):
        return Location(source)
    top = root.value if root is not None and isinstance(root.value, dict) else {}
    section, name = key.split(".", 1)
    entries = top[section][1].value if section in top else None
    if not isinstance(entries, dict) or name not in entries:
        return Location(source)
    knode = entries[name][0]
    return Location(source, knode.line, knode.col)


def report_scene_warnings(scene: Scene, grasp_types: Sequence[GraspType] = GRASP_ORDER, *,
                          strict: bool = False) -> None:
    """Print `file:line:col: warning: ...` on stderr for every box or pose that no plan can use;
    with `strict`, raise the first as an InputError instead."""
    from geometry.scene_checks import scene_warnings  # PyBullet: only for commands with a scene

    found = scene_warnings(scene, grasp_types)
    for w in found:
        loc = _key_location(scene.source, w.key)
        if strict:
            more = f" (and {len(found) - 1} more warning(s))" if len(found) > 1 else ""
            raise InputError(w.message + more, loc, key=w.key)
        print(f"{loc}: warning: {w.key}: {w.message}", file=sys.stderr)


def run_check(args: argparse.Namespace) -> int:
    scene = load_scene(args.scene)
    report_scene_warnings(scene, strict=args.strict)
    print(describe(scene))
    for note in _outside_workspace(scene) + _too_thin(scene):
        print(f"warning: {note}", file=sys.stderr)
    return ExitCode.OK


def run_render(args: argparse.Namespace) -> int:
    from geometry.encoding import encode
    from geometry.render import contact_sheet, render_scene

    if args.size < 1:
        raise InputError(f"expected a positive image size, got {args.size}", key="--size")
    scene, held, caption = _scene_to_render(args)
    box = args.box
    if box is not None and box not in scene.placements:
        known = ", ".join(scene.placements) or "none is placed"
        raise InputError(f"box {box!r} is not placed in this scene; expected one of {known}",
                         Location(str(args.scene)), key="--box")
    if box is None and scene.placements:
        box = next(iter(scene.placements))
    args.out.mkdir(parents=True, exist_ok=True)
    written = [render_scene(scene, args.out / "scene.png", held=held, caption=caption)]
    if box is None:
        print("note: no box is placed in the scene, so there is no encoding to draw",
              file=sys.stderr)
    else:
        pose = scene.placements[box]
        channels = encode(scene, box, pose, size=args.size)
        title = (f"{box} at ({_g(pose.x)}, {_g(pose.y)}, {_g(pose.z)}), yaw {_g(pose.yaw)}; "
                 f"{args.size} x {args.size}")
        safe = re.sub(r"[^A-Za-z0-9_.-]", "_", box)
        written.append(contact_sheet(channels, args.out / f"encoding-{safe}.png", title=title))
    for path in written:
        print(path)
    return ExitCode.OK


def _scene_to_render(args: argparse.Namespace):
    """The scene, the held box and the caption of ``scene render``: the scene file as it is,
    or with the boxes where ``--problem``'s :init puts them (the bridge's reading of it)."""
    if args.problem is None:
        return load_scene(args.scene), None, (f"scene {args.scene}",)
    from afp_pddl.tamp.solve import load_problem

    domain = args.domain if args.domain is not None else args.problem.parent / "domain.pddl"
    if not domain.exists():
        raise InputError("domain file not found (give --domain D.pddl)", Location(str(domain)),
                         key="--domain")
    tp = load_problem(domain, args.problem, scene=args.scene, bridge=args.bridge)
    init = tp.bridge.state(tp.task.init)
    hand = "hand empty" if init.held is None else \
        f"holding {init.held.box} ({init.held.grasp.type.value})"
    return (tp.bridge.scene_for(init), init.held,
            (f"{args.problem.name}: the initial state in {args.scene}", hand))
