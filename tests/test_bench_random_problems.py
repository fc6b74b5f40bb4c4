"""bench/random_problems.py: random problems of the pick-place domain that the planner loads,
the same for the same seed, each with a goal that moves a box; the screen filter keeps only
problems it leaves a relaxed plan."""

from __future__ import annotations

import yaml

from afp_pddl.tamp.solve import load_problem
from bench import random_problems, tamp


def test_random_problems_load_and_move_a_box(tmp_path):
    path = random_problems.write_set(tmp_path, 100, 3, boxes=3, spare=2, screened=False)
    entries = tamp.load_set(path)
    assert [e.name for e in entries] == ["random-100", "random-101", "random-102"]
    for e in entries:
        tp = load_problem(e.domain, e.problem)
        assert not tp.task.is_goal(tp.task.init)  # at least one box must move
        assert len(tp.bridge.scene.boxes) == 3 and len(tp.bridge.scene.poses) == 5
    again, _ = random_problems.make_problem(101)
    assert again == (tmp_path / "random-101.pddl").read_text()


def test_the_screen_filter_keeps_problems_it_leaves_a_plan(tmp_path):
    path = random_problems.write_set(tmp_path, 100, 2, screened=True, layout="reach")
    names = [p["name"] for p in yaml.safe_load(path.read_text())["problems"]]
    assert names == ["random-100", "random-104"]
    for name in names:
        assert random_problems.passes_screen(random_problems.DOMAIN, tmp_path / f"{name}.pddl")
    # seeds 101-103 of the reach layout end in the screen (a box out of reach), so they are
    # not among them
    assert not any(p.name == "random-101.pddl" for p in tmp_path.iterdir())


def test_several_layouts_and_box_counts_go_into_one_set(tmp_path):
    assert random_problems.main(["--out", str(tmp_path), "--count", "1", "--seed", "100",
                                 "--layout", "paper,rows", "--boxes", "2,3", "--all"]) == 0
    entries = tamp.load_set(tmp_path / "set.yaml")
    assert [e.name for e in entries] == ["paper-2-100", "paper-3-100", "rows-2-100",
                                         "rows-3-100"]
    for e in entries:
        tp = load_problem(e.domain, e.problem)
        assert len(tp.bridge.scene.boxes) == int(e.name.split("-")[1])
        assert tp.problem.name == e.name
