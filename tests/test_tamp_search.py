"""The TAMP search on a scripted verifier: pruning, completeness, termination, statistics."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from afp_pddl.pddl.checks import load
from afp_pddl.planning.grounding import ground
from afp_pddl.planning.search.engine import SearchStatus
from afp_pddl.tamp.predictors import NonePredictor
from afp_pddl.tamp.sampling_rounds import round_seed
from afp_pddl.tamp.search import TampConfig, plan_tamp
from afp_pddl.tamp.search_result import Verdict

DOMAINS = Path(__file__).resolve().parents[1] / "domains" / "pick-place"


def _task(name: str):
    d, p = load(DOMAINS / "domain.pddl", DOMAINS / f"{name}.pddl")
    return ground(d, p)


class ScriptedVerifier:
    """Rejects any plan containing a step whose label matches a rule; records every call."""

    def __init__(self, infeasible):
        self.infeasible = infeasible  # predicate on an operator label
        self.calls: list[list[str]] = []

    def verify(self, plan):
        labels = [op.label for op in plan]
        self.calls.append(labels)
        for k, lab in enumerate(labels):
            if self.infeasible(lab):
                return Verdict(False, k, "no_ik", lab, motion_calls=k + 1, infeasible_motions=1)
        return Verdict(True, motion_calls=len(plan))


class FavourPredictor(NonePredictor):
    """A predictor that gives p = 0.9 to labels containing `word` and 0.1 to the others."""

    def __init__(self, word):
        super().__init__()
        self.word = word

    def predict(self, state, ops):
        return np.array([0.9 if self.word in op.label else 0.1 for op in ops])


def test_feasible_plan_found_directly():
    task = _task("reorder-2")
    ver = ScriptedVerifier(lambda lab: False)
    res = plan_tamp(task, NonePredictor(), ver, TampConfig(seed=0))
    assert res.solved
    assert len(res.plan) == 4  # pick, place, pick, place
    assert res.stats.infeasible_task_plans == 0
    assert len(ver.calls) == 1
    # the plan reaches the goal symbolically
    state = task.init
    for op in res.plan:
        assert op.is_applicable(state)
        state = task.apply(state, op)
    assert task.is_goal(state)


def test_pruned_subtree_never_verified_again_and_feasible_plan_found():
    task = _task("reorder-2")
    # Any top grasp is infeasible: a plan using one fails at that step.
    ver = ScriptedVerifier(lambda lab: "top-" in lab)
    res = plan_tamp(task, FavourPredictor("top-"), ver, TampConfig(seed=1))
    assert res.solved
    assert all("top-" not in op.label for op in res.plan)
    assert res.stats.infeasible_task_plans == len(ver.calls) - 1 >= 1
    # After a failure at step k, no later plan starts with the same k+1 steps.
    for i, failed in enumerate(ver.calls[:-1]):
        k = next(j for j, lab in enumerate(failed) if "top-" in lab)
        prefix = failed[: k + 1]
        for later in ver.calls[i + 1:]:
            assert later[: k + 1] != prefix


def test_only_infeasible_plans_ends_with_no_plan():
    task = _task("swap-2")
    # Nothing can ever be placed at the goal pose of red: every plan fails.
    ver = ScriptedVerifier(lambda lab: lab.startswith("(place red") and "table-front" in lab)
    res = plan_tamp(task, NonePredictor(), ver, TampConfig(seed=0, time_limit=120))
    assert res.status is SearchStatus.UNSOLVABLE
    assert res.plan is None
    assert res.stats.infeasible_task_plans == len(ver.calls) >= 1


def test_same_seed_same_search():
    task = _task("reorder-2")
    runs = []
    for _ in range(2):
        ver = ScriptedVerifier(lambda lab: "front" in lab)
        res = plan_tamp(task, NonePredictor(), ver, TampConfig(seed=7))
        runs.append(([op.label for op in res.plan], ver.calls, res.stats.expanded_nodes))
    assert runs[0] == runs[1]


def test_prediction_orders_children():
    """With a good predictor the first task plan avoids what it predicts infeasible."""
    task = _task("reorder-2")
    ver = ScriptedVerifier(lambda lab: "top-" in lab)
    res = plan_tamp(task, FavourPredictor("right"), ver, TampConfig(seed=3))
    assert res.solved and res.stats.infeasible_task_plans == 0


@pytest.mark.parametrize("w_goal", [2.0, 3.0])
def test_weights_change_nothing_about_correctness(w_goal):
    task = _task("swap-2")
    ver = ScriptedVerifier(lambda lab: False)
    res = plan_tamp(task, NonePredictor(), ver, TampConfig(seed=0, w_goal=w_goal))
    assert res.solved and len(res.plan) == 6  # swap needs a spare pose: 3 pick/place pairs


class FailureMemoryStub:
    """Suspects a failed action everywhere: the simplest failure model."""

    def __init__(self):
        self.failed: set[int] = set()

    def record(self, state, op, verdict):
        self.failed.add(op.index)

    def adjust(self, state, ops, probs):
        return np.array([min(p, 1e-3) if op.index in self.failed else p
                         for op, p in zip(ops, probs, strict=True)])

    def impossible(self, op):
        return False

    def impossible_after(self, prev, op):
        return False


def test_remembered_failures_save_task_plans_and_keep_the_answer():
    task = _task("reorder-2")
    counts = []
    for remember in (False, True):
        ver = ScriptedVerifier(lambda lab: "top-" in lab or "rear" in lab)
        res = plan_tamp(task, FavourPredictor("top-"), ver,
                        TampConfig(seed=2, thresholds=(0.5, 0.0)),
                        failures=FailureMemoryStub() if remember else None)
        assert res.solved
        assert all("top-" not in op.label and "rear" not in op.label for op in res.plan)
        counts.append(res.stats.infeasible_task_plans)
    assert counts[1] <= counts[0]


def test_time_limit_reported():
    task = _task("swap-2")
    ver = ScriptedVerifier(lambda lab: lab.startswith("(place red") and "table-front" in lab)
    res = plan_tamp(task, NonePredictor(), ver, TampConfig(seed=0, time_limit=0.0))
    assert res.status is SearchStatus.TIME_LIMIT


def _needs_regrasp(lab: str) -> bool:
    """Side grasps fail at the start poses and top grasps at the goal shelves: every box needs
    a detour (put down with the top grasp, picked again from the side)."""
    side = "top-" not in lab
    return ((lab.startswith("(pick") and side and ("a-low-1" in lab or "a-up-1" in lab))
            or (lab.startswith("(place") and not side and " b-" in lab))


class ExactPredictor(NonePredictor):
    """p = 0 for what the verifier will reject, 1 otherwise (or the reverse: a useless one)."""

    def __init__(self, infeasible, invert: bool = False):
        super().__init__()
        self.infeasible, self.invert = infeasible, invert

    def predict(self, state, ops):
        return np.array([float(self.infeasible(op.label) == self.invert) for op in ops])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_feasibility_weight_puts_predicted_infeasible_plans_behind_detours(seed):
    """With p only breaking ties (weight 0, the paper's rule) the cheaper direct plans through
    actions predicted infeasible come before the detours; with a weight fewer of them do."""
    task = _task("reorder-2")
    counts = {}
    for weight in (0.0, 0.3):
        ver = ScriptedVerifier(_needs_regrasp)
        res = plan_tamp(task, ExactPredictor(_needs_regrasp), ver,
                        TampConfig(seed=seed, feasibility_weight=weight))
        assert res.solved and len(res.plan) >= 8  # a detour for each box
        assert not any(_needs_regrasp(op.label) for op in res.plan)
        counts[weight] = res.stats.infeasible_task_plans
    assert counts[0.3] < counts[0.0]


def test_feasibility_weight_never_drops_an_action():
    """A predictor that is always wrong only delays the feasible plan: it is still found."""
    task = _task("reorder-2")
    ver = ScriptedVerifier(_needs_regrasp)
    res = plan_tamp(task, ExactPredictor(_needs_regrasp, invert=True), ver,
                    TampConfig(seed=0, feasibility_weight=2.0, time_limit=120))
    assert res.solved
    assert not any(_needs_regrasp(op.label) for op in res.plan)
    assert res.stats.infeasible_task_plans >= 1


def test_negative_feasibility_weight_rejected():
    with pytest.raises(ValueError, match="feasibility_weight"):
        TampConfig(feasibility_weight=-1.0)


def test_thresholds_first_plan_with_believed_actions_and_stay_complete():
    task = _task("reorder-2")
    # every action predicted feasible is a top grasp: the first level holds only those
    ver = ScriptedVerifier(lambda lab: False)
    res = plan_tamp(task, FavourPredictor("top-"), ver, TampConfig(seed=0, thresholds=(0.5, 0.0)))
    assert res.solved and all("top-" in op.label for op in res.plan)
    assert res.stats.threshold == 0.5 and res.stats.deferred_nodes > 0
    # ... and when every such plan is infeasible, the threshold drops and a plan is found
    ver = ScriptedVerifier(lambda lab: "top-" in lab)
    res = plan_tamp(task, FavourPredictor("top-"), ver, TampConfig(seed=0, thresholds=(0.5, 0.0)))
    assert res.solved and all("top-" not in op.label for op in res.plan)
    assert res.stats.threshold == 0.0
    assert res.stats.failure_reasons == {"no_ik": res.stats.infeasible_task_plans}


def test_a_level_whose_goals_were_rejected_gives_way_to_the_next():
    """The first level (top grasps only) reaches goals early, all rejected (every one picks
    red from above), then has thousands of states left without a goal: it gives way once it
    has expanded its share since its last goal, and the next level solves it."""
    task = _task("swap-5")
    ver = ScriptedVerifier(lambda lab: "pick red top" in lab)
    res = plan_tamp(task, FavourPredictor("top-"), ver,
                    TampConfig(seed=0, thresholds=(0.5, 0.0), heuristic="ff", w_goal=2.0,
                               node_limit=2000))
    assert res.solved and res.stats.threshold == 0.0
    assert not any("pick red top" in op.label for op in res.plan)


def test_the_last_level_weight_is_the_feasibility_weight_from_the_last_level_on():
    """With one threshold level (the last from the start), `last_level_weight` searches as
    `feasibility_weight` does, and puts predicted infeasible plans behind the detours."""
    task = _task("reorder-2")
    runs = {}
    for name, cfg in (("none", {}), ("last", {"last_level_weight": 0.3}),
                      ("weight", {"feasibility_weight": 0.3})):
        ver = ScriptedVerifier(_needs_regrasp)
        res = plan_tamp(task, ExactPredictor(_needs_regrasp), ver,
                        TampConfig(seed=1, thresholds=(0.0,), **cfg))
        assert res.solved
        runs[name] = (res.stats.infeasible_task_plans, [op.label for op in res.plan])
    assert runs["last"] == runs["weight"]
    assert runs["last"][0] < runs["none"][0]


def test_the_last_level_weight_keeps_the_search_complete():
    """The first level's goals are all rejected and it gives way; at the last level every
    queued key is computed again with the weight, and the search still finds the plan."""
    task = _task("swap-5")
    ver = ScriptedVerifier(lambda lab: "pick red top" in lab)
    res = plan_tamp(task, FavourPredictor("top-"), ver,
                    TampConfig(seed=0, thresholds=(0.5, 0.0), heuristic="ff", w_goal=2.0,
                               node_limit=3000, last_level_weight=1.0))
    assert res.solved and res.stats.threshold == 0.0
    assert not any("pick red top" in op.label for op in res.plan)


def test_a_level_budget_grows_with_the_initial_goal_distance():
    """`level_per_step`: a level's budget is at least that many expansions per step of the
    initial state's goal distance, so on a long problem a level is not cut short before the
    search could reach its goals. The same search as above with a budget far beyond its node
    limit never leaves the first level; with the default it does, and solves the task."""
    task = _task("swap-5")
    ver = ScriptedVerifier(lambda lab: "pick red top" in lab)
    cfg = {"seed": 0, "thresholds": (0.5, 0.0), "heuristic": "ff", "w_goal": 2.0,
           "node_limit": 1500}
    short = plan_tamp(task, FavourPredictor("top-"), ver, TampConfig(**cfg))
    assert short.solved and short.stats.threshold == 0.0
    wide = plan_tamp(task, FavourPredictor("top-"), ScriptedVerifier(lambda lab: "pick red top"
                                                                     in lab),
                     TampConfig(**cfg, level_per_step=1000.0))
    assert wide.status is SearchStatus.NODE_LIMIT and wide.stats.threshold == 0.5
    assert wide.stats.expanded_nodes == 1500


class DoubtPredictor(NonePredictor):
    """p = `low` for labels containing `word` (a false negative when those are the feasible
    ones), 0.9 for the others."""

    def __init__(self, word, low=0.01):
        super().__init__()
        self.word, self.low = word, low

    def predict(self, state, ops):
        return np.array([self.low if self.word in op.label else 0.9 for op in ops])


def test_local_levels_reach_a_false_negative_where_the_search_met_it():
    """Red can only be picked from the front, which the predictor calls infeasible: with local
    levels each rejected pick of red lowers the threshold of the node it was taken from, so
    the front pick joins the queue there, and the plan is found with the search-wide threshold
    still at its first level; without, the search first exhausts its levels elsewhere."""
    task = _task("reorder-2")
    got = {}
    for local in (False, True):
        ver = ScriptedVerifier(lambda lab: "pick red" in lab and "front" not in lab)
        got[local] = plan_tamp(task, DoubtPredictor("pick red front"), ver,
                               TampConfig(seed=0, thresholds=(0.5, 0.05, 0.005, 0.0),
                                          heuristic="ff", w_goal=2.0, local_levels=local))
    local, plain = got[True], got[False]
    assert local.solved and plain.solved
    assert any("pick red front" in op.label for op in local.plan)
    assert local.stats.threshold == 0.5 and plain.stats.threshold == 0.005
    assert local.stats.infeasible_task_plans < plain.stats.infeasible_task_plans
    assert local.stats.expanded_nodes < plain.stats.expanded_nodes


def test_local_levels_stop_above_the_last_level():
    """A node's own threshold drops at most to the last one above 0: what only the last
    level admits (p below every other threshold, like the failure memory's suspects) waits for
    the search-wide level, and the search still finds the plan through it."""
    task = _task("reorder-2")
    ver = ScriptedVerifier(lambda lab: "pick red" in lab and "front" not in lab)
    res = plan_tamp(task, DoubtPredictor("pick red front", low=0.001), ver,
                    TampConfig(seed=0, thresholds=(0.5, 0.05, 0.005, 0.0), heuristic="ff",
                               w_goal=2.0, local_levels=True))
    assert res.solved and any("pick red front" in op.label for op in res.plan)
    assert res.stats.threshold == 0.0


@pytest.mark.parametrize("bad", [(), (0.5,), (0.1, 0.5, 0.0), (1.5, 0.0)])
def test_bad_thresholds_are_refused(bad):
    with pytest.raises(ValueError):
        TampConfig(thresholds=bad)


class LabelPredictor(NonePredictor):
    """A deterministic p per operator label (a hash), counting the operators it is asked about."""

    def predict(self, state, ops):
        self.stats.queries += len(ops)
        return np.array([(sum(map(ord, op.label)) % 97 + 1) / 98 for op in ops])


@pytest.mark.parametrize("name,rule", [("reorder-2", "front"), ("swap-2", "rear"),
                                       ("unpack-2", "top-")])
def test_lazy_prediction_keeps_the_search_and_asks_fewer_predictions(name, rule):
    """Predicting a node's children only when the queue reaches their cost gives the same
    plans, rejected plans and expansions as predicting them all at the expansion (p only
    orders children of equal cost, so the search asks as soon as it would compare them), with
    fewer predictions; with thresholds too."""
    task = _task(name)
    for thresholds in ((0.0,), (0.5, 0.05, 0.0)):
        got = []
        for lazy in (False, True):
            ver, pred = ScriptedVerifier(lambda lab: rule in lab), LabelPredictor()
            res = plan_tamp(task, pred, ver, TampConfig(seed=4, thresholds=thresholds,
                                                        lazy=lazy))
            got.append((res.status, [op.label for op in res.plan or []], ver.calls,
                        res.stats.expanded_nodes, pred.stats.queries))
        (eager, lazy_) = got
        assert eager[:4] == lazy_[:4] and eager[0] is SearchStatus.SOLVED
        assert lazy_[4] < eager[4]


BLOCKED = """(define (problem blocked-1)
  (:domain pick-place)
  (:objects red gray - box  p1 p2 p3 - pose)
  (:init (handempty) (at red p1) (at gray p2))
  (:goal (and (at red p2))))
"""


def test_relaxed_plan_length_sees_blockers_and_picks():
    """The compiled h_FF counts the pick of a box that blocks a goal pose, which no goal atom
    names, and counts a pick of a misplaced box as progress; the goal count sees neither."""
    from afp_pddl.tamp.goal_distance import GoalCount, make_goal_distance

    d, p = load(DOMAINS / "domain.pddl", DOMAINS / "reorder-2.pddl")
    task = ground(d, p)
    h = make_goal_distance("ff", task)
    assert h(task.init) == 2 * GoalCount(task)(task.init) == 4
    pick = next(op for op in task.applicable(task.init) if op.name == "pick")
    assert h(task.apply(task.init, pick)) == 3
    with pytest.raises(ValueError, match="unknown goal distance"):
        make_goal_distance("lmcut", task)


def test_relaxed_plan_length_counts_a_blocker(tmp_path):
    problem = tmp_path / "blocked-1.pddl"
    problem.write_text(BLOCKED)
    task = ground(*load(DOMAINS / "domain.pddl", problem))
    from afp_pddl.tamp.goal_distance import make_goal_distance

    h = make_goal_distance("ff", task)
    assert task.unsatisfied_goals(task.init) == 1
    assert h(task.init) == 3  # pick gray (frees p2), pick red, place red at p2
    res = plan_tamp(task, NonePredictor(), ScriptedVerifier(lambda lab: False),
                    TampConfig(seed=0, heuristic="ff", w_goal=1.0))
    assert res.solved and len(res.plan) == 4


@pytest.mark.parametrize("depth_ties", [False, True])
@pytest.mark.parametrize("name,rule", [("swap-2", "(place red top-x table-front)"),
                                       ("reorder-2", "top-")])
def test_relaxed_plan_cost_keeps_the_search_complete_and_lazy_exact(name, rule, depth_ties):
    """With h_FF in the cost the search still finds a plan around verified failures, and lazy
    prediction still gives the eager search's plans, rejected plans and expansions."""
    task = _task(name)
    got = []
    for lazy in (False, True):
        ver, pred = ScriptedVerifier(lambda lab: rule in lab), LabelPredictor()
        res = plan_tamp(task, pred, ver, TampConfig(
            seed=2, thresholds=(0.5, 0.05, 0.0), lazy=lazy, heuristic="ff", w_goal=1.0,
            depth_ties=depth_ties))
        assert res.solved and all(rule not in op.label for op in res.plan)
        got.append(([op.label for op in res.plan], ver.calls, res.stats.expanded_nodes))
    assert got[0] == got[1]


def test_a_local_drop_admits_only_other_ways_to_take_the_failed_step():
    """Among a node's children, the ones a rejected plan's local drop lets in are the failed
    step's variants: the same action with one argument changed, i.e. another grasp type of the
    same box's pick (another pose of the held box's place), not another box's step."""
    from afp_pddl.tamp.search import _variant

    task = _task("reorder-2")
    siblings = list(task.applicable(task.init))
    failed = next(op for op in siblings if op.label.startswith("(pick red top-x"))
    variants = {op.label for op in siblings if _variant(op, failed)}
    assert variants == {op.label for op in siblings
                        if op.args[0] == "red" and op is not failed}
    assert len(variants) == 5
    held = task.apply(task.init, failed)
    places = list(task.applicable(held))
    assert all(_variant(op, places[0]) for op in places[1:])


class CollidingVerifier(ScriptedVerifier):
    """`ScriptedVerifier` whose rejections are collisions of the robot part `part` with a box."""

    def __init__(self, infeasible, part):
        super().__init__(infeasible)
        self.part = part

    def verify(self, plan):
        from geometry.world import Collision

        v = super().verify(plan)
        if not v.ok:
            v.reason, v.collision = "grasp_collision", Collision(self.part, "green", -0.01)
        return v


def test_only_a_failure_another_grasp_could_avoid_lowers_a_local_level():
    """A rejected step whose hand (or fingers) met something lowers its node's threshold, so
    the predictor's false negative, the one grasp that works, is reached there; one whose arm
    link met something does not (an arm collision at a pose is shared by the step's other
    grasp types and poses more often than not), and the false negative waits for the
    search-wide level."""
    task = _task("reorder-2")
    got = {}
    for part in ("panda_hand", "panda_link6"):
        ver = CollidingVerifier(lambda lab: "pick red" in lab and "front" not in lab, part)
        got[part] = plan_tamp(task, DoubtPredictor("pick red front"), ver,
                              TampConfig(seed=0, thresholds=(0.5, 0.05, 0.005, 0.0),
                                         heuristic="ff", w_goal=2.0, local_levels=True))
    hand, arm = got["panda_hand"], got["panda_link6"]
    assert hand.solved and arm.solved
    assert hand.stats.threshold == 0.5 and arm.stats.threshold == 0.005


class DroppingMemory(FailureMemoryStub):
    """Takes every failure as proof that no state makes the step feasible."""

    def impossible(self, op):
        return op.index in self.failed


def test_a_step_no_state_makes_feasible_is_dropped_and_a_dead_goal_ends_the_search():
    task = _task("swap-2")

    def doomed(lab):
        return lab.startswith("(place red") and "table-front" in lab

    doomed_ops = {op.label for op in task.operators if doomed(op.label)}
    cfg = TampConfig(seed=0, time_limit=120, heuristic="ff", w_goal=2.0)
    ver = ScriptedVerifier(doomed)
    res = plan_tamp(task, NonePredictor(), ver, cfg, failures=DroppingMemory())
    assert res.status is SearchStatus.UNSOLVABLE
    failed = [op.label for op in res.failed_steps]
    # each doomed place fails once, then no plan takes it; with all gone the goal is dead
    assert sorted(failed) == sorted(set(failed)) and set(failed) == doomed_ops
    assert res.stats.dropped_steps == len(doomed_ops)
    kept = plan_tamp(task, NonePredictor(), ScriptedVerifier(doomed), cfg,
                     failures=FailureMemoryStub())
    assert kept.status is SearchStatus.UNSOLVABLE
    assert kept.stats.infeasible_task_plans > res.stats.infeasible_task_plans


class TwoWordPredictor(NonePredictor):
    """p = 0.9 for labels with any of `words`, 0.1 for the others."""

    def __init__(self, *words):
        super().__init__()
        self.words = words

    def predict(self, state, ops):
        return np.array([0.9 if any(w in op.label for w in self.words) else 0.1 for op in ops])


@pytest.mark.parametrize("after", [1, 2])
def test_a_level_gives_way_after_its_share_of_rejected_plans(after):
    """The predictor believes in top and front grasps, and every plan with one fails: the
    first level's plans are all believed ones; it gives way after `after` rejections."""
    task = _task("swap-2")

    def believed(lab):
        return "top-" in lab or "front" in lab

    runs = {}
    for m in (0, after):
        ver = ScriptedVerifier(believed)
        plan_tamp(task, TwoWordPredictor("top-", "front"), ver,
                  TampConfig(seed=1, thresholds=(0.5, 0.0), level_rejections=m,
                             heuristic="ff", w_goal=2.0))
        runs[m] = [all(believed(lab) for lab in call) for call in ver.calls]
    assert runs[0][:after + 1] == [True] * (after + 1)  # without the rule: believed plans
    assert runs[after][:after] == [True] * after and not runs[after][after]


def test_the_last_level_can_skip_prediction():
    """`last_level_prediction=False`: children made once every action is admitted get p = 1
    without asking the predictor; the search stays complete."""
    task = _task("swap-2")

    class Counting(TwoWordPredictor):
        calls = 0

        def predict(self, state, ops):
            Counting.calls += 1
            return super().predict(state, ops)

    res = {}
    for flag in (True, False):
        Counting.calls = 0
        ver = ScriptedVerifier(lambda lab: "top-" in lab)
        r = plan_tamp(task, Counting("top-"), ver,
                      TampConfig(seed=1, thresholds=(0.5, 0.0), last_level_prediction=flag,
                                 heuristic="ff", w_goal=2.0))
        res[flag] = (r.solved, Counting.calls, r.stats.threshold)
    assert res[True][0] and res[False][0]
    assert res[True][2] == res[False][2] == 0.0  # both reached the last level
    assert res[False][1] < res[True][1]


class FlakyVerifier(ScriptedVerifier):
    """Rejects the steps matching a rule until reseeded a given number of times: a feasible
    step whose first draws missed (`reseed` is the sampling round's new seed)."""

    def __init__(self, infeasible, misses: int):
        super().__init__(infeasible)
        self.misses = misses
        self.seeds: list[int] = []

    def reseed(self, seed):
        self.seeds.append(seed)

    def verify(self, plan):
        if len(self.seeds) >= self.misses:
            self.infeasible = lambda lab: False
        return super().verify(plan)


def _flaky_rule(lab: str) -> bool:
    return lab.startswith("(place") and "table-front" not in lab


def test_a_step_whose_draws_missed_is_found_in_a_later_sampling_round():
    """Every plan is rejected in the first search (its steps' draws missed); with one round the
    run ends "no plan", with two the search runs again with new draws and finds the plan."""
    task = _task("reorder-2")
    one = plan_tamp(task, NonePredictor(), FlakyVerifier(_flaky_rule, 1), TampConfig(seed=0))
    assert one.status is SearchStatus.UNSOLVABLE and one.stats.rounds == 1
    ver = FlakyVerifier(_flaky_rule, 1)
    two = plan_tamp(task, NonePredictor(), ver, TampConfig(seed=0, rounds=2))
    assert two.solved and two.stats.rounds == 2
    assert ver.seeds == [round_seed(0, 1)] and round_seed(0, 1) != 0
    # both rounds' work is counted: the first round's rejections and the second's
    first = one.stats.infeasible_task_plans
    assert two.stats.infeasible_task_plans == len(two.rejected) >= first > 0
    assert two.stats.expanded_nodes > one.stats.expanded_nodes
    assert sum(two.stats.failure_reasons.values()) == len(two.rejected)


def test_sampling_rounds_end_a_problem_without_a_plan():
    """A step that fails in every round: the run says "no plan" after `rounds` searches."""
    task = _task("reorder-2")
    ver = FlakyVerifier(_flaky_rule, misses=10**6)
    res = plan_tamp(task, NonePredictor(), ver, TampConfig(seed=0, rounds=3))
    assert res.status is SearchStatus.UNSOLVABLE and res.stats.rounds == 3
    assert len(ver.seeds) == 2 and len(set(ver.seeds)) == 2


class ProvenFailures:
    """A failure model for which every failing step is shown impossible (dropped)."""

    def record(self, state, op, verdict):
        pass

    def adjust(self, state, ops, probs):
        return probs

    def impossible(self, op):
        return True

    def impossible_after(self, prev, op):
        return False


def test_no_second_round_when_every_rejection_was_proof():
    """Rejected plans whose failing steps were all dropped as impossible prove the answer: one
    search, no new draws."""
    task = _task("reorder-2")
    ver = FlakyVerifier(_flaky_rule, misses=1)
    res = plan_tamp(task, NonePredictor(), ver, TampConfig(seed=0, rounds=3),
                    failures=ProvenFailures())
    assert res.status is SearchStatus.UNSOLVABLE and res.stats.rounds == 1
    assert ver.seeds == [] and res.stats.dropped_steps >= 1


def test_rounds_must_be_positive():
    with pytest.raises(ValueError, match="rounds"):
        TampConfig(rounds=0)


def test_the_node_limit_counts_every_rounds_expansions():
    task = _task("reorder-2")
    one = plan_tamp(task, NonePredictor(), FlakyVerifier(_flaky_rule, 10**6), TampConfig(seed=0))
    limit = one.stats.expanded_nodes + 5   # room for the first round and 5 more expansions
    res = plan_tamp(task, NonePredictor(), FlakyVerifier(_flaky_rule, 10**6),
                    TampConfig(seed=0, rounds=3, node_limit=limit))
    assert res.status is SearchStatus.NODE_LIMIT and res.stats.rounds == 2
    assert res.stats.expanded_nodes == limit


def test_later_rounds_can_start_at_the_last_threshold_level():
    """With `later_rounds_last_level` the second round admits every action at once: it defers
    none, where a second round from the first level defers as many as the first round."""
    task = _task("reorder-2")
    deferred = {}
    for last in (False, True):
        res = plan_tamp(task, FavourPredictor("top-"), FlakyVerifier(_flaky_rule, 10**6),
                        TampConfig(seed=0, thresholds=(0.5, 0.0), rounds=2,
                                   later_rounds_last_level=last))
        assert res.status is SearchStatus.UNSOLVABLE and res.stats.rounds == 2
        deferred[last] = res.stats.deferred_nodes
    one = plan_tamp(task, FavourPredictor("top-"), FlakyVerifier(_flaky_rule, 10**6),
                    TampConfig(seed=0, thresholds=(0.5, 0.0)))
    assert deferred[True] == one.stats.deferred_nodes > 0
    assert deferred[False] > deferred[True]
