"""Relaxed reachability, semi-naive: the fixpoint that finds the reachable facts and actions.

The first round joins every schema's core atoms over the initial facts (static facts
included); later rounds join only with at least one atom matched against the facts new in the
last round. STRIPS-like schemas are instantiated a batch of bindings at a time
(`strips_batches`): during the fixpoint only their add effects are marked reached, and the
task's operators are built straight from the fact tuples. The other schemas' bindings become
`Candidate`s (see `instantiate`), enabled and fired as their conditions are reached. Repeat
until no new fact appears. The deadline is checked between joins and every `CHUNK` bindings
(STRIPS-like batches are emitted `CHUNK` bindings at a time, so that no loop inside C runs long
between two checks; the task's operators are built from the same chunks).
"""

from __future__ import annotations

from afp_pddl.planning.deadline import NO_DEADLINE, Deadline
from afp_pddl.planning.grounding.conditions import ConditionGrounder
from afp_pddl.planning.grounding.instantiate import Candidate, instantiate, try_fire
from afp_pddl.planning.grounding.join_plans import JoinPlanner
from afp_pddl.planning.grounding.joins import join
from afp_pddl.planning.grounding.relations import FactBase
from afp_pddl.planning.grounding.schemas import Schema
from afp_pddl.planning.grounding.stats import GroundingStats
from afp_pddl.planning.normalize import TypeTable

CHUNK = 2048
"""Bindings emitted (and later built into operators) per STRIPS-like batch, at most; between
two batches, and every this many other candidates, the deadline is checked."""


class Reachability:
    """The reachability model of one problem: the facts reached, the enabled STRIPS-like
    batches and the candidates of the other schemas, in the order they were found."""

    def __init__(self, schemas: list[Schema], facts: FactBase, conds: ConditionGrounder,
                 types: TypeTable, values: dict, deadline: Deadline = NO_DEADLINE):
        self.deadline = deadline
        self.schemas = schemas
        self.facts = facts
        self.conds = conds
        self.types = types
        self.values = values
        self.planner = JoinPlanner(facts)
        self.candidates: list[Candidate] = []
        self.strips: list[tuple[Schema, list[tuple[str, ...]], list[tuple]]] = []
        """STRIPS-like ground actions, enabled: batches (schema, bindings, their columns) in
        emission order."""
        self.pending: list[Candidate] = []
        self.stats = GroundingStats(schemas=len(schemas))

    def run(self) -> None:
        """Join and instantiate until no new fact is reached."""
        facts = self.facts
        for sch in self.schemas:
            self._join(sch, None, {})
        while facts.new:
            self.stats.rounds += 1
            delta: dict[str, list] = {}
            for fact in facts.new:
                if fact in facts.reached:
                    continue
                facts.reached.add(fact)
                if facts.rel(fact[0]).add(fact[1:]):
                    delta.setdefault(fact[0], []).append(fact[1:])
            facts.new = {}
            still = []
            for k, cand in enumerate(self.pending):
                if not k % CHUNK:
                    self.deadline.check()
                try_fire(cand, facts.reached, facts.new)
                if not cand.enabled or not all(cand.fired):
                    still.append(cand)
            self.pending = still
            for sch in self.schemas:
                for i, atom in enumerate(sch.join_atoms):
                    if atom.predicate in delta:
                        self._join(sch, i, delta)

    def _join(self, sch: Schema, delta_atom: int | None, delta: dict[str, list]) -> None:
        self.deadline.check()
        found = join(sch, delta_atom, delta, self.planner, self.types, self.deadline)
        if found:
            self._emit(sch, found)

    def _emit(self, sch: Schema, bindings: list[tuple[str, ...]]) -> None:
        """Instantiate the new ``bindings`` of ``sch`` and mark what they add."""
        self.stats.candidates += len(bindings)
        facts = self.facts
        if sch.strips is not None:
            for at in range(0, len(bindings), CHUNK):
                self.deadline.check()
                kept, cols = sch.strips.emit(bindings[at:at + CHUNK], facts.static,
                                             facts.reached, facts.new)
                if kept:
                    self.strips.append((sch, kept, cols))
            return
        for k, b in enumerate(bindings):
            if not k % CHUNK:
                self.deadline.check()
            cand = instantiate(sch, b, self.conds, self.values)
            if cand is None:
                continue
            self.candidates.append(cand)
            try_fire(cand, facts.reached, facts.new)
            if not cand.enabled or not all(cand.fired):
                self.pending.append(cand)
