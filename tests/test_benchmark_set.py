"""The TAMP benchmark set (benchmarks/tamp/set.yaml): every problem loads, and the set is what
its manifest says it is. Fast checks only: parsing, grounding and the bridge with its scene;
no planning (the measured outcomes are in benchmarks/tamp/INDEX.md)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from afp_pddl.tamp.solve import load_problem

ROOT = Path(__file__).resolve().parents[1]
SET_FILE = ROOT / "benchmarks" / "tamp" / "set.yaml"
BUNDLED = ROOT / "domains" / "pick-place"
COMFORTABLE_REACH = 0.8  # m from the robot's base, on the table plane: well within the Panda's
FIELDS = {"name", "domain", "problem", "task", "tests", "feasible", "outcome"}


def _entries() -> list[dict]:
    return yaml.safe_load(SET_FILE.read_text())["problems"]


ENTRIES = _entries()


def _load(entry: dict):
    return load_problem(ROOT / entry["domain"], ROOT / entry["problem"],
                        bridge=ROOT / entry["bridge"] if "bridge" in entry else None)


def test_manifest_fields_and_names():
    names = [e["name"] for e in ENTRIES]
    assert len(names) == len(set(names)), "problem names repeat"
    assert len(ENTRIES) >= 14
    for e in ENTRIES:
        assert set(e) >= FIELDS, f"{e.get('name')}: missing {FIELDS - set(e)}"
        assert Path(e["problem"]).stem == e["name"]
        assert isinstance(e["feasible"], bool)
        assert set(e["outcome"]) >= {"none", "afpnet"}


def test_bundled_problems_are_referenced_not_copied():
    bundled = sorted(p.stem for p in BUNDLED.glob("*.pddl") if p.stem != "domain")
    listed = {e["name"]: e for e in ENTRIES}
    for name in bundled:
        assert listed[name]["problem"] == f"domains/pick-place/{name}.pddl"
    copies = [p for p in (ROOT / "benchmarks" / "tamp").rglob("*.pddl") if p.stem in bundled]
    assert not copies


def test_the_set_covers_what_it_should():
    tasks = [e["task"] for e in ENTRIES]
    for task in ("reorder", "unpack", "swap"):
        assert f"{task}-10" in {e["name"] for e in ENTRIES}
        assert tasks.count(task) >= 5  # 2- and 5-box bundled, 10-box, at least two more layouts
    assert sum(not e["feasible"] for e in ENTRIES) >= 2
    other = {e["domain"] for e in ENTRIES} - {"domains/pick-place/domain.pddl",
                                              "benchmarks/tamp/pick-place/domain.pddl"}
    assert other, "no problem of another domain"


def test_the_copied_domain_is_the_bundled_one():
    for name in ("domain.pddl", "bridge.yaml"):
        copy = ROOT / "benchmarks" / "tamp" / "pick-place" / name
        assert copy.read_text() == (BUNDLED / name).read_text()


@pytest.mark.parametrize("entry", ENTRIES, ids=[e["name"] for e in ENTRIES])
def test_problem_loads_with_its_bridge_and_scene(entry):
    tp = _load(entry)
    assert tp.task.operators, "grounding gave no operators"
    scene = tp.bridge.scene
    boxes = {o.name for o in tp.problem.objects if o.name in {b.name for b in scene.boxes}}
    assert boxes == {b.name for b in scene.boxes}, "scene boxes and problem objects differ"


@pytest.mark.parametrize("entry", [e for e in ENTRIES if e["feasible"]],
                         ids=[e["name"] for e in ENTRIES if e["feasible"]])
def test_feasible_problems_fit_the_robot(entry):
    """Poses are within comfortable reach and every box is narrow enough on some side."""
    scene = _load(entry).bridge.scene
    for pose in scene.poses:
        assert math.hypot(pose.x, pose.y) <= COMFORTABLE_REACH, pose.name
    for box in scene.boxes:
        assert min(box.size[:2]) <= 0.07, box.name
