"""The STRIPS version of the pick/place domain (domains/pick-place-strips): its problems are the
bundled ADL ones rewritten, its plans are plans of the ADL version line for line (and the other
way round), and the TAMP planner solves its problems."""

from __future__ import annotations

from pathlib import Path

import pytest

from afp_pddl.errors import InputError
from afp_pddl.external.skeletons import interchangeable_grasps, one_grasp_files
from afp_pddl.external.strips import STRIPS_DOMAIN, strips_problem
from afp_pddl.pddl.ast import Atom
from afp_pddl.pddl.checks import load
from afp_pddl.pddl.plan_io import steps_of
from afp_pddl.planning.planner import plan_problem
from afp_pddl.planning.validate import validate_plan
from afp_pddl.tamp.solve import load_problem, solve

ROOT = Path(__file__).resolve().parents[1]
ADL = ROOT / "domains" / "pick-place"
BUNDLED = ("reorder-2", "unpack-2", "swap-2", "reorder-5", "unpack-5", "swap-5")


def _facts(problem) -> set[tuple[str, ...]]:
    return {(a.predicate, *(t.name for t in a.args)) for a in problem.init if isinstance(a, Atom)}


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_strips_problem_is_the_adl_one_rewritten(name):
    adl_domain, adl = load(ADL / "domain.pddl", ADL / f"{name}.pddl")
    _, strips = load(STRIPS_DOMAIN / "domain.pddl", STRIPS_DOMAIN / f"{name}.pddl")
    expected = strips_problem(adl, adl_domain)
    assert strips.domain_name == "pick-place-strips"
    assert _facts(strips) == _facts(expected)
    assert {(o.name, o.types) for o in strips.objects} == {(o.name, o.types) for o in adl.objects}
    assert strips.goal == adl.goal
    occupied = {f[2] for f in _facts(adl) if f[0] == "at"}
    clear = {f[1] for f in _facts(strips) if f[0] == "clear"}
    poses = {o.name for o in adl.objects if o.types == ("pose",)}
    assert clear == poses - occupied and clear
    scene = (STRIPS_DOMAIN / f"{name}.scene.yaml").read_text()
    assert scene == (ADL / f"{name}.scene.yaml").read_text()


@pytest.mark.parametrize("name", ["swap-2", "reorder-5"])
def test_plans_carry_over_both_ways(name):
    """A symbolic plan of either version is valid, as it is, in the other."""
    versions = [load(ADL / "domain.pddl", ADL / f"{name}.pddl"),
                load(STRIPS_DOMAIN / "domain.pddl", STRIPS_DOMAIN / f"{name}.pddl")]
    for (d, p), (other_d, other_p) in zip(versions, versions[::-1], strict=True):
        result = plan_problem(d, p)
        assert result.plan
        check = validate_plan(other_d, other_p, steps_of(result.plan))
        assert check.valid, check.message()


def test_a_plan_that_places_on_an_occupied_pose_is_invalid_in_both():
    bad = "(pick red top-x on-left)\n(place red top-x table-front)\n"
    from afp_pddl.pddl.plan_io import parse_plan
    for folder in (ADL, STRIPS_DOMAIN):
        d, p = load(folder / "domain.pddl", folder / "swap-2.pddl")
        check = validate_plan(d, p, parse_plan(bad))
        assert not check.valid and check.failed_step == 2


def test_the_tamp_planner_solves_a_strips_problem():
    tp = load_problem(STRIPS_DOMAIN / "domain.pddl", STRIPS_DOMAIN / "reorder-2.pddl")
    run = solve(tp, predictor="none", seed=0)
    assert run.solved and run.verified is not None
    adl_d, adl_p = load(ADL / "domain.pddl", ADL / "reorder-2.pddl")
    assert validate_plan(adl_d, adl_p, steps_of(run.result.plan)).valid


def test_rewriting_a_problem_of_another_domain_is_refused():
    d, p = load(ROOT / "benchmarks/pddl/blocks/domain.pddl",
                ROOT / "benchmarks/pddl/blocks/probBLOCKS-4-1.pddl")
    with pytest.raises(InputError, match="no type 'pose'"):
        strips_problem(p, d)


def test_one_grasp_files_keep_the_skeletons(tmp_path):
    tp = load_problem(STRIPS_DOMAIN / "domain.pddl", STRIPS_DOMAIN / "swap-2.pddl")
    assert interchangeable_grasps(tp) == ["top-x", "top-y", "front", "rear", "left", "right"]
    files = one_grasp_files(tp, tmp_path)
    assert files is not None
    d, p = load(*files)
    assert [c.name for c in d.constants] == ["top-x"]
    assert _facts(p) == _facts(tp.problem)
    # a plan of the one-grasp problem is a plan of the full one
    plan = plan_problem(d, p).plan
    assert plan and validate_plan(tp.domain, tp.problem, steps_of(plan)).valid


def test_grasps_named_by_a_fact_are_not_interchangeable(tmp_path):
    text = (STRIPS_DOMAIN / "swap-2.pddl").read_text()
    problem = tmp_path / "swap-2.pddl"
    problem.write_text(text.replace("(handempty)", "(handempty) (holding-ok top-x)"))
    domain = tmp_path / "domain.pddl"
    domain.write_text((STRIPS_DOMAIN / "domain.pddl").read_text().replace(
        "(clear ?p - pose))", "(clear ?p - pose) (holding-ok ?g - grasp))"))
    (tmp_path / "bridge.yaml").write_text((STRIPS_DOMAIN / "bridge.yaml").read_text())
    (tmp_path / "swap-2.scene.yaml").write_text((STRIPS_DOMAIN / "swap-2.scene.yaml").read_text())
    tp = load_problem(domain, problem)
    assert interchangeable_grasps(tp) is None
    assert one_grasp_files(tp, tmp_path / "out") is None
