"""Start-up: planning, serving and scoring never import torch (AFP-Net runs in numpy; only
training and evaluation need torch), no command prints PyBullet's build banner, and
`plan --stats` reports the start-up time."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CLASSICAL = ROOT / "benchmarks" / "pddl" / "blocks"
TAMP = ROOT / "domains" / "pick-place"

RUNNER = """
import json, sys
from afp_pddl.cli.main import main
codes = [main(c) for c in json.loads(sys.argv[1])]
print(json.dumps({"codes": codes, "torch": "torch" in sys.modules,
                  "pybullet": "pybullet" in sys.modules}))
"""


def _run(code: str, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)


def test_commands_without_a_learned_predictor_never_import_torch(tmp_path):
    plan_file = tmp_path / "blocks.plan"
    stats = tmp_path / "stats.json"
    commands = [
        ["plan", str(CLASSICAL / "domain.pddl"), str(CLASSICAL / "probBLOCKS-4-1.pddl"),
         "--out", str(plan_file)],
        ["validate", str(CLASSICAL / "domain.pddl"), str(CLASSICAL / "probBLOCKS-4-1.pddl"),
         str(plan_file)],
        ["scene", "check", str(TAMP / "reorder-2.scene.yaml")],
        ["plan", str(TAMP / "domain.pddl"), str(TAMP / "reorder-2.pddl"), "--predictor", "none",
         "--node-limit", "2", "--stats", str(stats)],
    ]
    proc = _run(RUNNER, json.dumps(commands))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["codes"] == [0, 0, 0, 3]
    assert out["pybullet"]  # the TAMP run did use the geometry
    assert not out["torch"]
    assert "build time" not in proc.stdout + proc.stderr
    assert "start-up" in proc.stderr  # the classical statistics
    start_up = json.loads(stats.read_text())["start_up_s"]
    assert 0 < start_up < 300


def test_planning_and_scoring_with_afpnet_never_import_torch(tmp_path):
    plan_file = tmp_path / "swap-2.plan"
    commands = [
        ["plan", str(TAMP / "domain.pddl"), str(TAMP / "swap-2.pddl"), "--predictor", "afpnet",
         "--out", str(plan_file)],
        ["score", str(TAMP / "domain.pddl"), str(TAMP / "swap-2.pddl"), str(plan_file)],
    ]
    proc = _run(RUNNER, json.dumps(commands))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["codes"] == [0, 0]
    assert not out["torch"]


def test_no_banner_from_the_shell():
    """The banner is printed by PyBullet's C code, on a file descriptor: only a real process
    shows whether it is kept off both."""
    proc = subprocess.run([sys.executable, "-c", "import geometry.world"], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""
