"""Pictures that explain: framing, labels, the held box, tints, animations and the commands that
write them (`plan`/`verify --render/--animate`, `scene render --problem`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from afp_pddl.cli.main import main
from geometry.actions import ActionResult, Segment
from geometry.animate import plan_moments, write_animation
from geometry.grasp_types import ActionKind, GraspType
from geometry.grasps import nominal_grasp
from geometry.render import HIGHLIGHT, Moment, SceneRenderer, render_scene
from geometry.robot import HOME_Q
from geometry.scene import Box, NamedPose, Pose, Scene, Surface
from geometry.state import BoxState, Held
from geometry.verify import PlanState, Step, StepResult, VerifyResult

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"
DOMAIN = str(DOMAINS / "domain.pddl")
GREEN = (0.1, 0.9, 0.1, 1.0)


def rgb(path: Path) -> np.ndarray:
    return (imread(path)[:, :, :3] * 255).round().astype(int)


def near(img: np.ndarray, color, tol: float = 0.97) -> np.ndarray:
    """Pixels whose colour has the direction of `color` (any shade of it)."""
    c = np.asarray(color[:3], float)
    norm = np.linalg.norm(img, axis=2) + 1e-9
    return ((img @ c) / norm / np.linalg.norm(c) > tol) & (img.max(axis=2) > 60)


def small_scene(x: float = 0.45, y: float = 0.0) -> Scene:
    return Scene(table=Surface("table", (0, 0, -0.025), (2, 2, 0.05)),
                 surfaces=(Surface("plate", (0.4, 0.35, 0.05), (0.2, 0.2, 0.02)),),
                 boxes=(Box("b", (0.05, 0.05, 0.12), GREEN),),
                 poses=(NamedPose("here", "table", x, y), NamedPose("there", "plate", 0.4, 0.35)),
                 placements={"b": Pose(x, y, 0.06)})


def test_two_views_fitted_to_the_scene_with_a_caption(tmp_path: Path) -> None:
    scene = small_scene(0.8, -0.5)       # a corner of the table: still in both views
    out = render_scene(scene, tmp_path / "a.png", caption=("step 1 of 2: (pick b)", "empty"),
                       width=320, height=160)
    img = rgb(out)
    assert img.shape == (160, 320, 3)
    left, right = img[:, :160], img[:, 160:]
    assert near(left, GREEN).sum() > 5 and near(right, GREEN).sum() > 5
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50      # not one colour


def test_labels_are_drawn_where_the_camera_projects_the_box(tmp_path: Path) -> None:
    scene = small_scene()
    with SceneRenderer(scene, 200, 150) as r:
        m = Moment(scene.placements)
        views = r.views(m)
        for cam, view in zip(r.cameras, views, strict=True):
            (x, y), inside = cam.project([scene.placements["b"].position])[0][0], True
            assert inside and near(view[int(y) - 1: int(y) + 2, int(x) - 1: int(x) + 2],
                                   GREEN).any()
        names = [lb.text for lb in r.labels(m)]
        assert sorted(names) == ["b", "here", "there"]
        plain = r.picture(m, labels=False)
        labelled = r.picture(m)
        assert plain.shape == labelled.shape and (plain != labelled).any()


def test_the_held_box_rides_in_the_hand_and_is_named_with_its_grasp() -> None:
    scene = small_scene()
    box = scene.box("b")
    held = Held("b", nominal_grasp(box, Pose(0, 0, 0), GraspType.TOP_X))
    with SceneRenderer(scene, 200, 150) as r:
        standing = r.views(Moment(scene.placements))[0]     # oblique: the hand hides it
        in_hand = r.views(Moment({}, HOME_Q, held))[0]      # from above
        labels = r.labels(Moment({}, HOME_Q, held))
    assert near(in_hand, GREEN).sum() > 5
    moved = np.argwhere(near(in_hand, GREEN)).mean(axis=0)
    stood = np.argwhere(near(standing, GREEN)).mean(axis=0)
    assert np.linalg.norm(moved - stood) > 5
    assert ("b (held, top_x)", "held") in [(lb.text, lb.style) for lb in labels]


def test_highlighted_parts_are_tinted_and_named() -> None:
    scene = small_scene()
    with SceneRenderer(scene, 200, 150) as r:
        m = Moment(scene.placements)
        plain = r.views(m)[0]
        tinted = r.views(m, ["plate", "panda_hand"])[0]
        alerts = {lb.text for lb in r.labels(m, ["plate", "panda_hand"]) if lb.style == "alert"}
        again = r.views(m)[0]
    assert near(tinted, HIGHLIGHT).sum() > near(plain, HIGHLIGHT).sum() + 50
    assert alerts == {"plate", "panda_hand"}
    np.testing.assert_array_equal(plain, again)      # the tint is undone


def _pick_and_place(scene: Scene) -> VerifyResult:
    """A two-step result with a made-up (collision-unchecked) trajectory: enough to animate."""
    box = scene.box("b")
    at, to = scene.placements["b"], scene.resolve("there", "b")
    g = nominal_grasp(box, at, GraspType.TOP_X)
    q0, q1 = np.asarray(HOME_Q, float), np.asarray(HOME_Q, float) + [0.4, 0.3, 0, 0.2, 0, 0, 0]
    path = [q0 + (q1 - q0) * t for t in np.linspace(0, 1, 12)]
    start = PlanState(q0, BoxState.of_scene(scene))
    pick = StepResult(Step(ActionKind.PICK, "b", GraspType.TOP_X, at),
                      ActionResult(True, None, "", segments=[Segment("transit", path[:6]),
                                                             Segment("lift", path[6:], "b", g)]),
                      PlanState(q1, BoxState.of({}, Held("b", g))))
    place = StepResult(Step(ActionKind.PLACE, "b", GraspType.TOP_X, to),
                       ActionResult(True, None, "", segments=[
                           Segment("transfer", path[::-1][:8], "b", g),
                           Segment("retreat", path[::-1][8:])]),
                       PlanState(q0, BoxState.of({"b": to})))
    return VerifyResult(ok=True, step_results=[pick, place], start=start)


def test_plan_moments_move_the_box_as_the_plan_does() -> None:
    scene = small_scene()
    steps = plan_moments(_pick_and_place(scene))
    assert [len(s) for s in steps] == [12, 12]
    assert "b" in steps[0][0].placements and steps[0][-1].held is not None
    assert steps[1][0].held is not None and "b" in steps[1][-1].placements


def test_animation_is_a_gif_of_several_different_frames(tmp_path: Path) -> None:
    import imageio.v3 as iio

    scene = small_scene()
    a = write_animation(scene, _pick_and_place(scene), tmp_path / "plan.gif",
                        ["step 1 of 2: (pick b)", "step 2 of 2: (place b)"], fps=4, seconds=2,
                        width=240, height=140, hold_last=0.5)
    frames = iio.imread(a.path, index=None)
    assert frames.shape[0] >= 5 and frames.shape[1:3] == (140, 240)
    assert len({f.tobytes() for f in frames}) >= 4
    assert a.bytes == a.path.stat().st_size < 400_000
    with pytest.raises(ValueError, match=r"\.gif or \.mp4"):
        write_animation(scene, _pick_and_place(scene), tmp_path / "plan.avi")


def test_verify_render_draws_the_infeasible_step(tmp_path: Path, capsys) -> None:
    plan = tmp_path / "p.txt"
    plan.write_text("(pick red top-x a-low-1)\n(place red top-x b-up-1)\n"
                    "(pick green front a-up-1)\n(place green front b-low-1)\n")
    out = tmp_path / "pics"
    assert main(["verify", DOMAIN, str(DOMAINS / "reorder-2.pddl"), str(plan),
                 "--render", str(out)]) == 1
    err = capsys.readouterr().err
    assert f"wrote {out / 'step-01-infeasible.png'}" in err
    start, bad = rgb(out / "step-00-start.png"), rgb(out / "step-01-infeasible.png")
    assert start.shape == bad.shape == (400, 960, 3)
    assert near(bad, HIGHLIGHT).sum() > near(start, HIGHLIGHT).sum() + 100


def test_animate_rejects_an_unknown_format_before_planning(tmp_path: Path, capsys) -> None:
    rc = main(["plan", DOMAIN, str(DOMAINS / "swap-2.pddl"), "--animate",
               str(tmp_path / "x.avi")])
    assert rc == 2
    assert "--animate: expected a file name ending in .gif or .mp4" in capsys.readouterr().err


@pytest.mark.slow
def test_scene_render_places_the_boxes_of_the_problem(tmp_path: Path, capsys) -> None:
    scene = DOMAINS / "swap-2.scene.yaml"
    bare, placed = tmp_path / "bare", tmp_path / "placed"
    assert main(["scene", "render", str(scene), "--out", str(bare)]) == 0
    assert main(["scene", "render", str(scene), "--out", str(placed), "--problem",
                 str(DOMAINS / "swap-2.pddl"), "--size", "16"]) == 0
    assert (placed / "encoding-green.png").exists() or (placed / "encoding-red.png").exists()
    red = (0.85, 0.1, 0.1)
    assert near(rgb(placed / "scene.png"), red).sum() > 20
    assert near(rgb(bare / "scene.png"), red).sum() < 5
    capsys.readouterr()


@pytest.mark.slow
def test_plan_without_a_plan_draws_the_start_and_the_most_frequent_failure(tmp_path: Path,
                                                                          capsys) -> None:
    bench = DOMAINS.parents[1] / "benchmarks" / "tamp" / "pick-place"
    out = tmp_path / "pics"
    assert main(["plan", str(bench / "domain.pddl"), str(bench / "infeasible-reach-2.pddl"),
                 "--render", str(out), "--animate", str(tmp_path / "a.gif")]) == 1
    err = capsys.readouterr().err
    assert "no animation written" in err and not (tmp_path / "a.gif").exists()
    start, worst = rgb(out / "start.png"), rgb(out / "most-frequent-failure.png")
    assert start.shape == worst.shape == (400, 960, 3)
    assert near(worst, HIGHLIGHT).sum() > near(start, HIGHLIGHT).sum() + 50


@pytest.mark.slow
def test_plan_animates_the_verified_trajectory(tmp_path: Path, capsys) -> None:
    import imageio.v3 as iio

    gif = tmp_path / "swap.gif"
    assert main(["plan", DOMAIN, str(DOMAINS / "swap-2.pddl"), "--animate", str(gif)]) == 0
    assert f"wrote {gif}" in capsys.readouterr().err
    frames = iio.imread(gif, index=None)
    assert frames.shape[0] >= 12 and len({f.tobytes() for f in frames}) >= 12
