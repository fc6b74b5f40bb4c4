"""Search engine and heuristics: A* with admissible heuristics finds INDEX.md's optimal costs,
GBFS finds valid plans, the engine's limits and goal hook (reject + prune subtree) behave."""

from __future__ import annotations

import math

import pytest
from pddl_corpus import PROBLEMS

from afp_pddl.pddl import load, parse_domain, parse_problem
from afp_pddl.planning.grounding import ground
from afp_pddl.planning.heuristics import HFF, BlindHeuristic, HAdd, HMax, LMCut
from afp_pddl.planning.planner import solve_task
from afp_pddl.planning.search import BestFirstSearch, SearchStatus, astar, gbfs

FAST = {"blocks/probBLOCKS-4-1.pddl", "blocks/probBLOCKS-4-2.pddl", "blocks/probBLOCKS-5-2.pddl",
        "briefcaseworld/pfile1.pddl", "briefcaseworld/pfile2.pddl", "briefcaseworld/pfile3.pddl",
        "depot/pfile1.pddl", "gripper/prob01.pddl", "gripper/prob02.pddl", "rovers/p01.pddl",
        "rovers/p02.pddl", "storage/p01.pddl", "storage/p02.pddl", "storage/p03.pddl",
        "miconic-simpleadl/s1-0.pddl", "miconic-simpleadl/s1-1.pddl",
        "miconic-simpleadl/s1-2.pddl", "miconic-fulladl/f1-0.pddl", "miconic-fulladl/f1-1.pddl",
        "miconic-fulladl/f1-2.pddl", "gripper/prob03.pddl", "trucks/p01.pddl",
        "logistics00/problogistics-4-2.pddl",
        "elevators-opt08-strips/p01.pddl"}  # action costs from static functions: cost 42
SLOW = {"depot/pfile2.pddl", "rovers/p03.pddl", "trucks/p02.pddl",
        "logistics00/problogistics-4-0.pddl", "logistics00/problogistics-4-1.pddl"}
BY_ID = {p.id: p for p in PROBLEMS}


def _task(pid: str):
    p = BY_ID[pid]
    return p, ground(*load(p.domain, p.problem))


def _replay(task, plan) -> int:
    state = task.init
    for op in plan:
        assert op.is_applicable(state), f"{op.label} not applicable"
        state = task.apply(state, op)
    assert task.is_goal(state)
    return state


@pytest.mark.parametrize("pid", sorted(FAST))
def test_astar_hmax_finds_index_optimal_cost(pid):
    p, task = _task(pid)
    result = solve_task(task, "astar-hmax", time_limit=30)
    assert result.status is SearchStatus.SOLVED
    assert result.cost == p.optimal
    _replay(task, result.plan)


@pytest.mark.slow
@pytest.mark.parametrize("pid", sorted(SLOW))
def test_astar_hmax_finds_index_optimal_cost_slow(pid):
    p, task = _task(pid)
    result = solve_task(task, "astar-hmax", time_limit=120)
    assert result.status is SearchStatus.SOLVED
    assert result.cost == p.optimal
    _replay(task, result.plan)


@pytest.mark.parametrize("pid", ["blocks/probBLOCKS-5-2.pddl", "gripper/prob01.pddl",
                                 "briefcaseworld/pfile3.pddl", "miconic-fulladl/f1-0.pddl"])
def test_astar_lmcut_and_blind_optimal(pid):
    p, task = _task(pid)
    for name in ("astar-lmcut", "astar-blind"):
        result = solve_task(task, name, time_limit=30)
        assert result.status is SearchStatus.SOLVED and result.cost == p.optimal, name


@pytest.mark.parametrize("pid", sorted(FAST))
def test_admissible_heuristics_bound_the_optimal_cost(pid):
    p, task = _task(pid)
    hmax, lmcut, blind = HMax(task)(task.init), LMCut(task)(task.init), BlindHeuristic(task)(
        task.init)
    assert blind <= hmax <= lmcut <= p.optimal
    assert HFF(task)(task.init) >= hmax  # a relaxed plan costs at least h_max


def test_heuristics_are_zero_on_goal_and_infinite_on_dead_ends():
    domain = parse_domain("""(define (domain d) (:requirements :strips)
      (:predicates (p) (q) (g))
      (:action a :parameters () :precondition (p) :effect (and (g) (not (p))))
      (:action b :parameters () :precondition (q) :effect (p)))""")
    task = ground(domain, parse_problem(
        "(define (problem x) (:domain d) (:init (p)) (:goal (g)))"))
    (a,) = [op for op in task.operators if op.name == "a"]
    goal_state = task.apply(task.init, a)
    for h in (HMax(task), HAdd(task), HFF(task), LMCut(task), BlindHeuristic(task)):
        assert h(goal_state) == 0
        assert h(task.init) == 1
        assert h(0) == math.inf or isinstance(h, BlindHeuristic)  # nothing true: unreachable


@pytest.mark.parametrize("preferred,lazy", [(False, False), (True, False), (True, True)])
def test_gbfs_variants_find_valid_plans(preferred, lazy):
    for pid in ("depot/pfile3.pddl", "trucks/p03.pddl", "elevators-opt08-strips/p01.pddl"):
        _, task = _task(pid)
        result = gbfs(task, HFF(task), preferred=preferred, lazy=lazy, time_limit=30)
        assert result.solved
        _replay(task, result.plan)
        assert result.cost == task.plan_cost(result.plan)


def test_unsolvable_problem_exhausts_the_search():
    domain = parse_domain("""(define (domain d) (:requirements :strips :negative-preconditions)
      (:predicates (p) (q) (g))
      (:action a :parameters () :precondition (and (p) (not (q))) :effect (q))
      (:action b :parameters () :precondition (and (q) (not (p))) :effect (g)))""")
    task = ground(domain, parse_problem(
        "(define (problem x) (:domain d) (:init (p)) (:goal (g)))"))
    for result in (astar(task, BlindHeuristic(task)), gbfs(task, HFF(task))):
        assert result.status is SearchStatus.UNSOLVABLE and result.plan is None


def _depth_priority(task):
    """The TAMP search's symbolic part: plan depth plus unsatisfied goal atoms."""
    return lambda node: (node.depth + task.unsatisfied_goals(node.state),)


def test_node_and_time_limits():
    _, task = _task("gripper/prob02.pddl")
    r = astar(task, BlindHeuristic(task), node_limit=10)
    assert r.status is SearchStatus.NODE_LIMIT and r.stats.expanded == 10
    r = BestFirstSearch(task, _depth_priority(task), duplicate_detection=False,
                        time_limit=0.05).run()
    assert r.status is SearchStatus.TIME_LIMIT
    assert 0.05 <= r.stats.time < 2


@pytest.mark.parametrize("pid", ["trucks/p01.pddl", "logistics00/problogistics-4-2.pddl",
                                 "briefcaseworld/pfile3.pddl", "miconic-fulladl/f1-0.pddl",
                                 "rovers/p03.pddl"])
def test_relevance_pruning_keeps_the_optimal_cost(pid):
    from afp_pddl.planning.grounding import prune_irrelevant
    p, task = _task(pid)
    pruned = prune_irrelevant(task)
    assert len(pruned.operators) <= len(task.operators)
    # the huge-task variant agrees
    from afp_pddl.planning.grounding.relevance import _prune_irrelevant_sets
    assert [op.label for op in _prune_irrelevant_sets(task).operators] == \
        [op.label for op in pruned.operators]
    assert [op.index for op in pruned.operators] == list(range(len(pruned.operators)))
    result = solve_task(pruned, "astar-lmcut" if "logistics" in pid else "astar-hmax",
                        time_limit=60)
    assert result.solved and result.cost == p.optimal
    _replay(pruned, result.plan)


def test_relevance_pruning_drops_exactly_the_useless_operators():
    domain = parse_domain("""(define (domain d) (:requirements :strips :negative-preconditions
                                                        :conditional-effects)
      (:predicates (a) (b) (c) (g) (x) (y))
      (:action want :parameters () :precondition (a) :effect (g))
      (:action give-a :parameters () :precondition (b) :effect (a))
      (:action noise :parameters () :precondition (b) :effect (c))
      (:action block :parameters () :precondition (a) :effect (x))
      (:action cond :parameters () :precondition (b) :effect (when (not (y)) (g)))
      (:action set-y :parameters () :precondition (b) :effect (y)))""")
    problem = parse_problem("(define (problem p) (:domain d) (:init (b)) (:goal (g)))")
    from afp_pddl.planning.grounding import prune_irrelevant
    kept = {op.name for op in prune_irrelevant(ground(domain, problem)).operators}
    # set-y matters: it switches off cond's conditional effect (an effect condition counts
    # both ways); noise and block add facts nothing needs
    assert kept == {"want", "give-a", "cond", "set-y"}
