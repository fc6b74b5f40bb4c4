"""Action schemas made ready for the joins of one problem.

`prepare_schemas` gives each normalised schema its variables' object sets, decides its static
ground precondition atoms and static unary atoms (untyped domains' type predicates such as
``(truck ?t)`` become object sets) before any join, keeps the other core atoms for the join,
fixes its cost when no function term occurs in it, and lays out the batch instantiation of
STRIPS-like schemas (`StripsSchema`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from afp_pddl.errors import PDDLError
from afp_pddl.pddl.ast import Atom, Constant, FunctionTerm, Variable
from afp_pddl.planning.grounding.relations import FactBase
from afp_pddl.planning.grounding.strips_batches import StripsSchema, Template
from afp_pddl.planning.normalize import NormalAction, TypeTable, cost_value


@dataclass
class Schema:
    """A normalised action schema with its join plans and instantiation."""

    index: int
    normal: NormalAction
    var_index: dict[str, int]
    var_types: list[frozenset | None]
    seen: set[tuple[str, ...]] = field(default_factory=set)
    joins: dict[int | None, tuple] = field(default_factory=dict)
    """Join plan per delta atom index (None: the full join of the first round), made when
    first needed, with its steps made ready for this problem as they are first run."""
    strips: StripsSchema | None = None
    """Batch instantiation when the schema is STRIPS-like (see `strips_batches`)."""
    fixed_cost: float | None = None
    join_atoms: list[Atom] = field(default_factory=list)
    """Core atoms left for the join (static unary and ground ones are decided up front)."""
    join_relations: tuple = ()
    """The relations of the join atoms (a join with one of them empty finds nothing)."""
    never: bool = False
    """True when a static ground precondition atom is false: no ground action at all."""
    templates: dict[int, tuple[Atom, Template]] = field(default_factory=dict)
    """`template` by ``id(atom)`` (with the atom, which keeps the id valid)."""
    shape: tuple | None = None
    """What its join plans depend on besides the atom order (see `JoinPlanner.shape`)."""
    atom_info: tuple = ()


def prepare_schemas(normals: list[NormalAction], facts: FactBase, types: TypeTable,
                    use_costs: bool, values: dict) -> list[Schema]:
    """One `Schema` per normalised action, in domain order, ready for the joins."""
    schemas = [_schema(i, na, facts, types, use_costs, values) for i, na in enumerate(normals)]
    for sch in schemas:
        sch.join_relations = tuple(dict.fromkeys(facts.rel(a.predicate)
                                                 for a in sch.join_atoms))
    for sch in schemas:
        if sch.normal.is_simple and all(not e.params and e.condition is None
                                        for e in sch.normal.effects):
            sch.strips = _strips_schema(sch, facts.fluents)
    return schemas


def _schema(i: int, na: NormalAction, facts: FactBase, types: TypeTable, use_costs: bool,
            values: dict) -> Schema:
    var_index = {}
    var_types: list[frozenset | None] = []
    for p in na.params:
        var_index[p.name] = len(var_types)
        objs = types.objects_of(p.types, p.type_loc or p.loc)
        var_types.append(None if len(objs) == len(types.objects) else types.members(p.types))
    sch = Schema(i, na, var_index, var_types)
    join_atoms = []
    for a in na.core_atoms:
        if a.predicate in facts.fluents:
            join_atoms.append(a)
            continue
        rel = facts.rel(a.predicate)
        if all(isinstance(t, Constant) for t in a.args):
            if tuple(t.name for t in a.args) not in rel.members:
                sch.never = True
            continue
        if len(a.args) == 1:
            v = var(sch, a.args[0])
            allowed = frozenset(x[0] for x in rel.facts)
            var_types[v] = allowed if var_types[v] is None else var_types[v] & allowed
            continue
        join_atoms.append(a)
    sch.join_atoms = join_atoms
    if use_costs:
        if all(not isinstance(c.amount, FunctionTerm) for c in na.costs):
            sch.fixed_cost = sum(cost_value(c, {}, values) for c in na.costs)
    else:
        sch.fixed_cost = 1
    return sch


def var(sch: Schema, t: Variable) -> int:
    """The index of variable ``t`` among the schema's parameters."""
    try:
        return sch.var_index[t.name]
    except KeyError:
        raise PDDLError(f"free variable '{t.name}' in the precondition of action "
                        f"'{sch.normal.name}'", t.loc) from None


def term(sch: Schema, t) -> tuple[bool, object]:
    """``t`` as (True, variable index) or (False, constant name)."""
    return (True, var(sch, t)) if isinstance(t, Variable) else (False, t.name)


def template(sch: Schema, atom: Atom) -> Template:
    """``atom`` as (predicate, per argument (True, variable) or (False, constant)),
    memoised per atom (the join and the STRIPS layout both need it)."""
    key = id(atom)
    hit = sch.templates.get(key)
    if hit is not None and hit[0] is atom:
        return hit[1]
    args = []
    for t in atom.args:
        if isinstance(t, Variable):
            args.append((True, var(sch, t)))
        else:
            args.append((False, t.name))
    tpl = (atom.predicate, tuple(args))
    sch.templates[key] = (atom, tpl)
    return tpl


def _strips_schema(sch: Schema, fl: set[str]) -> StripsSchema:
    na = sch.normal
    pos = tuple(template(sch, a) for a in na.core_atoms if a.predicate in fl)
    neg = tuple(template(sch, a) for a in na.simple_negatives if a.predicate in fl)
    sneg = tuple(template(sch, a) for a in na.simple_negatives if a.predicate not in fl)
    add = tuple(template(sch, e.atom) for e in na.effects if e.add)
    dele = tuple(template(sch, e.atom) for e in na.effects if not e.add)
    return StripsSchema(pos, neg, sneg, add, dele, len(sch.var_types))
