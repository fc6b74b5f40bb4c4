"""The arguments that name a TAMP problem's files and its predictor, shared by the commands
that take them (plan, verify, recheck, score, repair, serve), so that every command reads and
documents them the same way."""

from __future__ import annotations

import argparse

Parser = argparse.ArgumentParser | argparse._ArgumentGroup


def add_problem_files(p: Parser) -> None:
    """DOMAIN and PROBLEM, positional."""
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")


def add_scene_files(p: Parser) -> None:
    """--scene and --bridge, with the files looked up when they are not given."""
    p.add_argument("--scene", metavar="S", default=None,
                   help="scene file (default: PROBLEM.scene.yaml next to the problem)")
    p.add_argument("--bridge", metavar="B", default=None,
                   help="domain binding (default: DOMAIN.bridge.yaml, else bridge.yaml, next "
                        "to the domain file)")


def add_predictor_arguments(p: Parser, default: str) -> None:
    """--predictor (one of the TAMP layer's predictors) and --model."""
    from afp_pddl.tamp.predictors import PREDICTORS

    p.add_argument("--predictor", choices=PREDICTORS, default=default,
                   help="feasibility predictor: none (p = 1), oracle (the geometric check "
                        f"itself), afpnet (AFP-Net; default weights or --model); default "
                        f"{default}")
    p.add_argument("--model", default=None, metavar="M",
                   help="AFP-Net checkpoint for --predictor afpnet, or a packaged name: "
                        "default, or small (one residual block per stage: faster "
                        "predictions, slightly less accurate)")
