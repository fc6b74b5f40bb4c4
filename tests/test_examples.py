"""The scripts in examples/ run as a user would run them, and say what they promise."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str) -> str:
    proc = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_custom_domain_plans_with_its_own_names():
    out = _run("examples/custom_domain/plan_custom_domain.py")
    steps = [line for line in out.splitlines() if line.startswith("(")]
    assert steps and all(s.startswith(("(grab ", "(put ")) for s in steps)
    assert "solved" in out


def test_verify_external_plan_names_the_failing_step():
    out = _run("examples/verify_external_plan.py")
    assert "infeasible at step 1 (pick red top-x a-low-1)" in out


def test_plan_from_python():
    out = _run("examples/plan_from_python.py", "swap-2", "--seeds", "1", "--predictors", "none")
    assert "none seed 0: solved" in out
