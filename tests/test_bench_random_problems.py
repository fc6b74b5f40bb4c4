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
    path = random_problems.write_set(tmp_path, 100, 2, screened=True)
    names = [p["name"] for p in yaml.safe_load(path.read_text())["problems"]]
    assert len(names) == 2
    for name in names:
        assert random_problems.passes_screen(random_problems.DOMAIN, tmp_path / f"{name}.pddl")
    # seed 100 ends in the screen (a box out of reach), so it is not among them
    assert "random-100" not in names and not any(
        p.name == "random-100.pddl" for p in tmp_path.iterdir())
