"""Scene files: loading, located errors, placement validation and the save/load round trip."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest

from geometry.errors import InputError
from geometry.scene import Box, NamedPose, Pose, Scene, Surface
from geometry.scene_file import (
    NAMED_COLORS,
    load_scene,
    save_scene,
    scene_from_dict,
    scene_from_text,
    scene_to_text,
    validate_placements,
)

DATA = Path(__file__).parent / "data" / "scenes"

GOOD = """\
table: {size: [2.0, 2.0, 0.05]}
surfaces:
  shelf1: {center: [0.6, 0.0, 0.30], size: [0.3, 0.6, 0.02], yaw: 0.0}
boxes:
  b1: {size: [0.05, 0.05, 0.12], color: red}
  b2: {size: [0.04, 0.06, 0.1], color: [0.1, 0.2, 0.3]}
poses:
  p1: {surface: table, x: 0.5, y: 0.1, yaw: 0.0}
  p2: {surface: shelf1, x: 0.6, y: 0.1}
placements:
  b1: p1
  b2: p2
"""


def load_text(tmp_path: Path, text: str) -> Scene:
    path = tmp_path / "s.scene.yaml"
    path.write_text(text)
    return load_scene(path)


def error_of(tmp_path: Path, text: str) -> InputError:
    with pytest.raises(InputError) as info:
        load_text(tmp_path, text)
    return info.value


def test_loads_the_documented_example(tmp_path: Path) -> None:
    scene = load_text(tmp_path, GOOD)
    assert scene.table == Surface("table", (0.0, 0.0, -0.025), (2.0, 2.0, 0.05))
    assert scene.surfaces == (Surface("shelf1", (0.6, 0.0, 0.3), (0.3, 0.6, 0.02)),)
    assert scene.boxes == (Box("b1", (0.05, 0.05, 0.12), NAMED_COLORS["red"]),
                           Box("b2", (0.04, 0.06, 0.1), (0.1, 0.2, 0.3, 1.0)))
    assert scene.poses == (NamedPose("p1", "table", 0.5, 0.1), NamedPose("p2", "shelf1", 0.6, 0.1))
    # z follows from the surface top and the box height
    assert scene.placements == {"b1": Pose(0.5, 0.1, 0.06), "b2": Pose(0.6, 0.1, 0.31 + 0.05)}
    assert scene.source == str(tmp_path / "s.scene.yaml")


def test_everything_is_optional_and_defaults_are_sensible(tmp_path: Path) -> None:
    scene = load_text(tmp_path, "boxes:\n  b: {size: [0.1, 0.1, 0.1]}\nsurfaces:\n")
    assert scene.table.size == (2.0, 2.0, 0.05) and scene.table.top == 0.0
    assert scene.surfaces == () and scene.poses == () and scene.placements == {}
    assert scene.boxes[0].color == Box("x", (1, 1, 1)).color


def test_inline_placements(tmp_path: Path) -> None:
    scene = load_text(tmp_path, GOOD.replace("b1: p1", "b1: {x: -0.3, y: 0.2, z: 0.06, yaw: 1}")
                      .replace("b2: p2", "b2: {surface: table, x: 0.2, y: -0.4, yaw: 0.5}"))
    assert scene.placements == {"b1": Pose(-0.3, 0.2, 0.06, 1.0), "b2": Pose(0.2, -0.4, 0.05, 0.5)}


def test_example_files_load() -> None:
    files = sorted(DATA.glob("*.yaml"))
    assert files
    for f in files:
        scene = load_scene(f)
        assert scene.placements and validate_placements(scene) == []


@pytest.mark.parametrize("old, new, where, key, words", [
    # missing keys
    ("  b1: {size: [0.05, 0.05, 0.12], color: red}", "  b1: {color: red}",
     (5, "{color"), "boxes.b1", "missing key 'size'"),
    ("  p2: {surface: shelf1, x: 0.6, y: 0.1}", "  p2: {surface: shelf1, x: 0.6}",
     (9, "{surface"), "poses.p2", "missing key 'y'"),
    # wrong types
    ("size: [0.05, 0.05, 0.12]", "size: [0.05, fat, 0.12]",
     (5, "fat"), "boxes.b1.size[1]", "expected a finite number, got 'fat'"),
    ("size: [0.05, 0.05, 0.12]", "size: [0.05, 0.05]",
     (5, "[0.05, 0.05]"), "boxes.b1.size", "expected a list of 3 numbers, got a list of 2"),
    ("x: 0.5, y: 0.1", "x: yes, y: 0.1", (8, "yes"), "poses.p1.x", "expected a finite number"),
    ("boxes:\n", "boxes: [b1]\nunused:\n", (5, "unused"), "unused", "unknown key; expected one of"),
    # bad values
    ("size: [0.05, 0.05, 0.12]", "size: [0.05, -0.05, 0.12]",
     (5, "-0.05"), "boxes.b1.size[1]", "expected a positive number, got -0.05"),
    ("size: [0.3, 0.6, 0.02]", "size: [0.3, 0.6, 0]",
     (3, "0], yaw"), "surfaces.shelf1.size[2]", "expected a positive number, got 0"),
    ("color: red", "color: mauve", (5, "mauve"), "boxes.b1.color", "unknown colour 'mauve'"),
    ("color: [0.1, 0.2, 0.3]", "color: [0.1, 2, 0.3]",
     (6, "2,"), "boxes.b2.color[1]", "expected a number in 0..1, got 2"),
    ("  b1: {size", "  b1: {szie", (5, "szie"), "boxes.b1.szie",
     "unknown key; expected one of size"),
    # unknown names
    ("surface: shelf1", "surface: shelf9", (9, "shelf9"), "poses.p2.surface",
     "unknown surface 'shelf9'; expected one of table, shelf1"),
    ("  b2: p2\n", "  b2: p7\n", (12, "p7"), "placements.b2", "unknown pose 'p7'"),
    ("  b2: p2\n", "  b3: p2\n", (12, "b3"), "placements.b3", "unknown box 'b3'"),
    # duplicates: YAML keys and names across sections
    ("  b2: {size", "  b1: {size", (6, "b1"), None, "duplicate key 'b1' (first written at line 5)"),
    ("  p2: {surface", "  b2: {surface", (9, "b2"), "poses.b2",
     "name 'b2' is already used by box 'b2' (line 6)"),
    ("  shelf1:", "  table:", (3, "table"), "surfaces.table", "already used by the table"),
    # geometry
    ("x: 0.6, y: 0.1}", "x: 0.6, y: 0.4}", (9, "0.6, y"), "poses.p2",
     "point (0.6, 0.4) is off surface 'shelf1'"),
    ("  b2: p2\n", "  b2: p1\n", (12, "p1"), "placements.b2", "box 'b2' intersects box 'b1'"),
    ("  b1: p1\n", "  b1: {x: 0.6, y: 0.0, z: 0.26}\n", (11, "{x"), "placements.b1",
     "box 'b1' cuts into surface 'shelf1' (by 2 cm) (and 1 more problem(s))"),
    ("  b2: p2\n", "  b2: {x: 0.0, y: 0.5, z: 0.2}\n", (12, "{x"), "placements.b2",
     "box 'b2' does not rest on anything: its bottom is at z = 0.15"),
])
def test_bad_files_give_located_errors(tmp_path: Path, old: str, new: str,
                                       where: tuple[int, str], key: str | None, words: str
                                       ) -> None:
    """`where` is the line and the text the error must point at (its first column)."""
    assert old in GOOD
    text = GOOD.replace(old, new, 1)
    line, token = where
    col = text.splitlines()[line - 1].index(token) + 1
    err = error_of(tmp_path, text)
    assert (err.location.line, err.location.col) == (line, col), err.format()
    assert err.location.file == str(tmp_path / "s.scene.yaml")
    assert err.key == key
    assert words in err.message, err.message


def test_error_format_points_at_the_offending_text(tmp_path: Path) -> None:
    err = error_of(tmp_path, GOOD.replace("[0.05, 0.05, 0.12]", "[0.05, -1, 0.12]"))
    lines = err.format().splitlines()
    assert lines[0] == (f"{tmp_path / 's.scene.yaml'}:5:21: boxes.b1.size[1]: "
                        "expected a positive number, got -1")
    assert lines[1].strip() == "b1: {size: [0.05, -1, 0.12], color: red}"
    assert lines[2].index("^") - 4 == 20


def test_syntax_errors_missing_and_empty_files(tmp_path: Path) -> None:
    err = error_of(tmp_path, "boxes:\n  b1: {size: [0.1, 0.1\n")
    assert err.message.startswith("invalid YAML") and err.location.line is not None
    err = error_of(tmp_path, "")
    assert "empty scene file" in err.message
    err = error_of(tmp_path, "- 1\n- 2\n")
    assert "expected a mapping with keys table, surfaces" in err.message
    with pytest.raises(InputError) as info:
        load_scene(tmp_path / "nope.yaml")
    assert "cannot read scene file" in info.value.message
    assert info.value.location.file == str(tmp_path / "nope.yaml")


def test_yaml_tricks_are_handled(tmp_path: Path) -> None:
    # anchors, merge keys and names that YAML would read as booleans
    scene = load_text(tmp_path, """\
boxes:
  on: &small {size: [0.05, 0.05, 0.1], color: blue}
  off: {<<: *small, color: green}
poses:
  yes: {surface: table, x: 0.3, y: 0.0}
placements:
  on: yes
""")
    assert [b.name for b in scene.boxes] == ["on", "off"]
    assert scene.boxes[1] == Box("off", (0.05, 0.05, 0.1), NAMED_COLORS["green"])
    assert scene.placements == {"on": Pose(0.3, 0.0, 0.05)}


def test_round_trip(tmp_path: Path) -> None:
    scene = load_text(tmp_path, GOOD)
    scene = scene.with_placements({**scene.placements, "b2": Pose(-0.25, 0.4, 0.05, 0.1)})
    scene = replace(scene, surfaces=(
        *scene.surfaces, Surface("tray", (0.1, -0.6, 0.2), (0.2, 0.3, 0.01), 0.7, (0.1, 0.2, 0.3,
                                                                                   0.5))))
    out = tmp_path / "out.scene.yaml"
    save_scene(scene, out)
    again = load_scene(out)
    assert replace(again, source=None) == replace(scene, source=None)
    text = out.read_text()
    assert "b1: p1" in text and "b2: {x: -0.25, y: 0.4, z: 0.05, yaw: 0.1}" in text
    # exact floats survive
    odd = scene.with_placements({"b1": Pose(0.1 + 0.2, 1 / 3, 0.06, math.pi / 7)})
    assert scene_from_text(scene_to_text(odd)).placements == odd.placements


def test_scene_from_dict_reports_key_paths() -> None:
    scene = scene_from_dict({"boxes": {"b": {"size": [0.1, 0.1, 0.1]}},
                             "poses": {"p": {"surface": "table", "x": 0.2, "y": 0.0}},
                             "placements": {"b": "p"}})
    assert scene.placements == {"b": Pose(0.2, 0.0, 0.05)}
    with pytest.raises(InputError) as info:
        scene_from_dict({"boxes": {"b": {"size": [0.1, 0.1, True]}}}, source="gen")
    assert info.value.key == "boxes.b.size[2]" and info.value.location.file == "gen"
    assert info.value.format() == \
        "gen: boxes.b.size[2]: expected a finite number, got true (a boolean)"


def test_validate_placements_lists_every_problem() -> None:
    scene = scene_from_dict({
        "surfaces": {"shelf": {"center": [0.5, 0.0, 0.2], "size": [0.3, 0.3, 0.02]}},
        "boxes": {n: {"size": [0.1, 0.1, 0.1]} for n in ("a", "b", "c", "d", "e")},
    })
    assert validate_placements(scene) == []
    bad = scene.with_placements({
        "a": Pose(0.0, 0.5, 0.05),              # fine, on the table
        "b": Pose(0.05, 0.5, 0.05),             # overlaps a by 5 cm
        "c": Pose(0.5, 0.0, 0.15),              # cuts into the shelf (shelf bottom at 0.19)
        "d": Pose(-0.5, -0.5, 0.3),             # floats
        "e": Pose(0.0, 0.5, 0.15),              # stands on a: fine
        "ghost": Pose(0.0, 0.0, 0.0),
    })
    kinds = [(p.box, p.kind, p.other) for p in validate_placements(bad)]
    assert kinds == [("b", "box_overlap", "a"), ("c", "surface_overlap", "shelf"),
                     ("c", "unsupported", None), ("d", "unsupported", None),
                     ("ghost", "unknown_box", None)]
    # touching is not intersecting: side by side, and on the shelf top
    ok = scene.with_placements({"a": Pose(0.0, 0.5, 0.05), "b": Pose(0.1, 0.5, 0.05),
                                "c": Pose(0.5, 0.0, 0.26)})
    assert validate_placements(ok) == []
    # yawed boxes: 45 degrees apart, corners clear by SAT but within the bounding squares
    yawed = scene.with_placements({"a": Pose(0.0, 0.5, 0.05),
                                   "b": Pose(0.0 + 0.05 + 0.0708, 0.5, 0.05, math.pi / 4)})
    assert validate_placements(yawed) == []
    closer = yawed.with_placements({**yawed.placements, "b": Pose(0.11, 0.5, 0.05, math.pi / 4)})
    assert [p.kind for p in validate_placements(closer)] == ["box_overlap"]
