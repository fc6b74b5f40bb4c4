"""Task-plan skeletons: the problem written with one grasp, so a top-k list is not all grasps.

A top-k planner lists every grasp variant of a plan as a plan of its own: with six grasp types
a skeleton of n pick/place pairs has 6**n variants of the same cost, so the k cheapest plans of
a 5-box problem are grasp variants of one or two skeletons, and asking for more finds new
skeletons only after millions of plans. When the grasps are interchangeable symbolically (no
initial fact but a `holding` one, no goal and no action names a grasp object), the planner can
be given the problem with one grasp object only: its plans are then skeletons, and
`PlanFeasibility.repair` chooses each pair's grasp by p. `one_grasp_files` writes that domain
and problem; it returns None when the grasps are not interchangeable (then every variant has
to be listed).
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from afp_pddl.pddl.ast import Atom
from afp_pddl.pddl.printer import print_action, print_condition, print_domain, print_problem
from afp_pddl.tamp.solve import TampProblem


def interchangeable_grasps(tp: TampProblem) -> list[str] | None:
    """The problem's grasp objects if no fact, goal or action tells them apart, else None."""
    binding = tp.bridge.binding
    grasps = [g for g in binding.grasps
              if any(o.name == g for o in (*tp.domain.constants, *tp.problem.objects))]
    if len(grasps) < 2:
        return None
    words = re.compile(r"[^\s()]+")
    names = set(grasps)
    for fact in tp.problem.init:
        if isinstance(fact, Atom) and fact.predicate != binding.holding.predicate and \
                names & {a.name for a in fact.args}:
            return None
    mentioned = set(words.findall(print_condition(tp.problem.goal)))
    for action in tp.domain.actions:
        mentioned |= set(words.findall(print_action(action)))
    return None if names & mentioned else grasps


def one_grasp_files(tp: TampProblem, out_dir: str | Path) -> tuple[Path, Path] | None:
    """The domain and problem with one grasp object (and any held at the start) in `out_dir`,
    or None (see the module docstring)."""
    grasps = interchangeable_grasps(tp)
    if grasps is None:
        return None
    hold = tp.bridge.binding.holding
    keep = {grasps[0]} | {f.args[hold.other_arg].name for f in tp.problem.init
                          if isinstance(f, Atom) and f.predicate == hold.predicate}
    drop = set(grasps) - keep
    domain = dataclasses.replace(
        tp.domain, constants=tuple(c for c in tp.domain.constants if c.name not in drop))
    problem = dataclasses.replace(
        tp.problem, objects=tuple(o for o in tp.problem.objects if o.name not in drop))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    dpath, ppath = out / "domain.pddl", out / "problem.pddl"
    dpath.write_text(print_domain(domain), encoding="utf-8")
    ppath.write_text(print_problem(problem), encoding="utf-8")
    return dpath, ppath
