"""`afp-pddl plan` and `afp-pddl validate`: output streams, exit codes, located errors."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from pddl_corpus import CORPUS

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.main import main
from afp_pddl.pddl.plan_io import parse_plan

D = CORPUS / "gripper" / "domain.pddl"
P = CORPUS / "gripper" / "prob01.pddl"

DOMAIN = """(define (domain d)
  (:requirements :strips :typing)
  (:types box)
  (:predicates (at ?b - box) (done))
  (:action finish :parameters (?b - box) :precondition (at ?b) :effect (done)))
"""
PROBLEM = """(define (problem p) (:domain d)
  (:objects b - box)
  (:init (at b))
  (:goal (done)))
"""


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_plan_prints_only_the_plan_on_stdout(capsys, tmp_path):
    out_file = tmp_path / "gripper.plan"
    code, out, err = run(capsys, "plan", D, P, "--out", out_file)
    assert code == 0
    steps = parse_plan(out)
    assert steps and out.splitlines()[-1] == f"; cost = {len(steps)} (unit cost)"
    assert all(re.fullmatch(r"\(.*\)", line) for line in out.splitlines()[:-1])
    assert "expanded" in err and "status: solved" in err
    assert out_file.read_text() == out
    code, vout, _ = run(capsys, "validate", D, P, out_file)
    assert code == 0 and vout.startswith("plan valid")


def test_optimal_and_search_choices(capsys):
    code, out, err = run(capsys, "plan", D, P, "--optimal")
    assert code == 0 and "; cost = 11 (unit cost)" in out and "optimal" in err
    code, out, _ = run(capsys, "plan", D, P, "--search", "astar-lmcut")
    assert code == 0 and "; cost = 11 (unit cost)" in out
    code, _, err = run(capsys, "plan", D, P, "--optimal", "--search", "gbfs-ff")
    assert code == 2 and "--optimal needs an optimal search" in err


def test_general_cost_plan(capsys):
    d = CORPUS / "elevators-opt08-strips" / "p01-domain.pddl"
    p = CORPUS / "elevators-opt08-strips" / "p01.pddl"
    code, out, _ = run(capsys, "plan", d, p)
    assert code == 0 and re.search(r"; cost = \d+ \(general cost\)\n$", out)


def test_time_limit_exit_code_3(capsys):
    d = CORPUS / "childsnack-opt14-strips" / "domain.pddl"
    p = CORPUS / "childsnack-opt14-strips" / "child-snack_pfile02.pddl"
    code, out, err = run(capsys, "plan", d, p, "--search", "astar-blind", "--time-limit", "0.5")
    assert code == 3 and out == "" and "time limit" in err


def test_unsolvable_exit_code_1(capsys, tmp_path):
    (tmp_path / "d.pddl").write_text(DOMAIN)
    (tmp_path / "p.pddl").write_text(PROBLEM.replace("(:init (at b))", "(:init)"))
    code, out, err = run(capsys, "plan", tmp_path / "d.pddl", tmp_path / "p.pddl")
    assert code == 1 and out == "" and "unsolvable" in err


@pytest.mark.parametrize("which,text,pattern", [
    ("domain", DOMAIN.replace("(done)))\n", "(done))\n"), r"d\.pddl:\d+:\d+: "),
    ("domain", DOMAIN.replace(":precondition (at ?b)", ":precondition (on ?b)"),
     r"d\.pddl:5:\d+: unknown predicate 'on'"),
    ("problem", PROBLEM.replace("(:init (at b))", "(:init (at d))"), r"p\.pddl:3:\d+: .*'d'"),
    ("domain", DOMAIN.replace(":strips :typing", ":strips :durative-actions"),
     r"d\.pddl:2:\d+: .*durative-actions"),
    ("domain", "", r"d\.pddl(:\d+:\d+)?: .*empty"),
    ("domain", b"\x00\x01PK\x03\x04binary", r"d\.pddl(:\d+:\d+)?: .*binary"),
])
def test_bad_input_exit_code_2_with_location(capsys, tmp_path, which, text, pattern):
    files = {"domain": DOMAIN, "problem": PROBLEM}
    files[which] = text
    for name, content in files.items():
        path = tmp_path / ("d.pddl" if name == "domain" else "p.pddl")
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)
    code, out, err = run(capsys, "plan", tmp_path / "d.pddl", tmp_path / "p.pddl")
    assert code == 2 and out == ""
    assert re.search(pattern, err), err
    assert "Traceback" not in err


def test_validate_invalid_plan_exit_1_and_bad_plan_exit_2(capsys, tmp_path):
    bad = tmp_path / "bad.plan"
    bad.write_text("(pick ball1 rooma left)\n(drop ball1 roomb left)\n")
    code, out, _ = run(capsys, "validate", D, P, bad)
    assert code == 1
    assert "bad.plan:2:1: step 2 (drop ball1 roomb left): precondition not satisfied: " \
           "(at-robby roomb) is false" in out
    broken = tmp_path / "broken.plan"
    broken.write_text("(pick ball1 rooma left\n")
    code, _, err = run(capsys, "validate", D, P, broken)
    assert code == 2 and "broken.plan:1:1: plan step not closed" in err


@pytest.mark.parametrize("argv", [["--help"], ["plan", "--help"], ["validate", "--help"]])
def test_help(capsys, argv):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "usage:" in out and ("--time-limit" in out or argv[0] != "plan")


def test_plan_help_has_one_group_per_kind_of_planning(capsys):
    with pytest.raises(SystemExit):
        main(["plan", "--help"])
    out = capsys.readouterr().out
    classical = out.index("classical planning (problems without a scene):")
    tamp = out.index("task and motion planning (problems with a scene):")
    option = {name: out.index(f"\n  {name}") for name in ("--time-limit", "--optimal",
                                                           "--predictor")}
    assert option["--time-limit"] < classical < option["--optimal"] < tamp < option["--predictor"]


def test_exit_codes_are_the_documented_numbers():
    assert [int(c) for c in ExitCode] == [0, 1, 2, 3, 4, 130]


def test_console_script_plan():
    """The real entry point in a fresh interpreter: stdout carries the plan and nothing else."""
    proc = subprocess.run([sys.executable, "-m", "afp_pddl.cli.main", "plan", str(D), str(P)],
                          capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 0
    assert proc.stdout.startswith("(") and proc.stdout.endswith("(unit cost)\n")
