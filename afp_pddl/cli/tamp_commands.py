"""Task and motion planning on the command line: `afp-pddl plan` for a problem with a scene,
and `afp-pddl verify`.

`tamp_plan_command` runs the TAMP search for ``plan`` (`plan_command` sends it the problems
with a scene: the sidecar `PROBLEM.scene.yaml` or `--scene`): the plan that the motion planner
verified goes to stdout in IPC format, the statistics table to stderr, and `--out`,
`--trajectory`, `--stats` and `--render` write files. It exits OK, NO_PLAN, BAD_INPUT or
TIME_LIMIT (time or node limit).

`verify DOMAIN PROBLEM PLAN` checks a plan file from any planner: symbolically, then
geometrically; it reports the first infeasible step and why. It exits OK if feasible, NO_PLAN
if infeasible, BAD_INPUT for bad input.
"""

from __future__ import annotations

import argparse
import logging
import math
import sys

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.errors import InputError, Location
from afp_pddl.planning.deadline import TimeLimitReached
from afp_pddl.tamp.search import TampConfig

log = logging.getLogger(__name__)


def add_geometry_arguments(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """--scene --bridge --seed --budget --trajectory: what ``plan`` and ``verify`` share."""
    p.add_argument("--scene", metavar="S", default=None,
                   help="scene file (default: PROBLEM.scene.yaml next to the problem)")
    p.add_argument("--bridge", metavar="B", default=None,
                   help="domain binding (default: DOMAIN.bridge.yaml, else bridge.yaml, next "
                        "to the domain file)")
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (0)")
    p.add_argument("--budget", type=float, default=None, metavar="S",
                   help="OMPL time per motion plan, seconds (default: geometry's)")
    p.add_argument("--trajectory", metavar="T.json", default=None,
                   help="write the joint trajectory of the verified plan as JSON")


def log_files(tp, predictor: str | None = None, model: str | None = None) -> None:
    """With --verbose: which domain, problem, scene, bridge and model files are used."""
    if not log.isEnabledFor(logging.INFO):
        return
    br = tp.bridge
    log.info("domain %s", tp.domain_path)
    log.info("problem %s", tp.problem_path)
    log.info("scene %s", br.scene.source)
    log.info("bridge %s", br.binding.source)
    if predictor == "afpnet":
        from learn.predictor import resolve_model
        log.info("model %s", resolve_model(model))


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``verify`` to the ``afp-pddl`` command line (``plan`` is built in `plan_command`)."""
    v = subparsers.add_parser(
        "verify", help="check a plan file geometrically (from any planner)",
        description="Replay a plan (IPC format) symbolically, then with the motion planner in "
                    "the problem's scene; report the first infeasible step and why. Exit "
                    "codes: 0 feasible, 1 infeasible (also a step that is no action of the "
                    "problem: unknown action or wrong arguments, as in validate), 2 bad input "
                    "(unreadable or malformed files), 3 time limit.")
    v.add_argument("domain", metavar="DOMAIN")
    v.add_argument("problem", metavar="PROBLEM")
    v.add_argument("plan", metavar="PLAN")
    add_geometry_arguments(v)
    v.add_argument("--time-limit", type=float, metavar="S", default=None,
                   help="give up after S seconds from the start of the command (exit code 3)")
    v.set_defaults(func=verify_command)


def _budget_kw(args) -> dict:
    if args.budget is None:
        return {}
    if args.budget <= 0:
        raise InputError("--budget must be positive", Location("--budget"))
    return {"budget": args.budget}


def _feasibility_weight(args) -> float | None:
    w = args.feasibility_weight
    if w is None:
        return None  # the predictor's own default
    if not (w >= 0 and math.isfinite(w)):
        raise InputError(f"must be a finite number >= 0, got {w:g}",
                         Location("--feasibility-weight"))
    return w


def _thresholds(args) -> tuple[float, ...] | None:
    if args.thresholds is None:
        return None
    try:
        values = tuple(float(x) for x in args.thresholds.split(","))
        TampConfig(thresholds=values)
    except ValueError:
        raise InputError("expected thresholds that decrease strictly from at most 1 to a "
                         f"last 0, e.g. 0.5,0.05,0; got {args.thresholds!r}",
                         Location("--thresholds")) from None
    return values


def tamp_plan_command(args: argparse.Namespace) -> int:
    """``afp-pddl plan`` on a problem with a scene: the TAMP search."""
    from afp_pddl.pddl.plan_io import write_plan
    from afp_pddl.planning.search.engine import SearchStatus
    from afp_pddl.tamp.solve import load_problem, render_steps, solve, write_json

    if args.time_limit is not None and args.time_limit <= 0:
        raise InputError("--time-limit must be positive", Location("--time-limit"))
    deadline = None if args.time_limit is None else args.started + args.time_limit
    thresholds = _thresholds(args)
    tp = load_problem(args.domain, args.problem, scene=args.scene, bridge=args.bridge)
    log_files(tp, args.predictor, args.model)
    from afp_pddl.cli.scene_commands import report_scene_warnings
    report_scene_warnings(tp.bridge.scene, sorted(set(tp.bridge.binding.grasps.values())),
                          strict=args.strict)
    run = solve(tp, predictor=args.predictor, seed=args.seed, deadline=deadline,
                node_limit=args.node_limit, model=args.model,
                failure_memory=args.failure_memory, thresholds=thresholds,
                feasibility_weight=_feasibility_weight(args), **_budget_kw(args))
    # process start (interpreter, imports, grounding, scene, weights) to the search's start
    run.extra["start_up_s"] = round(run.search_started - args.started, 3)
    print(run.stats_table(), file=sys.stderr)
    if args.stats:
        write_json(args.stats, run.stats_dict())
    status = run.result.status
    if run.solved:
        sys.stdout.write(run.plan_text())
        if args.out:
            write_plan(args.out, run.result.plan)
        if args.trajectory:
            write_json(args.trajectory, run.trajectory_json())
        if args.render:
            for path in render_steps(run, args.render):
                print(f"wrote {path}", file=sys.stderr)
        return ExitCode.OK
    if status is SearchStatus.TIME_LIMIT:  # the command line then exits at once
        raise TimeLimitReached(f"{args.time_limit:g} s, no geometrically feasible plan found "
                               "yet")
    if status is SearchStatus.NODE_LIMIT:
        print(f"{status.value} reached: no geometrically feasible plan found yet",
              file=sys.stderr)
        return ExitCode.TIME_LIMIT
    why = run.explain()
    print("no plan: every task plan is geometrically infeasible" + (f" ({why})" if why else ""),
          file=sys.stderr)
    return ExitCode.NO_PLAN


def verify_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl verify``."""
    from afp_pddl.tamp.solve import load_problem, plan_operators, verify_plan, write_json

    if args.time_limit is not None and not args.time_limit > 0:
        raise InputError("--time-limit must be positive", Location("--time-limit"))
    deadline = None if args.time_limit is None else args.started + args.time_limit
    tp = load_problem(args.domain, args.problem, scene=args.scene, bridge=args.bridge)
    log_files(tp)
    # streamed: the operators (shared with the task) are all the check keeps of the file
    try:
        ops = plan_operators(tp, _plan_steps(args.plan))
    except _BadPlanFile as bad:  # the file itself is malformed: bad input
        raise bad.error from None
    except InputError as exc:  # a step that is no action of the problem: an invalid plan
        print(exc.format())
        return ExitCode.NO_PLAN
    check = verify_plan(tp, ops, seed=args.seed, deadline=deadline, **_budget_kw(args))
    if check.symbolic_error is not None:
        print(f"{args.plan}: symbolically invalid: {check.symbolic_error}")
        return ExitCode.NO_PLAN
    v = check.verdict
    if v is not None and v.result is not None and v.result.timed_out:
        done = v.result.failed_step or 0
        raise TimeLimitReached(f"{args.time_limit:g} s; the first {done} pick and place steps "
                               f"of {len(ops)} plan steps verified, no infeasible one")
    if v.ok:
        print(f"{args.plan}: feasible: {len(ops)} steps verified by the motion planner "
              f"({v.motion_calls} action checks, {v.time:.2f} s)")
        if args.trajectory:
            from geometry.trajectory import to_json
            write_json(args.trajectory, to_json(check.verified))
        return ExitCode.OK
    k = v.failed_index
    print(f"{args.plan}: infeasible at step {k + 1} {ops[k].label}: {v.reason}"
          + (f" ({v.detail})" if v.detail else ""))
    return ExitCode.NO_PLAN


class _BadPlanFile(Exception):
    """A malformed plan file met while its steps stream into operators (kept apart from the
    steps that are no action of the problem)."""

    def __init__(self, error: InputError):
        super().__init__(str(error))
        self.error = error


def _plan_steps(path: str):
    """The steps of the plan file, a line at a time; its own errors as `_BadPlanFile`."""
    from afp_pddl.pddl.plan_io import iter_plan

    steps = iter_plan(path)
    while True:
        try:
            step = next(steps)
        except StopIteration:
            return
        except InputError as exc:
            raise _BadPlanFile(exc) from None
        yield step
