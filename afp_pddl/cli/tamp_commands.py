"""Task and motion planning on the command line: `afp-pddl plan` for a problem with a scene,
and `afp-pddl verify`.

`tamp_plan_command` runs the TAMP search for ``plan`` (`plan_command` sends it the problems
with a scene: the sidecar `PROBLEM.scene.yaml` or `--scene`): the plan that the motion planner
verified goes to stdout in IPC format, the statistics table to stderr, and `--out`,
`--trajectory`, `--stats`, `--render` and `--animate` write files (checked before the search,
written after the plan is printed: `afp_pddl.cli.outputs`; `afp_pddl.tamp.pictures`: without a
plan, `--render` draws the start and the most frequent failing step). It exits OK, NO_PLAN,
BAD_INPUT, TIME_LIMIT (time or node limit) or OUTPUT_ERROR (the plan is printed, an output
could not be written).

`verify DOMAIN PROBLEM PLAN` checks a plan file from any planner: symbolically, then
geometrically; it reports the first infeasible step and why (`--render`: a picture of each
step, the infeasible one with what collided tinted). It exits OK if feasible, NO_PLAN if
infeasible, BAD_INPUT for bad input, OUTPUT_ERROR if feasible but an output could not be
written.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.outputs import OutputWriter, check_outputs
from afp_pddl.cli.problem_args import add_problem_files, add_scene_files
from afp_pddl.errors import InputError, Location
from afp_pddl.planning.deadline import TimeLimitReached
from afp_pddl.tamp.search import TampConfig

log = logging.getLogger(__name__)


def add_geometry_arguments(p: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    """--scene --bridge --seed --budget --trajectory --render --animate: what ``plan`` and
    ``verify`` share."""
    add_scene_files(p)
    p.add_argument("--seed", type=int, default=0, help="seed of every random choice (0)")
    p.add_argument("--budget", type=float, default=None, metavar="S",
                   help="OMPL time per motion plan, seconds (default: geometry's)")
    p.add_argument("--trajectory", metavar="T.json", default=None,
                   help="write the joint trajectory of the verified plan as JSON")
    p.add_argument("--render", metavar="DIR", default=None,
                   help="write pictures: the start and each step (two labelled views); an "
                        "infeasible step with what collided tinted; without a plan, the start "
                        "and the most frequent failing step")
    p.add_argument("--animate", metavar="OUT", default=None,
                   help="write the verified trajectory as an animation (OUT.gif, or OUT.mp4 "
                        "with imageio-ffmpeg installed)")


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
                    "(unreadable or malformed files), 3 time limit, 4 feasible but --trajectory "
                    "could not be written (checked before; missing directories are created).")
    add_problem_files(v)
    v.add_argument("plan", metavar="PLAN", help="the plan file, or - for stdin")
    v.add_argument("--json", action="store_true",
                   help="print the verdict as one JSON object (feasible, failed_step from 0, "
                        "step, reason, detail, collision, motion_calls, time)")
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


def _share_radius(args) -> float | None:
    r = getattr(args, "share_radius", None)
    if r is not None and not (r >= 0 and math.isfinite(r)):
        raise InputError(f"must be a finite distance >= 0 (metres), got {r:g}",
                         Location("--share-radius"))
    return r


def tamp_plan_command(args: argparse.Namespace) -> int:
    """``afp-pddl plan`` on a problem with a scene: the TAMP search."""
    from afp_pddl.pddl.plan_io import write_plan
    from afp_pddl.planning.search.engine import SearchStatus
    from afp_pddl.tamp.pictures import check_animation_path
    from afp_pddl.tamp.solve import load_problem, solve, write_json

    check_animation_path(args.animate)
    if args.time_limit is not None and args.time_limit <= 0:
        raise InputError("--time-limit must be positive", Location("--time-limit"))
    deadline = None if args.time_limit is None else args.started + args.time_limit
    thresholds = _thresholds(args)
    if args.rounds < 1:
        raise InputError(f"must be at least 1, got {args.rounds}", Location("--rounds"))
    tp = load_problem(args.domain, args.problem, scene=args.scene, bridge=args.bridge)
    log_files(tp, args.predictor, args.model)
    from afp_pddl.cli.scene_commands import report_scene_warnings
    report_scene_warnings(tp.bridge.scene, sorted(set(tp.bridge.binding.grasps.values())),
                          strict=args.strict)
    if getattr(args, "task_planner", "builtin") != "builtin":
        from afp_pddl.external.command import run_external
        run = run_external(args, tp, deadline, _budget_kw(args), thresholds,
                           _feasibility_weight(args))
    else:
        run = solve(tp, predictor=args.predictor, seed=args.seed, deadline=deadline,
                    node_limit=args.node_limit, model=args.model,
                    failure_memory=args.failure_memory, thresholds=thresholds,
                    feasibility_weight=_feasibility_weight(args), precheck=args.precheck,
                    screen=args.screen, share_radius=_share_radius(args),
                    rounds=args.rounds, **_budget_kw(args))
    if run.search_started:  # process start (imports, grounding, scene, weights) to search
        run.extra["start_up_s"] = round(run.search_started - args.started, 3)
    print(run.stats_table(), file=sys.stderr)
    if run.solved:  # the plan first: no output error can lose it
        sys.stdout.write(run.plan_text())
        sys.stdout.flush()
    outputs = OutputWriter()
    outputs.write("--stats", args.stats, lambda: write_json(args.stats, run.stats_dict()))
    status = run.result.status
    if run.solved:
        outputs.write("--out", args.out, lambda: write_plan(args.out, run.result.plan))
        outputs.write("--trajectory", args.trajectory,
                      lambda: write_json(args.trajectory, run.trajectory_json()))
        _pictures(run.problem.bridge, run.result.plan, run.verified, args, run, outputs)
        return outputs.exit_code(ExitCode.OK)
    if status is SearchStatus.TIME_LIMIT:  # the command line then exits at once
        raise TimeLimitReached(f"{args.time_limit:g} s, no geometrically feasible plan found "
                               "yet")
    if status is SearchStatus.NODE_LIMIT:
        print(f"{status.value} reached: no geometrically feasible plan found yet",
              file=sys.stderr)
        code = ExitCode.TIME_LIMIT
    else:
        why = run.explain()
        print("no plan: every task plan is geometrically infeasible"
              + (f" ({why})" if why else ""), file=sys.stderr)
        code = ExitCode.NO_PLAN
    _pictures(run.problem.bridge, run.result.plan, run.verified, args, run, outputs)
    return outputs.exit_code(code)


def verify_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl verify``."""
    from afp_pddl.tamp.pictures import check_animation_path
    from afp_pddl.tamp.solve import load_problem, plan_operators, verify_plan, write_json

    if args.time_limit is not None and not args.time_limit > 0:
        raise InputError("--time-limit must be positive", Location("--time-limit"))
    deadline = None if args.time_limit is None else args.started + args.time_limit
    check_animation_path(args.animate)
    check_outputs(args)
    tp = load_problem(args.domain, args.problem, scene=args.scene, bridge=args.bridge)
    log_files(tp)
    # streamed: the operators (shared with the task) are all the check keeps of the file
    try:
        ops = plan_operators(tp, _plan_steps(args.plan))
    except _BadPlanFile as bad:  # the file itself is malformed: bad input
        raise bad.error from None
    except InputError as exc:  # a step that is no action of the problem: an invalid plan
        if args.json:
            print(json.dumps({**_verdict_json(args.plan, [], None),
                              "symbolic_error": exc.format(with_source=False)},
                             separators=(",", ":")))
        else:
            print(exc.format())
        return ExitCode.NO_PLAN
    check = verify_plan(tp, ops, seed=args.seed, deadline=deadline, **_budget_kw(args))
    v = check.verdict
    if args.json:
        print(json.dumps(_verdict_json(args.plan, ops, check), separators=(",", ":")))
    if check.symbolic_error is not None:
        if not args.json:
            print(f"{args.plan}: symbolically invalid: {check.symbolic_error}")
        return ExitCode.NO_PLAN
    assert v is not None  # a symbolically valid plan is checked geometrically
    if v.result is not None and v.result.timed_out:
        done = v.result.failed_step or 0
        raise TimeLimitReached(f"{args.time_limit:g} s; the first {done} pick and place steps "
                               f"of {len(ops)} plan steps verified, no infeasible one")
    outputs = OutputWriter()
    _pictures(tp.bridge, ops, v.result, args, outputs=outputs)
    if v.ok:
        if not args.json:
            print(f"{args.plan}: feasible: {len(ops)} steps verified by the motion planner "
                  f"({v.motion_calls} action checks, {v.time:.2f} s)")
        from geometry.trajectory import to_json
        outputs.write("--trajectory", args.trajectory,
                      lambda: write_json(args.trajectory, to_json(check.verified)))
        return outputs.exit_code(ExitCode.OK)
    k = v.failed_index
    if not args.json:
        print(f"{args.plan}: infeasible at step {k + 1} {ops[k].label}: {v.reason}"
              + (f" ({v.detail})" if v.detail else ""))
    return ExitCode.NO_PLAN


def _pictures(bridge, plan, result, args: argparse.Namespace, run=None,
              outputs: OutputWriter | None = None) -> None:
    """Write what --render and --animate ask for through `outputs` (a failure is reported,
    the command goes on); say on stderr what was written."""
    if not (args.render or args.animate):
        return
    from afp_pddl.tamp.pictures import write_pictures

    def write() -> None:
        for line in write_pictures(bridge, plan, result, render=args.render,
                                   animate=args.animate, run=run):
            print(line, file=sys.stderr)

    option, path = ("--render", args.render) if args.render else ("--animate", args.animate)
    (outputs or OutputWriter()).write(option, path, write, directory=bool(args.render))


def _verdict_json(plan: str, ops, check) -> dict:
    """`verify --json`: the verdict as one object (steps numbered from 0); `check` None for
    a plan with a step that is no action of the problem."""
    v = None if check is None else check.verdict
    k = None if v is None else v.failed_index
    return {"plan": plan, "feasible": check is not None and check.ok,
            "symbolic_error": None if check is None else check.symbolic_error,
            "failed_step": k, "step": None if k is None else ops[k].label,
            "reason": None if v is None or v.reason is None else v.reason.value,
            "detail": "" if v is None else v.detail,
            "collision": None if v is None or v.collision is None else list(v.collision.names),
            "motion_calls": 0 if v is None else v.motion_calls,
            "time": 0.0 if v is None else round(v.time, 4)}


class _BadPlanFile(Exception):
    """A malformed plan file met while its steps stream into operators (kept apart from the
    steps that are no action of the problem)."""

    def __init__(self, error: InputError):
        super().__init__(str(error))
        self.error = error


def _plan_steps(path: str):
    """The steps of the plan file (``-``: standard input), a line at a time; its own errors
    as `_BadPlanFile`."""
    from afp_pddl.pddl.plan_io import iter_plan, read_plan_arg

    steps = iter(read_plan_arg(path)) if path == "-" else iter_plan(path)
    while True:
        try:
            step = next(steps)
        except StopIteration:
            return
        except InputError as exc:
            raise _BadPlanFile(exc) from None
        yield step
