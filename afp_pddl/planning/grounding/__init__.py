"""Grounding by relaxed reachability: lifted domain + problem -> compact `Task`.

`ground` runs these passes, each in its own module (after Fast Downward's translator):

1. normalise (`afp_pddl.planning.normalize`): each action schema's core atoms, (in)equalities,
   the rest of its precondition, effect literals and cost terms; the objects per type;
2. initial facts (`relations`): the initial atoms, static and fluent, as indexed relations;
3. prepare schemas (`schemas`): static ground and unary atoms decided before any join, the
   join atoms, fixed costs, the batch layout of STRIPS-like schemas (`strips_batches`);
4. relaxed reachability (`reachability`), semi-naive, with join plans (`join_plans`) run over
   the relations (`joins`) and the candidates of the other schemas instantiated as
   precondition DNFs (`instantiate`, `conditions`);
5. build the task (`build_task`): reached facts become integers, enabled actions operators.

Not done (Fast Downward does both, hence its smaller counts on blocks, depot, logistics,
rovers): removing operators whose preconditions are mutex by invariant synthesis, and removing
operators irrelevant to the goal (`prune_irrelevant`, in `relevance`, does that, on request).

Disjunctions are handled by splitting into several operators (DNF; an error past `MAX_DNF`
disjuncts), conditional effects are kept as `CondEffect`s (a disjunctive effect condition gives
one `CondEffect` per disjunct).
"""

from __future__ import annotations

import gc
import logging
import time
from collections.abc import Iterator
from contextlib import contextmanager

from afp_pddl.pddl.ast import Domain, Problem
from afp_pddl.planning.deadline import NO_DEADLINE, Deadline
from afp_pddl.planning.grounding.build_task import EAGER_MASKS, build_task
from afp_pddl.planning.grounding.conditions import MAX_DNF, ConditionGrounder
from afp_pddl.planning.grounding.join_plans import clear_plan_cache
from afp_pddl.planning.grounding.reachability import Reachability
from afp_pddl.planning.grounding.relations import initial_facts
from afp_pddl.planning.grounding.relevance import prune_irrelevant
from afp_pddl.planning.grounding.schemas import prepare_schemas
from afp_pddl.planning.grounding.stats import GroundingStats
from afp_pddl.planning.normalize import (
    TypeTable,
    function_values,
    normalize_action,
    uses_action_costs,
)
from afp_pddl.planning.task import Task

log = logging.getLogger(__name__)


def ground(domain: Domain, problem: Problem, stats: GroundingStats | None = None,
           deadline: Deadline = NO_DEADLINE) -> Task:
    """Ground ``problem`` of ``domain`` into a compact `Task` by relaxed reachability.

    Raises `PDDLError` for semantic problems found on the way (unknown type, missing function
    value), `PDDLUnsupportedError` for a condition whose DNF grows past `MAX_DNF`, and
    `TimeLimitReached` once ``deadline`` has passed.
    """
    start = time.perf_counter()
    with collector_paused():
        types = TypeTable(domain, problem)
        normals = [normalize_action(a) for a in domain.actions]
        fluents = {e.atom.predicate for na in normals for e in na.effects}
        use_costs = uses_action_costs(problem)
        values = function_values(problem)
        facts = initial_facts(problem, fluents)
        schemas = prepare_schemas(normals, facts, types, use_costs, values)
        conds = ConditionGrounder(fluents, facts.static, types)
        model = Reachability(schemas, facts, conds, types, values, deadline)
        model.run()
        task = build_task(model, problem, use_costs, deadline)
    st = model.stats
    st.operators = len(task.operators)
    st.facts = len(task.facts)
    st.time = time.perf_counter() - start
    if stats is not None:
        for k, v in vars(st).items():
            setattr(stats, k, v)
    log.info("grounded %s: %d operators, %d facts, %d candidates, %d rounds, %.3f s",
             problem.name, st.operators, st.facts, st.candidates, st.rounds, st.time)
    return task


@contextmanager
def collector_paused() -> Iterator[None]:
    """Grounding allocates many small tuples and frees nothing: no cycles to find, so the
    cyclic garbage collector stays off meanwhile (the planner keeps it off through pruning
    and search too: once it is back on, its first collections walk every object made since,
    seconds for a task of a million operators)."""
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if gc_was_enabled:
            gc.enable()


def clear_caches() -> None:
    """Forget the join plans memoised across problems (they depend only on a domain's
    schemas; a benchmark of cold starts calls this)."""
    clear_plan_cache()


__all__ = ["EAGER_MASKS", "MAX_DNF", "GroundingStats", "clear_caches", "collector_paused",
           "ground", "prune_irrelevant"]
