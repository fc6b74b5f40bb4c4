"""Pictures (geometry.render) and the `afp-pddl scene check|render` commands."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from afp_pddl.cli import scene_commands
from geometry.encoding import encode
from geometry.errors import InputError
from geometry.render import HOME_Q, contact_sheet, render_scene
from geometry.scene import Box, Pose, Scene, Surface
from geometry.scene_file import load_scene

SHELF = Path(__file__).parent / "data" / "scenes" / "shelf.scene.yaml"


def rgb(path: Path) -> np.ndarray:
    return (imread(path)[:, :, :3] * 255).round().astype(int)


def count_near(img: np.ndarray, color: tuple[float, float, float], tol: int = 60) -> int:
    """Pixels whose colour is within `tol` (per channel, 0..255) of `color` or a shade of it."""
    c = np.array(color) * 255
    # shading scales the colour; compare directions, and require a saturated-enough pixel
    norm = np.linalg.norm(img, axis=2, keepdims=True) + 1e-9
    cos = (img / norm) @ (c / np.linalg.norm(c))
    return int(((cos > 0.97) & (np.abs(img - c).max(axis=2) < tol * 2.5)).sum())


def scene_with_box(color: tuple[float, float, float, float], x: float = 0.5) -> Scene:
    return Scene(table=Surface("table", (0, 0, -0.025), (2, 2, 0.05)),
                 boxes=(Box("b", (0.12, 0.12, 0.2), color),),
                 placements={"b": Pose(x, 0.0, 0.1)})


def test_render_scene_draws_the_boxes_in_their_colours(tmp_path: Path) -> None:
    green = (0.1, 0.9, 0.1, 1.0)
    out = render_scene(scene_with_box(green), tmp_path / "a.png", width=160, height=120)
    img = rgb(out)
    assert img.shape == (120, 160, 3)
    assert count_near(img, green[:3]) > 20
    # the same scene without the box has no green at all
    empty = scene_with_box(green).with_placements({})
    assert count_near(rgb(render_scene(empty, tmp_path / "b.png", width=160, height=120)),
                      green[:3]) == 0


def test_render_scene_shows_the_robot_at_the_given_configuration(tmp_path: Path) -> None:
    scene = scene_with_box((0.1, 0.1, 0.9, 1.0))
    home = rgb(render_scene(scene, tmp_path / "home.png", width=160, height=120))
    same = rgb(render_scene(scene, tmp_path / "same.png", list(HOME_Q), width=160, height=120))
    moved_q = [1.2, 0.3, 0.0, -1.5, 0.0, 1.8, 0.785]
    moved = rgb(render_scene(scene, tmp_path / "moved.png", moved_q, width=160, height=120))
    np.testing.assert_array_equal(home, same)
    assert (np.abs(home - moved).max(axis=2) > 30).sum() > 100
    with pytest.raises(ValueError):
        render_scene(scene, tmp_path / "bad.png", [0.0] * 6)


def test_contact_sheet_draws_every_channel(tmp_path: Path) -> None:
    scene = load_scene(SHELF)
    channels = encode(scene, "b1", scene.placements["b1"])
    out = contact_sheet(channels, tmp_path / "sheet.png", title="b1")
    img = imread(out)
    assert img.shape[0] > 300 and img.shape[1] > 800
    # a sheet of blank channels differs from the real one
    blank = contact_sheet(np.zeros_like(channels), tmp_path / "blank.png", title="b1")
    assert imread(blank).shape == img.shape and not np.array_equal(imread(blank), img)
    # any number of channels, titles checked
    contact_sheet(channels[:3], tmp_path / "three.png", ["a", "b", "c"])
    with pytest.raises(ValueError):
        contact_sheet(channels[:3], tmp_path / "x.png", ["a"])
    with pytest.raises(ValueError):
        contact_sheet(channels[0], tmp_path / "x.png")


def run_cli(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="afp-pddl")
    scene_commands.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


def test_scene_check_prints_tables(capsys: pytest.CaptureFixture[str]) -> None:
    assert run_cli(["scene", "check", str(SHELF)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"scene {SHELF}: ok"
    assert "surfaces (3)" in out and "boxes (3)" in out and "poses (4)" in out
    assert "placements (3)" in out
    row = next(line.split() for line in out if line.strip().startswith("p4"))
    assert row == ["p4", "table", "0.4", "-0.35", "0", "-"]
    row = next(line.split() for line in out if line.strip().startswith("b2") and "p2" in line)
    assert row == ["b2", "p2", "0.6", "0.15", "0.36", "0.5"]


def test_scene_check_warns_about_things_the_encoding_cannot_see(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "far.yaml"
    path.write_text("table: {size: [4, 4, 0.05]}\nsurfaces:\n"
                    "  plate: {center: [0.3, 0.3, 0.2], size: [0.2, 0.2, 0.01]}\n"
                    "poses:\n  far: {surface: table, x: 1.5, y: 0}\n")
    assert run_cli(["scene", "check", str(path)]) == 0
    err = capsys.readouterr().err
    assert "pose 'far' at (1.5, 0) is outside the encoding's workspace box" in err
    assert "surface 'plate' is 1 cm thick" in err


def test_scene_check_rejects_bad_files(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("boxes:\n  b1: {size: [0.1, 0.1]}\n")
    with pytest.raises(InputError) as info:
        run_cli(["scene", "check", str(path)])
    assert info.value.format(with_source=False) == \
        f"{path}:2:14: boxes.b1.size: expected a list of 3 numbers, got a list of 2"


def test_scene_render_writes_both_pictures(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "pics"
    assert run_cli(["scene", "render", str(SHELF), "--out", str(out), "--size", "32"]) == 0
    assert capsys.readouterr().out.split() == [str(out / "scene.png"),
                                               str(out / "encoding-b1.png")]
    assert imread(out / "scene.png").shape[:2] == (400, 960)
    assert run_cli(["scene", "render", str(SHELF), "--out", str(out), "--box", "b3"]) == 0
    assert (out / "encoding-b3.png").exists()
    with pytest.raises(InputError) as info:
        run_cli(["scene", "render", str(SHELF), "--out", str(out), "--box", "nope"])
    assert info.value.key == "--box" and "expected one of b1, b2, b3" in info.value.message
