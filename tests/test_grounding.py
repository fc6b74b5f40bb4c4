"""Normalisation and grounding: every corpus problem grounds; counts agree with Fast Downward
where no invariant reasoning is involved; ADL constructs (negation, equality, disjunction,
quantifiers, conditional effects, either, action costs) ground to the right operators."""

from __future__ import annotations

import itertools
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pddl_corpus import PROBLEMS

from afp_pddl.errors import PDDLError
from afp_pddl.pddl import check_problem, load, parse_domain, parse_problem
from afp_pddl.planning.grounding import ground
from afp_pddl.planning.grounding.strips_batches import StripsSchema
from afp_pddl.planning.normalize import fluent_predicates
from afp_pddl.planning.task import Operator, bits

# Fast Downward prunes further with mutex invariants (e.g. blocks' (stack a a) needs (holding a)
# and (clear a), which FD's invariant synthesis knows to be mutex) and with goal relevance
# (rovers); we do neither, so there we only require a superset.
EXACT_FD_OPS = {"gripper", "elevators-opt08-strips", "trucks", "childsnack-opt14-strips",
                "storage", "briefcaseworld", "miconic-simpleadl"}


def _ground(p):
    domain, problem = load(p.domain, p.problem)
    return domain, problem, ground(domain, problem)


@pytest.mark.parametrize("p", PROBLEMS, ids=lambda p: p.id)
def test_corpus_problem_grounds(p):
    domain, _problem, task = _ground(p)
    assert task.operators and task.facts
    assert len(task.goals) >= 1
    if p.domain_name in EXACT_FD_OPS:
        assert len(task.operators) == p.fd_ops
    elif p.domain_name == "miconic-fulladl":
        # FD compiles the quantified preconditions into axioms and counts more; we evaluate
        # them over the (static) passenger facts: stop at either floor, one up, one down.
        assert sorted(op.name for op in task.operators) == ["down", "stop", "stop", "up"]
    else:
        assert len(task.operators) >= p.fd_ops
    static = {pr.name for pr in domain.predicates} - fluent_predicates(domain)
    assert not any(f[0] in static for f in task.facts), "static facts must be compiled away"
    # every operator changes something, and its add/delete sets are disjoint (add wins)
    for op in task.operators:
        assert op.add & op.delete == 0
        assert (op.add & ~op.pre) or (op.delete & ~op.neg) or op.cond


def test_grounding_is_deterministic():
    p = next(p for p in PROBLEMS if p.domain_name == "miconic-fulladl")
    labels = [[(op.label, op.pre, op.add) for op in _ground(p)[2].operators] for _ in range(2)]
    assert labels[0] == labels[1]


@pytest.mark.parametrize("p", [p for p in PROBLEMS if p.domain_name in
                               ("briefcaseworld", "trucks", "depot")], ids=lambda p: p.id)
def test_successor_generator_matches_scan(p):
    """applicable() (indexed) returns exactly the operators a full scan finds, on a random walk."""
    _, _, task = _ground(p)
    rng = random.Random(0)
    state = task.init
    for _ in range(40):
        scan = [op for op in task.operators if op.is_applicable(state)]
        assert task.applicable(state) == scan
        if not scan:
            break
        state = task.apply(state, rng.choice(scan))


DOMAIN = """
(define (domain adl-test)
  (:requirements :adl :action-costs)
  (:types room item - object box - item ball - item)
  (:constants hall - room)
  (:predicates (at ?i - item ?r - room) (door ?a ?b - room) (open ?a ?b - room)
               (lit ?r - room) (carried ?i - item) (heavy ?i - item) (alarm))
  (:functions (total-cost) - number (dist ?a ?b - room) - number)
  (:action walk
    :parameters (?a ?b - room)
    :precondition (and (door ?a ?b) (not (= ?a ?b))
                       (or (open ?a ?b) (lit ?b)))
    :effect (and (increase (total-cost) (dist ?a ?b))
                 (forall (?i - item) (when (carried ?i) (and (at ?i ?b) (not (at ?i ?a)))))))
  (:action grab
    :parameters (?i - (either box ball) ?r - room)
    :precondition (and (at ?i ?r) (not (heavy ?i))
                       (forall (?j - item) (imply (heavy ?j) (not (carried ?j)))))
    :effect (and (carried ?i) (increase (total-cost) 2)))
  (:action ring
    :parameters (?r - room)
    :precondition (exists (?i - ball) (at ?i ?r))
    :effect (alarm)))
"""

PROBLEM = """
(define (problem adl-test-1) (:domain adl-test)
  (:objects kitchen - room b1 - box ball1 - ball)
  (:init (door hall kitchen) (door kitchen hall) (open hall kitchen) (lit hall)
         (at b1 hall) (at ball1 kitchen) (heavy b1)
         (= (dist hall kitchen) 3) (= (dist kitchen hall) 4) (= (total-cost) 0))
  (:goal (and (at ball1 hall) (alarm)))
  (:metric minimize (total-cost)))
"""


@pytest.fixture()
def adl_task():
    domain = parse_domain(DOMAIN)
    problem = parse_problem(PROBLEM)
    check_problem(problem, domain)
    return ground(domain, problem)


def _ops(task, name):
    return {op.args: op for op in task.operators if op.name == name}


def test_adl_constructs(adl_task):
    task = adl_task
    assert task.has_costs
    walks = _ops(task, "walk")
    # (door ?a ?b) is static: only the two doors; (= ?a ?b) excluded; costs from :init
    assert set(walks) == {("hall", "kitchen"), ("kitchen", "hall")}
    assert walks[("hall", "kitchen")].cost == 3 and walks[("kitchen", "hall")].cost == 4
    # (or (open ?a ?b) (lit ?b)) is static (open and lit never change) and true for both
    # doors, so walking has no fluent precondition left
    assert all(op.pre == 0 and op.neg == 0 for op in walks.values())
    # forall/when: one conditional effect per item that can be carried
    cond_items = {task.facts[next(bits(c.pre))][1] for c in walks[("kitchen", "hall")].cond}
    assert cond_items == {"ball1"}  # b1 is heavy and never carried: its effect is unreachable
    # either-typed parameter; b1 is heavy (static), so only the ball can be grabbed
    grabs = _ops(task, "grab")
    assert set(grabs) == {("ball1", "kitchen"), ("ball1", "hall")}
    assert all(op.cost == 2 for op in grabs.values())
    # exists in a precondition: a disjunction over balls, ring needs (at ball1 ?r)
    rings = _ops(task, "ring")
    assert set(rings) == {("kitchen",), ("hall",)}
    assert rings[("kitchen",)].pre == task.mask([("at", "ball1", "kitchen")])


def test_adl_semantics_by_replay(adl_task):
    task = adl_task
    s = task.init
    grab = _ops(task, "grab")[("ball1", "kitchen")]
    assert grab in task.applicable(s)
    s = task.apply(s, grab)
    walk = _ops(task, "walk")[("kitchen", "hall")]
    assert walk in task.applicable(s)
    s2 = task.apply(s, walk)
    assert s2 >> task.fact_index[("at", "ball1", "hall")] & 1
    assert not s2 >> task.fact_index[("at", "ball1", "kitchen")] & 1
    assert task.unsatisfied_goals(s2) == 1  # (alarm) still missing
    s3 = task.apply(s2, _ops(task, "ring")[("hall",)])
    assert task.is_goal(s3)


def test_disjunctive_precondition_splits_into_operators():
    domain = parse_domain("""
    (define (domain d) (:requirements :strips :disjunctive-preconditions :negative-preconditions)
      (:predicates (p) (q) (r) (done))
      (:action a :parameters () :precondition (or (p) (and (q) (not (r)))) :effect (done))
      (:action setq :parameters () :precondition (p) :effect (and (q) (not (p))))
      (:action setr :parameters () :precondition (q) :effect (r)))""")
    problem = parse_problem("(define (problem x) (:domain d) (:init (p)) (:goal (done)))")
    task = ground(domain, problem)
    a_ops = [op for op in task.operators if op.name == "a"]
    assert len(a_ops) == 2
    pre_sets = sorted((task.state_atoms(op.pre), task.state_atoms(op.neg)) for op in a_ops)
    assert pre_sets == [(["(p)"], []), (["(q)"], ["(r)"])]
    # a negative literal on a fact that can never become true is dropped
    problem2 = parse_problem("(define (problem y) (:domain d) (:init (q)) (:goal (done)))")
    domain2 = parse_domain("""
    (define (domain d) (:requirements :strips :disjunctive-preconditions :negative-preconditions)
      (:predicates (p) (q) (r) (done))
      (:action a :parameters () :precondition (and (q) (not (r))) :effect (done)))""")
    (op,) = ground(domain2, problem2).operators
    assert op.neg == 0


def test_unreachable_goal_gives_empty_goal_disjunction():
    domain = parse_domain("""(define (domain d) (:requirements :strips)
      (:predicates (p) (q)) (:action a :parameters () :precondition (p) :effect (q)))""")
    problem = parse_problem("(define (problem x) (:domain d) (:init) (:goal (q)))")
    task = ground(domain, problem)
    assert task.operators == ()
    assert task.goals == ()
    assert not task.is_goal(task.init)


def test_missing_function_value_is_a_located_error():
    domain = parse_domain(DOMAIN, "dom.pddl")
    problem = parse_problem(PROBLEM.replace("(= (dist kitchen hall) 4)", ""), "prob.pddl")
    with pytest.raises(PDDLError, match=r"no value for \(dist kitchen hall\)") as exc:
        ground(domain, problem)
    assert exc.value.location.file == "dom.pddl" and exc.value.location.line is not None


def test_unit_cost_without_metric():
    domain = parse_domain(DOMAIN)
    problem = parse_problem(PROBLEM.replace("(:metric minimize (total-cost))", ""))
    task = ground(domain, problem)
    assert not task.has_costs
    assert {op.cost for op in task.operators} == {1}


def test_large_generated_instance_grounds(tmp_path):
    """A generated logistics instance (the benchmark's, scaled down) grounds to the expected
    number of operators: 2*P*C*L loads/unloads by truck, 2*P*A*C by plane, drives and flights."""
    import importlib.util
    from pathlib import Path
    spec = importlib.util.spec_from_file_location(
        "gen_large", Path(__file__).resolve().parent.parent / "bench" / "gen_large.py")
    gen = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(gen)
    dom, prob, _ = gen.write_instance("logistics:20", tmp_path)
    task = ground(*load(dom, prob))
    P, C, L, A = 20, 20, 5, 5
    assert len(task.operators) == 2 * P * C * L + 2 * P * A * C + C * L * (L - 1) + A * C * (C - 1)


@pytest.mark.parametrize("pid", ["miconic-fulladl/f1-0.pddl", "briefcaseworld/pfile3.pddl",
                                 "trucks/p01.pddl", "elevators-opt08-strips/p01.pddl",
                                 "storage/p03.pddl", "depot/pfile2.pddl"])
def test_grounded_semantics_agree_with_the_lifted_validator(pid):
    """Random walks in the grounded task replay step by step under the lifted PDDL semantics
    (the validator): same applicability, same resulting states, same costs."""
    from afp_pddl.pddl.plan_io import steps_of
    from afp_pddl.planning.validate import validate_plan
    p = next(q for q in PROBLEMS if q.id == pid)
    domain, problem, task = _ground(p)
    fluent = fluent_predicates(domain)
    rng = random.Random(1)
    for _ in range(5):
        state, walk = task.init, []
        for _ in range(25):
            ops = task.applicable(state)
            if not ops:
                break
            live = {(op.name, op.args) for op in ops}  # DNF splits share name and args
            blocked = [op for op in task.operators if (op.name, op.args) not in live]
            if blocked:  # an operator the task says is inapplicable fails the lifted check too
                bad = validate_plan(domain, problem, steps_of(walk + [rng.choice(blocked)]))
                assert bad.failed_step == len(walk) + 1, bad.message()
            op = rng.choice(ops)
            walk.append(op)
            state = task.apply(state, op)
        verdict = validate_plan(domain, problem, steps_of(walk))
        assert verdict.failed_step is None, verdict.message()
        lifted = {f for f in verdict.state if f[0] in fluent}
        assert lifted == {task.facts[i] for i in bits(state)}
        assert verdict.cost == task.plan_cost(walk)


def test_nullary_precondition_not_yet_reached():
    """A schema waits for a nullary fluent precondition until it is reached (regression)."""
    domain = parse_domain("""(define (domain d) (:requirements :strips)
      (:predicates (p ?x) (q) (g ?x) (r))
      (:action a :parameters (?x) :precondition (and (p ?x) (q)) :effect (g ?x))
      (:action b :parameters () :precondition (r) :effect (q)))""")
    unreachable = parse_problem(
        "(define (problem x) (:domain d) (:objects o) (:init (p o)) (:goal (g o)))")
    assert ground(domain, unreachable).operators == ()
    reachable = parse_problem(
        "(define (problem x) (:domain d) (:objects o) (:init (p o) (r)) (:goal (g o)))")
    assert sorted(op.label for op in ground(domain, reachable).operators) == ["(a o)", "(b)"]


def _naive_ground(domain, problem):
    """Reference for STRIPS domains: every binding over the typed objects, a naive relaxed
    fixpoint, then the operators with an effect (what `ground` must produce, op for op)."""
    import itertools

    from afp_pddl.pddl.ast import Atom, Equals, Not
    from afp_pddl.planning.normalize import TypeTable, conjuncts, flatten_effects
    types = TypeTable(domain, problem)
    facts = {(a.predicate,) + tuple(t.name for t in a.args) for a in problem.init
             if isinstance(a, Atom)}

    def val(t, env):
        return env.get(t.name, t.name)

    actions = []
    for action in domain.actions:
        names = [p.name for p in action.params]
        for combo in itertools.product(*(types.objects_of(p.types) for p in action.params)):
            env = dict(zip(names, combo, strict=True))
            pre, ok = [], True
            for c in conjuncts(action.precondition):
                if isinstance(c, Atom):
                    pre.append((c.predicate,) + tuple(val(t, env) for t in c.args))
                elif isinstance(c, Equals):
                    ok &= val(c.left, env) == val(c.right, env)
                elif isinstance(c, Not) and isinstance(c.condition, Equals):
                    ok &= val(c.condition.left, env) != val(c.condition.right, env)
                else:
                    raise TypeError(f"not STRIPS: {c}")
            if ok:
                entries, _ = flatten_effects(action.effect)
                eff = [(e.add, (e.atom.predicate,) + tuple(val(t, env) for t in e.atom.args))
                       for e in entries]
                actions.append((action.name, combo, pre, eff))
    reached, changed = set(facts), True
    while changed:
        changed = False
        for _, _, pre, eff in actions:
            if all(f in reached for f in pre):
                for add, f in eff:
                    if add and f not in reached:
                        reached.add(f)
                        changed = True
    labels = set()
    for name, combo, pre, eff in actions:
        if all(f in reached for f in pre):
            adds = {f for add, f in eff if add}
            dels = {f for add, f in eff if not add and f in reached} - adds
            if adds - set(pre) or dels:
                labels.add("(" + " ".join((name,) + combo) + ")")
    return labels


@pytest.mark.parametrize("pid", ["blocks/probBLOCKS-4-1.pddl", "gripper/prob01.pddl",
                                 "logistics00/problogistics-4-0.pddl", "storage/p02.pddl",
                                 "rovers/p02.pddl",
                                 "childsnack-opt14-strips/child-snack_pfile01.pddl",
                                 pytest.param("depot/pfile1.pddl", marks=pytest.mark.slow)])
def test_operators_match_a_naive_reference_grounder(pid):
    p = next(q for q in PROBLEMS if q.id == pid)
    domain, problem, task = _ground(p)
    assert {op.label for op in task.operators} == _naive_ground(domain, problem)


def test_no_binding_is_emitted_twice(monkeypatch):
    """A join yields each binding once (no deduplication is done within one join), and the
    semi-naive rounds never hand the same binding of a schema on twice."""
    from afp_pddl.planning.grounding.reachability import Reachability
    seen: dict[tuple, set] = {}  # (model, schema index) -> bindings; keeps the models alive
    emit = Reachability._emit

    def checked(self, sch, bindings):
        done = seen.setdefault((self, sch.index), set())
        assert len(set(bindings)) == len(bindings), sch.normal.name
        assert done.isdisjoint(bindings), sch.normal.name
        done.update(bindings)
        emit(self, sch, bindings)
    monkeypatch.setattr(Reachability, "_emit", checked)
    for p in PROBLEMS:
        _ground(p)
    assert seen


# ----------------------------------------------------------------------------- STRIPS batches

_OBJECTS = ("a", "b", "c")
_PREDICATES = {"p": 0, "q": 1, "r": 2, "s": 2}


@st.composite
def _strips_case(draw):
    """A random STRIPS schema layout (templates with repeated variables and constants), a batch
    of bindings and random static / reached / fact-table contents."""
    arity = draw(st.integers(0, 3))

    def template():
        pred = draw(st.sampled_from(sorted(_PREDICATES)))
        arg = st.tuples(st.just(True), st.integers(0, arity - 1)) if arity else st.nothing()
        const = st.tuples(st.just(False), st.sampled_from(_OBJECTS))
        args = tuple(draw(arg | const) for _ in range(_PREDICATES[pred]))
        return pred, args
    lists = [tuple(template() for _ in range(draw(st.integers(0, 3)))) for _ in range(5)]
    bindings = draw(st.lists(st.tuples(*[st.sampled_from(_OBJECTS)] * arity), max_size=30))
    universe = [(p,) + args for p, n in _PREDICATES.items()
                for args in itertools.product(_OBJECTS, repeat=n)]
    static = set(draw(st.lists(st.sampled_from(universe), max_size=10)))
    reached = set(draw(st.lists(st.sampled_from(universe), max_size=10)))
    missing = set(draw(st.lists(st.sampled_from(universe), max_size=10)))
    return StripsSchema(*lists, arity), bindings, static, reached, missing, universe


def _fact(t, b):
    return (t[0],) + tuple(b[a] if is_var else a for is_var, a in t[1])


@settings(max_examples=300, deadline=None)
@given(_strips_case())
def test_strips_batches_match_a_per_binding_loop(case):
    """`StripsSchema.emit` and `.build` (column-wise) give exactly what a plain loop over the
    bindings gives: same bindings kept, same new facts in the same order, same operators."""
    ss, bindings, static, reached, missing, universe = case
    new: dict = {}
    out, cols = ss.emit(bindings, static, reached, new)
    assert cols == (list(zip(*out, strict=True)) if ss.arity and out else [])
    want_out, want_new = [], {}
    for b in bindings:
        if any(_fact(t, b) in static for t in ss.static_neg):
            continue
        if {_fact(t, b) for t in ss.pos} & {_fact(t, b) for t in ss.neg}:
            continue
        want_out.append(b)
        for t in ss.add:
            if _fact(t, b) not in reached:
                want_new.setdefault(_fact(t, b), None)
    assert out == want_out
    assert list(new) == list(want_new)
    # Facts that preconditions and adds need are always in the table; others may be missing.
    needed = {_fact(t, b) for b in bindings for t in ss.pos + ss.add}
    table = [f for f in universe if f in needed or f not in missing]
    index = {f: i for i, f in enumerate(table)}
    bit = {f: 1 << i for f, i in index.items()}
    for masks in (True, False):
        ops: list = [Operator(0, "x", (), 0, 0, 0, 0)]  # numbering goes on from what is there
        columns = list(zip(*bindings, strict=True)) if ss.arity else []
        ss.build(bindings, columns, bit if masks else index,
                 ops, Operator, "act", None, lambda b: len(b) + 0.5, masks)
        want = []
        for b in bindings:
            pre = {index[_fact(t, b)] for t in ss.pos}
            neg = {index[f] for f in (_fact(t, b) for t in ss.neg) if f in index}
            add = {index[_fact(t, b)] for t in ss.add}
            dele = {index[f] for f in (_fact(t, b) for t in ss.delete) if f in index} - add
            if add <= pre and dele <= neg:
                continue
            want.append((b, pre, neg, add, dele, len(b) + 0.5))
        assert [op.index for op in ops] == list(range(len(want) + 1))
        got = []
        for op in ops[1:]:
            assert op.name == "act" and op.cond == ()
            if masks:
                sets = [set(bits(m)) for m in (op.pre, op.neg, op.add, op.delete)]
            else:
                assert op.pre is None
                sets = [set(x) for x in (op.pre_facts, op.neg_facts, op.add_facts,
                                         op.del_facts)]
                assert all(list(x) == sorted(x) for x in (op.pre_facts, op.neg_facts,
                                                         op.add_facts, op.del_facts))
            got.append((op.args, *sets, op.cost))
        assert got == want
