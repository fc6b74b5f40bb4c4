"""`afp-pddl plan ... --task-planner pyperplan|kstar`: the external planners on the command line.

`add_arguments` adds `--task-planner` and `--top-k` to the plan command's TAMP group;
`run_external` plans a loaded problem with the planner named, from the options the TAMP search
also reads (predictor, model, seed, budget, thresholds, feasibility weight; `--node-limit` is
K*'s largest k, or pyperplan's expansions). The CLI imports this module only when an external
planner is asked for, so the extra stays optional.
"""

from __future__ import annotations

import argparse
import dataclasses
from typing import TYPE_CHECKING

from afp_pddl.errors import InputError, Location

if TYPE_CHECKING:
    from afp_pddl.tamp.solve import TampProblem, TampRun

TASK_PLANNERS = ("builtin", "pyperplan", "kstar")


def add_arguments(group: argparse._ArgumentGroup) -> None:
    """--task-planner and --top-k."""
    group.add_argument("--task-planner", choices=TASK_PLANNERS, default="builtin",
                       help="who finds the task plans: builtin (the TAMP search), pyperplan "
                            "(its search, steps below a p threshold dropped, grasps repaired "
                            "by p), kstar (K*'s top-k plans ranked by p); the last two need "
                            'pip install -e ".[planners]" and a STRIPS domain such as '
                            "domains/pick-place-strips")
    group.add_argument("--top-k", type=int, default=None, metavar="K",
                       help="--task-planner kstar: ask K* for K plans first (default 20 "
                            "skeletons, or 100 grasp variants when the grasps are not "
                            "interchangeable), four times more each time all of them fail")


def run_external(args: argparse.Namespace, tp: TampProblem, deadline: float | None,
                 budget: dict, thresholds: tuple[float, ...] | None,
                 feasibility_weight: float | None) -> TampRun:
    """Plan `tp` with `args.task_planner` (see the module docstring). The screen runs first
    (unless `--no-screen`): a problem it finds without a plan ends there, as with the TAMP
    search; otherwise the external planner plans the whole task."""
    if not getattr(args, "screen", True):
        return _run_planner(args, tp, deadline, budget, thresholds, feasibility_weight)
    from afp_pddl.tamp.screen import screen_task
    from afp_pddl.tamp.solve import screened_out

    scr = screen_task(tp.task, tp.bridge, deadline)
    if scr.dead:
        return screened_out(tp, args.predictor, args.seed, scr,
                            {"task_planner": args.task_planner, "screen": True})
    run = _run_planner(args, tp, deadline, budget, thresholds, feasibility_weight)
    scr.charge(run.result.stats, dropped=False)  # its time counts; the planner had the task
    return run


def _run_planner(args: argparse.Namespace, tp: TampProblem, deadline: float | None,
                 budget: dict, thresholds: tuple[float, ...] | None,
                 feasibility_weight: float | None) -> TampRun:
    """`run_external` without the screen."""
    common = dict(predictor=args.predictor, model=args.model, seed=args.seed, deadline=deadline,
                  precheck=args.precheck, **budget)
    if args.task_planner == "kstar":
        from afp_pddl.external.kstar_topk import KstarConfig, plan_kstar

        k = args.top_k
        if k is not None and k < 1:
            raise InputError(f"must be at least 1, got {k}", Location("--top-k"))
        max_k = args.node_limit if args.node_limit is not None else KstarConfig.max_k
        try:
            cfg = KstarConfig(k=k, max_k=max_k)
        except ValueError:
            raise InputError(f"K*'s largest k ({max_k}) must be at least its first k "
                             f"({KstarConfig(k=k).first_k})", Location("--node-limit")) from None
        return plan_kstar(tp, config=cfg, **common)
    if args.top_k is not None:
        raise InputError("--top-k is an option of --task-planner kstar", Location("--top-k"))
    from afp_pddl.external.pyperplan_search import PyperplanConfig, plan_pyperplan

    cfg = PyperplanConfig(node_limit=args.node_limit)
    if thresholds is not None:
        cfg = dataclasses.replace(cfg, thresholds=thresholds)
    if feasibility_weight is not None:
        cfg = dataclasses.replace(cfg, feasibility_weight=feasibility_weight)
    return plan_pyperplan(tp, config=cfg, **common)
