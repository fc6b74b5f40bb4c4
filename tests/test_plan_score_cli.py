"""`afp-pddl score`, `afp-pddl repair` and `afp-pddl verify --json` / `-` on IPC plan files,
through the CLI entry point, with the real AFP-Net weights."""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

from afp_pddl.cli.main import main

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"
ARGS = [str(DOMAINS / "domain.pddl"), str(DOMAINS / "reorder-2.pddl")]
BLIND = ("(pick red top-x a-low-1)\n(place red top-x b-up-1)\n"
         "(pick green front a-up-1)\n(place green front b-low-1)\n; cost = 4 (unit cost)\n")


def test_score_ranks_plan_files_and_repair_fixes_the_grasps(tmp_path, capsys):
    blind, fixed = tmp_path / "blind.plan", tmp_path / "fixed.plan"
    blind.write_text(BLIND)
    assert main(["repair", *ARGS, str(blind), "--out", str(fixed)]) == 0
    cap = capsys.readouterr()
    assert cap.out == fixed.read_text()
    assert cap.out.splitlines()[:2] == ["(pick red front a-low-1)", "(place red front b-up-1)"]
    assert "repaired 2 of 4 steps" in cap.err
    assert main(["score", *ARGS, str(blind), str(fixed), "--json"]) == 0
    ranked = json.loads(capsys.readouterr().out)
    assert [r["plan"] for r in ranked] == [str(fixed), str(blind)]
    assert ranked[1]["first_below"] == 0 and ranked[0]["first_below"] is None


def test_score_locates_an_inapplicable_step(tmp_path, capsys):
    plan = tmp_path / "p.plan"
    plan.write_text("(pick red front a-low-1)\n(place red top-x b-up-1)\n")
    assert main(["score", *ARGS, str(plan), "--predictor", "none"]) == 1
    err = capsys.readouterr().err
    assert f"{plan}:2:1:" in err and "(holding red top-x)" in err
    plan.write_text("(pick red front)\n")
    assert main(["score", *ARGS, str(plan), "--predictor", "none"]) == 2
    assert f"{plan}:1:1:" in capsys.readouterr().err


def test_verify_json_from_stdin(monkeypatch, capsys):
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(BLIND.encode())))
    assert main(["verify", *ARGS, "-", "--json"]) == 1
    v = json.loads(capsys.readouterr().out)
    assert v["feasible"] is False and v["failed_step"] == 0
    assert v["step"] == "(pick red top-x a-low-1)" and v["reason"] == "grasp_collision"
    assert "green" in v["collision"] and v["symbolic_error"] is None
