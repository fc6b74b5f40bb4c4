"""Hostile and careless scene and bridge files: each is a clean error at file:line:col, exit 2,
fast and without a traceback. The small reproducing files live in tests/data/bad; big ones are
made here in tmp_path."""

from __future__ import annotations

import re
import time
from pathlib import Path

import pytest
import yaml

from afp_pddl.cli.main import main
from geometry import yaml_reader
from geometry.errors import InputError
from geometry.scene_file import load_scene, scene_from_text

BAD = Path(__file__).parent / "data" / "bad"
DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"

SCENES = [  # file, line:col, what the message says
    ("latin1.scene.yaml", "2:6", "not UTF-8 text: byte 0xe9"),
    ("random-bytes.scene.yaml", "1:6", "not UTF-8 text"),
    ("nul.scene.yaml", "2:26", "contains a NUL byte"),
    ("recursive-alias.scene.yaml", "1:16", "recursive alias *s"),
    ("nested-brackets.scene.yaml", "1:", "nest"),
    ("big-integer.scene.yaml", "2:15", "expected a finite number, got an integer of 400 digits"),
    ("alias-bomb.scene.yaml", "6:15", "aliases expand to more than 50000 nodes"),
    ("alias-bomb-big.scene.yaml", "6:15", "aliases expand to more than 50000 nodes"),
    ("box-size-1e300.scene.yaml", "21:12", "boxes.red.size[0]: expected a size from 0.001 to 5 m"),
    ("shelf-size-1e300.scene.yaml", "9:18", "surfaces.a-low.size[1]: expected a size from 0.001"),
    ("table-size-1e300.scene.yaml", "5:20", "table.size[2]: expected a size from 0.001 to 5 m"),
    ("shelf-center-inf.scene.yaml", "8:14", "expected a finite number, got inf"),
    ("pose-y-nan.scene.yaml", "27:40", "poses.a-low-1.y: expected a finite number, got nan"),
    ("pose-yaw-1e300.scene.yaml", "27:51", "poses.a-low-1.yaw: expected a yaw in radians"),
]

BRIDGES = [
    ("latin1.bridge.yaml", "1:6", "bridge file is not UTF-8 text"),
    ("nul.bridge.yaml", "7:44", "bridge file contains a NUL byte"),
    ("recursive-alias.bridge.yaml", "9:19", "recursive alias *g"),
    ("nested-brackets.bridge.yaml", "9:", "nest"),
    ("big-integer.bridge.yaml", "7:43", "expected an argument position 1..2"),
    ("alias-bomb.bridge.yaml", "15:15", "aliases expand to more than 50000 nodes"),
]


def _bad(capsys, args: list[str]) -> str:
    start = time.perf_counter()
    rc = main(args)
    took = time.perf_counter() - start
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err
    assert took < 10, f"{took:.1f} s"  # the alias bombs ran for minutes before
    return err


@pytest.mark.parametrize("name,where,what", SCENES)
def test_bad_scene_file_is_a_located_error(capsys, name, where, what):
    err = _bad(capsys, ["scene", "check", str(BAD / name)])
    assert f"{BAD / name}:{where}" in err and what in err, err
    assert len(err) < 1500, err  # a long line or value is echoed cut


@pytest.mark.parametrize("name,where,what", BRIDGES)
def test_bad_bridge_file_is_a_located_error(capsys, name, where, what):
    err = _bad(capsys, ["plan", str(DOMAINS / "domain.pddl"), str(DOMAINS / "reorder-2.pddl"),
                        "--bridge", str(BAD / name)])
    assert f"{BAD / name}:{where}" in err and what in err, err


def test_huge_files_are_refused_quickly(tmp_path, capsys):
    comments = tmp_path / "comments.scene.yaml"
    line = b"# " + b"c" * 77 + b"\n"
    with open(comments, "wb") as f:
        for _ in range(20):  # 20 MB of comments: past the bound, as the 50 MB are
            f.write(line * (1024 * 1024 // len(line) + 1))
    err = _bad(capsys, ["scene", "check", str(comments)])
    assert re.search(re.escape(str(comments)) + r":\d+:\d+: scene file is larger than 16 MiB",
                     err), err


def test_a_huge_name_is_echoed_cut(tmp_path, capsys):
    path = tmp_path / "long.scene.yaml"
    name = "n" * 1_000_000
    path.write_text(f'boxes:\n  b1: {{size: [0.05, 0.05, 0.1]}}\nplacements:\n  b1: "{name}"\n')
    err = _bad(capsys, ["scene", "check", str(path)])
    assert f"{path}:4:7:" in err and "unknown pose 'nnnn" in err and "…" in err
    assert len(err) < 1500, len(err)


def test_node_and_depth_bounds(monkeypatch):
    monkeypatch.setattr(yaml_reader, "MAX_NODES", 1000)
    with pytest.raises(InputError, match="more than 1000 YAML nodes") as info:
        scene_from_text("boxes: [" + "1, " * 2000 + "]\n", "s.yaml")
    assert info.value.location.line == 1 and info.value.location.col is not None
    with pytest.raises(InputError, match="nested more than 64 levels") as info:
        scene_from_text("boxes: " + "[" * 100 + "]" * 100 + "\n", "s.yaml")
    assert (info.value.location.line, info.value.location.col) == (1, 7 + 64)  # the 65th level


def test_without_libyaml_deep_nesting_is_still_clean(monkeypatch):
    """PyYAML's own parser has no nesting limit and its composer recurses: ours does not."""

    class PurePython(yaml.SafeLoader):
        pass

    monkeypatch.setattr(yaml_reader, "_Loader", PurePython)
    with pytest.raises(InputError, match="nested more than 64 levels"):
        scene_from_text("boxes: " + "[" * 1200 + "]" * 1200 + "\n", "s.yaml")
    with pytest.raises(InputError, match="recursive alias"):
        scene_from_text("boxes: &s {b1: *s}\n", "s.yaml")


@pytest.mark.parametrize("text,what", [
    ("boxes: {b1: {size: [2001-02-30, 0.1, 0.1]}}\n", "cannot read the value '2001-02-30'"),
    ("boxes: {b1: {size: [" + "1" * 5000 + ", 0.1, 0.1]}}\n", "cannot read the value '111"),
    ("boxes: {b1: &a {size: [0.1, 0.1, 0.1]}, b2: &a {size: [0.1, 0.1, 0.1]}}\n",
     "duplicate anchor &a"),
    ("boxes: {b1: *nope}\n", "undefined alias *nope"),
    ("a: &a {x: 1}\nboxes: {b1: {<<: *a, <<: *a}}\n", "duplicate merge key <<"),
    ("boxes: {}\n---\nboxes: {}\n", "expected a single YAML document"),
    ("boxes: {b1: {<<: 3, size: [0.1, 0.1, 0.1]}}\n", "expected a mapping or a list of mappings"),
    ("boxes: {b1: {size: [0.1, 0.1, 0.0005]}}\n", "expected a size from 0.001 to 5 m"),
    ("poses: {p: {surface: table, x: 10.5, y: 0}}\n", "position coordinate from -10 to 10 m"),
    ("boxes: {b: {size: [.1, .1, .1]}}\nplacements: {b: {x: 0.5, y: 0, z: 1e30}}\n",
     "placements.b.z: expected a position coordinate"),
])
def test_values_that_cannot_be_read(text, what):
    with pytest.raises(InputError) as info:
        scene_from_text(text, "s.yaml")
    assert what in info.value.format(with_source=False)
    assert info.value.location.line is not None and info.value.location.col is not None


def test_exponents_without_a_point_are_numbers(tmp_path):
    path = tmp_path / "s.scene.yaml"
    path.write_text("boxes: {b1: {size: [5e-2, 50E-3, 1e-1]}}\n"
                    "poses: {1e3: {surface: table, x: 0.5, y: 0}}\nplacements: {b1: 1e3}\n")
    scene = load_scene(path)
    assert scene.boxes[0].size == (0.05, 0.05, 0.1)
    assert [p.name for p in scene.poses] == ["1e3"]  # a name stays as written


def test_merge_keys_and_anchors_read_as_pyyaml_reads_them():
    text = """\
base: &base {a: 1, b: 2}
more: &more {b: 3, c: 4}
one: {<<: *base, c: 5}
two: {<<: [*base, *more], a: 0}
three: {<<: {<<: *more, d: 5}, e: 6}
list: [*base, *more]
"""
    root = yaml_reader.compose_located(text, None)
    assert _plain(root) == yaml.safe_load(text)


def _plain(node):
    if isinstance(node.value, dict):
        return {k: _plain(v) for k, (_, v) in node.value.items()}
    if isinstance(node.value, list):
        return [_plain(v) for v in node.value]
    return node.value
