"""Errors and warnings that name their cause: each case is a small file under tests/data/semantics
run through the `afp-pddl` command line, checked for its exit code, file:line:col and message."""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

import pytest

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.main import main

DATA = Path(__file__).parent / "data" / "semantics"
PICK_PLACE = Path(__file__).parent.parent / "domains" / "pick-place"
DOMAIN = str(PICK_PLACE / "domain.pddl")
SWAP2 = str(PICK_PLACE / "swap-2.pddl")
REACH = Path(__file__).parent.parent / "benchmarks" / "tamp" / "pick-place"


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_objects_and_predicates_named_like_keywords_plan(capsys):
    code, out, _ = run(capsys, "plan", str(DATA / "keywords-domain.pddl"),
                       str(DATA / "keywords-problem.pddl"))
    assert code == ExitCode.OK
    assert out.splitlines()[:2] == ["(pick-up or)", "(stack or and)"]


@pytest.mark.parametrize("name, where, message", [
    ("bridge-swapped-positions.yaml", "4:34",
     "located.object: argument 2 of (at ?b - box ?p - pose) is of type pose, but the object of "
     "action 'pick' is of type box; the positions look swapped: expected object: 1, pose: 2"),
    ("bridge-swapped-roles.yaml", "2:3",
     "actions.pick: the roles of action 'pick' disagree with the located and holding "
     "predicates: its object ?p is of type pose"),
    ("bridge-two-roles.yaml", "2:57",
     "actions.pick.pose: ?b is both the object and the pose of action 'pick'"),
    ("bridge-located-holding.yaml", "5:22",
     "holding.predicate: 'holding' is also the located predicate"),
    ("bridge-extra-grasp.yaml", "7:10",
     "grasps.sideways: the domain has no grasp 'sideways'; its grasp constants (grasp): top-x"),
])
def test_bridge_mistakes_are_errors_in_the_bridge_file(capsys, name, where, message):
    bridge = str(DATA / name)
    code, _, err = run(capsys, "plan", DOMAIN, SWAP2, "--bridge", bridge, "--node-limit", "1")
    assert code == ExitCode.BAD_INPUT
    assert err.startswith(f"{bridge}:{where}: {message}"), err


def test_unquoted_question_mark_parameters_are_accepted(capsys):
    code, _, err = run(capsys, "plan", DOMAIN, SWAP2, "--bridge",
                       str(DATA / "bridge-unquoted.yaml"), "--node-limit", "1")
    assert code == ExitCode.TIME_LIMIT, err  # loaded and searched: the node limit stopped it


def test_initial_collision_names_the_init_atom_and_the_poses(capsys):
    problem = str(DATA / "collide.pddl")
    code, _, err = run(capsys, "plan", DOMAIN, problem)
    assert code == ExitCode.BAD_INPUT
    assert err.startswith(f"{problem}:6:11: the initial state is not collision-free: box 'red' "
                          "intersects box 'green'"), err
    assert "'red' at pose 'near-1' and 'green' at pose 'near-2'" in err


@pytest.mark.parametrize("scene, where, message", [
    (DATA / "shelf-gap.scene.yaml", "9:3", "poses.under: box 'tall' cannot stand at pose "
     "'under': the gap under surface 'shelf' is 0.1 m and the box is 0.12 m tall"),
    (DATA / "wide-box.scene.yaml", "3:3", "boxes.crate: no grasp type can hold box 'crate'"),
    (REACH / "infeasible-reach-2.scene.yaml", "11:3", "poses.far: pose 'far' at (0.95, 0) on "
     "'table' is out of the arm's reach"),
])
def test_scene_check_warns_and_strict_fails(capsys, scene, where, message):
    code, out, err = run(capsys, "scene", "check", str(scene))
    assert code == ExitCode.OK and ": ok" in out
    assert f"{scene}:{where}: warning: {message}" in err, err
    code, _, err = run(capsys, "scene", "check", "--strict", str(scene))
    assert code == ExitCode.BAD_INPUT
    assert err.startswith(f"{scene}:{where}: {message}"), err


def test_a_usable_scene_has_no_warning(capsys):
    code, _, err = run(capsys, "scene", "check", str(PICK_PLACE / "swap-2.scene.yaml"))
    assert code == ExitCode.OK and "warning" not in err


def test_validate_and_verify_agree_on_an_unknown_action(capsys, tmp_path):
    plan = tmp_path / "p.plan"
    plan.write_text("(pick red top-x on-left)\n(fly red)\n")
    v_code, v_out, _ = run(capsys, "validate", DOMAIN, SWAP2, str(plan))
    g_code, g_out, _ = run(capsys, "verify", DOMAIN, SWAP2, str(plan))
    assert v_code == g_code == ExitCode.NO_PLAN
    assert f"{plan}:2:1:" in v_out and f"{plan}:2:1:" in g_out


def test_domain_stem_bridge_is_found_and_verbose_names_the_files(capsys, caplog, tmp_path):
    shutil.copy(DOMAIN, tmp_path / "stock-domain.pddl")
    shutil.copy(PICK_PLACE / "bridge.yaml", tmp_path / "stock-domain.bridge.yaml")
    shutil.copy(SWAP2, tmp_path / "swap-2.pddl")
    shutil.copy(PICK_PLACE / "swap-2.scene.yaml", tmp_path / "swap-2.scene.yaml")
    with caplog.at_level(logging.INFO):
        code, _, _ = run(capsys, "-v", "plan", str(tmp_path / "stock-domain.pddl"),
                         str(tmp_path / "swap-2.pddl"), "--node-limit", "1")
    assert code == ExitCode.TIME_LIMIT
    assert f"bridge {tmp_path / 'stock-domain.bridge.yaml'}" in caplog.text
    assert f"scene {tmp_path / 'swap-2.scene.yaml'}" in caplog.text


def test_bridge_without_a_scene_says_it_plans_classically(capsys):
    code, out, err = run(capsys, "plan", str(DATA / "keywords-domain.pddl"),
                         str(DATA / "keywords-problem.pddl"), "--bridge", "b.yaml")
    assert code == ExitCode.OK
    assert "planning classically" in err and "--bridge b.yaml is not used" in err


def test_plan_warns_about_the_scene_it_loads_and_strict_stops(capsys):
    domain, problem = str(REACH / "domain.pddl"), str(REACH / "infeasible-wide-2.pddl")
    scene = REACH / "infeasible-wide-2.scene.yaml"
    code, _, err = run(capsys, "plan", domain, problem, "--node-limit", "1")
    assert code == ExitCode.NO_PLAN  # the screen finds it before the first node
    assert f"{scene}:8:3: warning: boxes.orange: no grasp type can hold box 'orange'" in err
    code, _, err = run(capsys, "plan", domain, problem, "--strict")
    assert code == ExitCode.BAD_INPUT
    assert err.startswith(f"{scene}:8:3: boxes.orange: no grasp type can hold box 'orange'")
