"""The example that ranks K*'s plans runs as a user would run it and says what it promises."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("kstar_planner")

ROOT = Path(__file__).resolve().parents[1]


def test_rank_kstar_plans_verifies_the_best_ranked_first():
    proc = subprocess.run([sys.executable, "examples/rank_kstar_plans.py", "swap-2", "30"],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "K* gave 30 plans" in out and "rank  1:" in out and "rank 30:" in out
    assert "rank 1 (K* plan" in out and "is feasible:" in out
    steps = [line.strip() for line in out.splitlines() if line.startswith("  (")]
    assert len(steps) == 6 and all(s.startswith(("(pick ", "(place ")) for s in steps)
    # K*'s own first plan (the cheapest, grasps chosen blindly) fails: ranking skips it
    assert "K* plan 1, unranked: fails at step" in out
