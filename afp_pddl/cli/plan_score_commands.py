"""`afp-pddl score` and `afp-pddl repair`: predicted feasibility of plan files from any planner.

`score DOMAIN PROBLEM PLAN...` prints, for each IPC plan file, log p (the sum over its steps of
the predicted log feasibility), p of the whole plan, and its first step below the threshold,
the most likely feasible plan first; with one plan it also prints p of every step. `repair
DOMAIN PROBLEM PLAN` prints the plan with the grasp of each pick/place pair chosen by p (IPC
format on stdout, what changed on stderr). Both read `-` as standard input, take `--json`, and
exit OK, NO_PLAN for a plan that is not applicable step by step (located at the step), or
BAD_INPUT.
"""

from __future__ import annotations

import argparse
import json
import math
import sys

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.problem_args import add_predictor_arguments, add_problem_files, add_scene_files
from afp_pddl.errors import InputError
from afp_pddl.tamp.query_errors import ErrorCode, QueryError


def _common(p: argparse.ArgumentParser) -> None:
    from afp_pddl.tamp.plan_scoring import DEFAULT_THRESHOLD

    add_problem_files(p)
    add_scene_files(p)
    add_predictor_arguments(p, default="afpnet")
    p.add_argument("--threshold", type=float, default=DEFAULT_THRESHOLD,
                   help=f"report the first step with p below this ({DEFAULT_THRESHOLD})")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``score`` and ``repair`` to the ``afp-pddl`` command line."""
    s = subparsers.add_parser(
        "score", help="predicted feasibility of plan files, best first",
        description="Score IPC plan files by predicted feasibility (sum of log p over the "
                    "steps) and list them best first. Exit codes: 0 scored, 1 a plan is not "
                    "applicable, 2 bad input.")
    _common(s)
    s.add_argument("plans", metavar="PLAN", nargs="+", help="plan files (- for stdin)")
    s.set_defaults(func=score_command)
    r = subparsers.add_parser(
        "repair", help="choose a plan's grasps by predicted feasibility",
        description="Keep the plan's actions, boxes and poses; choose the grasp of each "
                    "pick/place pair by p. Prints the repaired plan (IPC format). Exit codes: "
                    "0 repaired, 1 the plan is not applicable, 2 bad input.")
    _common(r)
    r.add_argument("plan", metavar="PLAN", help="plan file (- for stdin)")
    r.add_argument("--out", metavar="FILE", default=None, help="also write the repaired plan")
    r.set_defaults(func=repair_command)


def _open(args: argparse.Namespace):
    from afp_pddl.tamp.feasibility_api import FeasibilityBridge

    if not 0.0 <= args.threshold <= 1.0:
        raise InputError(f"expected a number in [0, 1], got {args.threshold:g}")
    return FeasibilityBridge.open(args.domain, args.problem, scene=args.scene,
                                  bridge=args.bridge, predictor=args.predictor,
                                  model=args.model)


def _read(fb, path: str):
    """The plan file's steps, each checked to be a ground action of the problem (located)."""
    from afp_pddl.pddl.plan_io import read_plan_arg
    from afp_pddl.tamp.solve import plan_operators

    steps = read_plan_arg(path)
    plan_operators(fb.problem, steps)
    return steps


def _not_applicable(exc: QueryError, steps) -> int:
    """Print a plan's first inapplicable step at its line; NO_PLAN."""
    loc = steps[exc.step].loc if exc.step is not None and exc.step < len(steps) else None
    message = exc.message.removeprefix(f"step {exc.step}: ")  # the location names the step
    print(InputError(message, loc).format(), file=sys.stderr)
    return ExitCode.NO_PLAN


def _num(x: float) -> float | None:
    return x if math.isfinite(x) else None


def score_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl score``."""
    with _open(args) as fb:
        scores = []
        for path in args.plans:
            steps = _read(fb, path)
            try:
                scores.append(fb.score(steps, threshold=args.threshold))
            except QueryError as exc:
                if exc.code is not ErrorCode.NOT_APPLICABLE:
                    raise
                return _not_applicable(exc, steps)
    order = sorted(range(len(scores)), key=lambda i: -scores[i].log_p)
    if args.json:
        out = [{"plan": args.plans[i], "log_p": _num(scores[i].log_p), "p": list(scores[i].p),
                "first_below": scores[i].first_below, "reaches_goal": scores[i].reaches_goal}
               for i in order]
        print(json.dumps(out, separators=(",", ":")))
        return ExitCode.OK
    print("rank  log_p      p_plan     first_below  goal  plan")
    for rank, i in enumerate(order, 1):
        s = scores[i]
        below = "-" if s.first_below is None else str(s.first_below + 1)
        print(f"{rank:<4}  {s.log_p:<9.4g}  {s.p_plan:<9.4g}  {below:<11}  "
              f"{'yes' if s.reaches_goal else 'no':<4}  {args.plans[i]}")
    if len(scores) == 1:
        for k, (step, p) in enumerate(zip(scores[0].steps, scores[0].p, strict=True), 1):
            print(f"  step {k:>3}  p = {p:.4f}  {step}")
    return ExitCode.OK


def repair_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl repair``."""
    from afp_pddl.pddl.plan_io import PlanStep, format_plan, parse_plan, write_plan

    with _open(args) as fb:
        steps = _read(fb, args.plan)
        try:
            r = fb.repair(steps, threshold=args.threshold)
        except QueryError as exc:
            if exc.code is not ErrorCode.NOT_APPLICABLE:
                raise
            return _not_applicable(exc, steps)
    fixed: list[PlanStep] = parse_plan("\n".join(r.plan))
    if args.json:
        print(json.dumps({"plan": list(r.plan), "changed": list(r.changed),
                          "log_p": _num(r.score.log_p), "log_p_before": _num(r.before.log_p),
                          "p": list(r.score.p)}, separators=(",", ":")))
    else:
        sys.stdout.write(format_plan(fixed))
    print(f"repaired {len(r.changed)} of {len(steps)} steps; log p {r.before.log_p:.4g} -> "
          f"{r.score.log_p:.4g}", file=sys.stderr)
    if args.out:
        write_plan(args.out, fixed)
    return ExitCode.OK
