"""Perturbed layouts of the benchmark set (`bench.layouts`, `bench.tamp --layouts`): every
variant loads with the original's domain and bridge, a mirror twice is the original, and a
shift moves every pose and leaves sizes alone."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from afp_pddl.tamp.binding import default_scene_path
from afp_pddl.tamp.solve import load_problem
from bench.layouts import FORWARD, KINDS, transformed, write_variant
from bench.tamp import load_set, select, with_layouts
from geometry.scene_file import load_scene

ROOT = Path(__file__).resolve().parents[1]
ENTRIES = load_set()


@pytest.mark.parametrize("kind", sorted(KINDS))
@pytest.mark.parametrize("name", ["swap-5", "unpack-side-3", "rack-3", "infeasible-reach-2"])
def test_every_variant_loads_with_the_originals_domain_and_bridge(tmp_path, name, kind):
    (entry,) = with_layouts(select(ENTRIES, name), kind, tmp_path)
    assert entry.name == f"{name}-{kind}" and Path(entry.problem).parent == tmp_path / kind
    tp = load_problem(ROOT / entry.domain, ROOT / entry.problem,
                      bridge=ROOT / entry.bridge if entry.bridge else None)
    assert tp.task.operators
    original = load_scene(default_scene_path(ROOT / select(ENTRIES, name)[0].problem))
    moved = tp.bridge.scene
    assert [b.size for b in moved.boxes] == [b.size for b in original.boxes]
    for a, b in zip(original.poses, moved.poses, strict=True):
        if kind == "mirror":
            assert (b.x, b.y) == (a.x, -a.y) and math.isclose(b.yaw, -a.yaw, abs_tol=0.0)
        else:
            assert math.isclose(b.x, a.x + FORWARD) and b.y == a.y


def test_the_set_itself_and_its_variants_together(tmp_path):
    entries = with_layouts(select(ENTRIES, "reorder-2,swap-2"), "set,mirror", tmp_path)
    assert [e.name for e in entries] == ["reorder-2", "reorder-2-mirror", "swap-2",
                                         "swap-2-mirror"]
    with pytest.raises(SystemExit, match="unknown layout"):
        with_layouts(entries, "mirror,sideways", tmp_path)


@settings(max_examples=40, deadline=None)
@given(st.sampled_from([e for e in ENTRIES]))
def test_a_mirror_twice_is_the_original_scene(entry):
    scene = load_scene(default_scene_path(ROOT / entry.problem))
    twice = transformed(transformed(scene, KINDS["mirror"]), KINDS["mirror"])
    assert twice == scene


def test_write_variant_refuses_an_unknown_kind(tmp_path):
    problem = ROOT / "domains" / "pick-place" / "swap-2.pddl"
    with pytest.raises(ValueError, match="unknown layout"):
        write_variant(problem, default_scene_path(problem), "upside-down", tmp_path)
