"""`afp-pddl plan` with scenes and `afp-pddl verify`, through the real CLI entry point."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

from afp_pddl.cli.main import main

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"
DOMAIN = str(DOMAINS / "domain.pddl")
BENCH = DOMAINS.parents[1] / "benchmarks" / "tamp" / "pick-place"


def test_plan_writes_plan_stats_and_trajectory(tmp_path, capsys):
    out, stats, traj = tmp_path / "plan.txt", tmp_path / "s.json", tmp_path / "t.json"
    rc = main(["plan", DOMAIN, str(DOMAINS / "reorder-2.pddl"), "--out", str(out),
               "--stats", str(stats), "--trajectory", str(traj), "--seed", "1"])
    cap = capsys.readouterr()
    assert rc == 0
    lines = cap.out.strip().splitlines()
    assert lines[-1].startswith("; cost = 4")
    assert all(line.startswith("(pick ") or line.startswith("(place ") for line in lines[:-1])
    assert "motion-planning calls" in cap.err
    assert out.read_text() == cap.out
    s = json.loads(stats.read_text())
    assert s["status"] == "solved" and s["plan_length"] == 4
    assert s["feasibility_weight"] == 0.0  # the predictor `none`: the paper's search
    t = json.loads(traj.read_text())
    assert t["ok"] and len(t["steps"]) == 4 and len(t["joint_names"]) == 7


@pytest.mark.parametrize("given, used", [(None, 0.0), ("0", 0.0),
                                         ("0.3", 0.3)])
def test_feasibility_weight_default_and_explicit(tmp_path, capsys, given, used):
    stats = tmp_path / "s.json"
    extra = [] if given is None else ["--feasibility-weight", given]
    rc = main(["plan", DOMAIN, str(DOMAINS / "reorder-2.pddl"), "--predictor", "afpnet",
               "--stats", str(stats), *extra])
    capsys.readouterr()
    assert rc == 0
    s = json.loads(stats.read_text())
    assert s["status"] == "solved" and s["feasibility_weight"] == used


@pytest.mark.parametrize("bad", ["-1", "nan", "inf"])
def test_bad_feasibility_weight_is_a_clear_input_error(capsys, bad):
    rc = main(["plan", DOMAIN, str(DOMAINS / "reorder-2.pddl"), "--feasibility-weight", bad])
    assert rc == 2
    assert "--feasibility-weight" in capsys.readouterr().err


def test_stdout_is_only_the_plan():
    """No library noise (PyBullet banner, OMPL log) reaches stdout."""
    proc = subprocess.run([sys.executable, "-m", "afp_pddl.cli.main", "plan", DOMAIN,
                           str(DOMAINS / "swap-2.pddl")], capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines and all(line.startswith("(") for line in lines[:-1])
    assert lines[-1].startswith("; cost =")


def test_verify_a_symbolic_plan_reports_first_infeasible_step_or_accepts(tmp_path, capsys):
    plan = tmp_path / "p.txt"
    # A purely symbolic plan (the geometry is ignored): top grasps for boxes under a shelf.
    plan.write_text("(pick red top-x a-low-1)\n(place red top-x b-up-1)\n"
                    "(pick green front a-up-1)\n(place green front b-low-1)\n")
    rc = main(["verify", DOMAIN, str(DOMAINS / "reorder-2.pddl"), str(plan)])
    cap = capsys.readouterr()
    assert rc == 1
    assert "infeasible at step 1 (pick red top-x a-low-1)" in cap.out
    # the plan the TAMP planner found verifies
    good = tmp_path / "good.txt"
    assert main(["plan", DOMAIN, str(DOMAINS / "reorder-2.pddl"), "--out", str(good)]) == 0
    capsys.readouterr()
    assert main(["verify", DOMAIN, str(DOMAINS / "reorder-2.pddl"), str(good)]) == 0
    assert "feasible" in capsys.readouterr().out


def test_verify_symbolically_invalid_plan(tmp_path, capsys):
    plan = tmp_path / "p.txt"
    plan.write_text("(pick red front a-low-1)\n")
    assert main(["verify", DOMAIN, str(DOMAINS / "reorder-2.pddl"), str(plan)]) == 1
    assert "does not reach the goal" in capsys.readouterr().out


def test_symbolic_flag_and_problem_without_scene(tmp_path, capsys):
    assert main(["plan", DOMAIN, str(DOMAINS / "reorder-2.pddl"), "--symbolic"]) == 0
    capsys.readouterr()
    p = tmp_path / "noscene.pddl"
    shutil.copy(DOMAINS / "reorder-2.pddl", p)
    assert main(["plan", DOMAIN, str(p)]) == 0  # no sidecar scene: symbolic planning
    assert "; cost = 4" in capsys.readouterr().out


def _copy_problem(tmp_path, name="reorder-2"):
    d = tmp_path / "dom"
    d.mkdir()
    for f in ("domain.pddl", "bridge.yaml", f"{name}.pddl", f"{name}.scene.yaml"):
        shutil.copy(DOMAINS / f, d / f)
    return d


def _run_bad(args, capsys):
    rc = main(args)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err
    return err


def test_scene_missing_a_pose(tmp_path, capsys):
    d = _copy_problem(tmp_path)
    scene = d / "reorder-2.scene.yaml"
    scene.write_text(scene.read_text().replace("  b-low-1:", "  b-low-9:"))
    err = _run_bad(["plan", str(d / "domain.pddl"), str(d / "reorder-2.pddl")], capsys)
    assert "reorder-2.pddl:" in err and "pose 'b-low-1' has no geometry" in err


def test_bridge_unknown_action(tmp_path, capsys):
    d = _copy_problem(tmp_path)
    b = d / "bridge.yaml"
    b.write_text(b.read_text().replace("  pick:  {kind: pick", "  grab:  {kind: pick"))
    err = _run_bad(["plan", str(d / "domain.pddl"), str(d / "reorder-2.pddl")], capsys)
    assert "bridge.yaml:" in err and "no action 'grab'" in err


def test_bridge_unknown_parameter(tmp_path, capsys):
    d = _copy_problem(tmp_path)
    b = d / "bridge.yaml"
    b.write_text(b.read_text().replace('object: "?b", grasp: "?g", pose: "?p"}\n  place',
                                       'object: "?x", grasp: "?g", pose: "?p"}\n  place'))
    err = _run_bad(["plan", str(d / "domain.pddl"), str(d / "reorder-2.pddl")], capsys)
    assert "actions.pick.object" in err and "no parameter '?x'" in err


def test_grasp_without_type(tmp_path, capsys):
    d = _copy_problem(tmp_path)
    b = d / "bridge.yaml"
    b.write_text(b.read_text().replace(" rear: rear,", ""))
    err = _run_bad(["plan", str(d / "domain.pddl"), str(d / "reorder-2.pddl")], capsys)
    assert "grasp 'rear' has no grasp type" in err and "domain.pddl:" in err


@pytest.mark.parametrize("text,expect", [
    ("", "empty bridge file"),
    ("actions: {}\n", "missing key"),
    ("actions:\n  pick: {kind: lift, object: b, grasp: g, pose: p}\n"
     "  place: {kind: place, object: b, grasp: g, pose: p}\n"
     "located: {predicate: at, object: 1, pose: 2}\n"
     "holding: {predicate: holding, object: 1, grasp: 2}\ngrasps: {front: front}\n",
     "expected pick or place"),
    ("actions:\n  pick: {kind: pick, object: b, grasp: g, pose: p}\n"
     "  place: {kind: place, object: b, grasp: g, pose: p}\n"
     "located: {predicate: at, object: 1, pose: 3}\n"
     "holding: {predicate: holding, object: 1, grasp: 2}\ngrasps: {front: front}\n",
     "expected an argument position 1..2"),
])
def test_bad_bridge_files(tmp_path, capsys, text, expect):
    d = _copy_problem(tmp_path)
    (d / "bridge.yaml").write_text(text)
    err = _run_bad(["plan", str(d / "domain.pddl"), str(d / "reorder-2.pddl")], capsys)
    assert expect in err


def test_boxes_colliding_in_initial_state(tmp_path, capsys):
    d = _copy_problem(tmp_path)
    p = d / "reorder-2.pddl"
    p.write_text(p.read_text().replace("(at green a-up-1)", "(at green a-low-1)"))
    # the PDDL itself allows two boxes at one pose in init; the geometry does not
    err = _run_bad(["plan", str(d / "domain.pddl"), str(p)], capsys)
    assert "not collision-free" in err


def test_time_limit_counts_the_whole_command(tmp_path):
    """`--time-limit` holds for the whole command, start-up (imports, the weights) included:
    a problem that takes far longer stops with exit 3 within the limit and a small grace."""
    limit = 5.0
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "afp_pddl.cli.main", "plan",
                           str(BENCH / "domain.pddl"), str(BENCH / "unpack-10-packed.pddl"),
                           "--predictor", "afpnet", "--time-limit", str(limit)],
                          capture_output=True, text=True, timeout=120)
    wall = time.perf_counter() - t0
    assert proc.returncode == 3, proc.stderr
    assert wall < limit * 1.25 + 1.0  # the grace is 5%; the rest is the interpreter's exit
    assert proc.stdout == ""


def test_no_plan_says_why(capsys):
    rc = main(["plan", str(BENCH / "domain.pddl"), str(BENCH / "infeasible-reach-2.pddl")])
    err = capsys.readouterr().err
    assert rc == 1
    assert "no plan" in err and "red: no grasp type can pick it at its start pose far" in err


@pytest.mark.parametrize("bad", ["0", "-2"])
def test_bad_rounds_is_a_clear_input_error(capsys, bad):
    rc = main(["plan", DOMAIN, str(DOMAINS / "reorder-2.pddl"), "--rounds", bad])
    assert rc == 2
    assert "--rounds: must be at least 1" in capsys.readouterr().err
