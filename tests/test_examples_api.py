"""The feasibility-bridge examples run as a user runs them and print what they promise: the
bash/jq client of `afp-pddl serve`, and a planner with the Python API inside its loop."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("jq") is None or shutil.which("bash") is None,
                    reason="the shell client needs bash and jq")
def test_shell_client_of_serve():
    env = {**os.environ, "PYTHON": sys.executable}
    proc = subprocess.run(["bash", "examples/serve_client.sh"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[1].endswith("first doubtful step 0")
    assert lines[2] == ("repaired: (pick red front a-low-1) (place red front b-up-1) "
                        "(pick green front a-up-1) (place green front b-low-1)")
    assert lines[3] == "verified: feasible=true reaches_goal=true"
    assert lines[4].startswith("error: unknown_action: (fly red)")


@pytest.mark.slow
def test_planner_loop_finds_a_verified_plan():
    proc = subprocess.run([sys.executable, "examples/planner_loop_api.py"], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.splitlines()
    verdicts = [line for line in out if line.startswith("plan ")]
    assert verdicts and verdicts[-1].endswith("feasible")
    steps = [line for line in out if line.startswith("(")]
    assert len(steps) == 4 and all(s.startswith(("(pick ", "(place ")) for s in steps)
