"""Checks of a domain binding's roles against the domain, each error located in the bridge file.

`load_binding` reads which parameter of each bound action is the box, the grasp and the pose,
and which argument positions of the `located` and `holding` predicates hold them. These checks
catch the mistakes that would otherwise surface much later and be blamed on the problem or the
scene ("box 'can' is nowhere in the initial state"):

- one parameter bound to two roles of an action;
- `located` and `holding` naming the same predicate, or one position for both roles;
- roles whose PDDL types disagree with the predicate's parameter types: the message says which
  position has which type, and whether the action's roles or the predicate's positions look
  swapped (with untyped domains, the action's own effects on the two predicates decide);
- grasp names that are not grasp constants of a domain that declares its grasps as constants.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from afp_pddl.errors import InputError
from afp_pddl.pddl.ast import Action, AddEffect, AndEffect, Atom, DelEffect, Domain, Variable
from afp_pddl.pddl.checks import TypeHierarchy, type_hierarchy
from geometry.grasp_types import ActionKind
from geometry.scene_file import LocatedNode, LocatedReader

ROLES = ("object", "grasp", "pose")


@dataclass(frozen=True)
class Slot:
    """One role read from a predicate: `located.object` is argument `index` of `predicate`."""

    binding: str      # "located" or "holding"
    role: str         # "object", "pose" or "grasp"
    index: int        # 0-based
    node: LocatedNode


def check_action_roles(r: LocatedReader, name: str, schema: Action,
                       nodes: dict[str, LocatedNode], args: list[int]) -> None:
    """No parameter of `schema` serves two roles (`args`: object, grasp, pose positions)."""
    for j, role in enumerate(ROLES):
        for k in range(j):
            if args[k] == args[j]:
                param = schema.params[args[j]].name
                raise r.error(nodes[role], f"actions.{name}.{role}",
                              f"{param} is both the {ROLES[k]} and the {role} of action "
                              f"{schema.name!r}; expected a different parameter for each of "
                              "object, grasp and pose")


def check_predicate_roles(r: LocatedReader, domain: Domain, actions: dict,
                          action_nodes: dict[str, LocatedNode], slots: list[Slot],
                          lp: str, hp: str, hp_node: LocatedNode) -> None:
    """The predicates' positions agree with the actions' roles (see the module doc); `lp` and
    `hp` are the located and holding predicates."""
    located = [s for s in slots if s.binding == "located"]
    holding = [s for s in slots if s.binding == "holding"]
    if lp == hp:
        raise r.error(hp_node, "holding.predicate",
                      f"{hp!r} is also the located predicate; expected two predicates: where a "
                      "box stands, e.g. (at ?b ?p), and what the hand holds, e.g. "
                      "(holding ?b ?g)")
    for pair in (located, holding):
        if pair[0].index == pair[1].index:
            raise r.error(pair[1].node, f"{pair[1].binding}.{pair[1].role}",
                          f"position {pair[1].index + 1} is also the {pair[0].role}; expected "
                          f"two different argument positions of ({pair[0].binding} ...)")
    hierarchy = type_hierarchy(domain)
    decls = {p.name: p for p in domain.predicates}
    schemas = {a.name: a for a in domain.actions}
    for ab in actions.values():
        schema = schemas[ab.schema]
        role_types = {role: schema.params[getattr(ab, f"{role}_arg")].types for role in ROLES}
        bad = [s for s in slots if not hierarchy.overlaps(
            role_types[s.role], decls[_pred(s, lp, hp)].params[s.index].types)]
        if bad and {s.binding for s in bad} == {"located", "holding"}:
            raise _action_error(r, schema, ab, action_nodes[ab.schema], bad, decls, lp, hp)
        if bad:
            raise _slot_error(r, bad, schema, role_types, decls, lp if bad[0].binding ==
                              "located" else hp, hierarchy)
        _check_effects(r, schema, ab, located if ab.kind is ActionKind.PLACE else holding,
                       lp if ab.kind is ActionKind.PLACE else hp)


def _pred(s: Slot, lp: str, hp: str) -> str:
    return lp if s.binding == "located" else hp


def _signature(decl) -> str:
    return f"({decl.name} " + " ".join(
        f"{p.name} - {' '.join(p.types)}" for p in decl.params) + ")"


def _action_error(r: LocatedReader, schema: Action, ab, node: LocatedNode, bad: list[Slot],
                  decls: dict, lp: str, hp: str) -> InputError:
    """The action's roles disagree with both predicates: blame the action."""
    parts = []
    for role in dict.fromkeys(s.role for s in bad):
        p = schema.params[getattr(ab, f"{role}_arg")]
        mine = [s for s in bad if s.role == role]
        want = decls[_pred(mine[0], lp, hp)].params[mine[0].index].types
        where = " and ".join(f"argument {s.index + 1} of {_signature(decls[_pred(s, lp, hp)])}"
                             for s in mine)
        parts.append(f"its {role} {p.name} is of type {' '.join(p.types)}, but {where} "
                     f"expect{'s' if len(mine) == 1 else ''} {' '.join(want)}")
    return r.error(node, f"actions.{schema.name}",
                   f"the roles of action {schema.name!r} disagree with the located and holding "
                   f"predicates: {'; '.join(parts)}; are its roles swapped?")


def _slot_error(r: LocatedReader, bad: list[Slot], schema: Action, role_types: dict,
                decls: dict, pred: str, hierarchy: TypeHierarchy) -> InputError:
    """A predicate position whose type cannot hold the role: blame the predicate binding."""
    s = bad[0]
    decl = decls[pred]
    have = decl.params[s.index].types
    text = (f"argument {s.index + 1} of {_signature(decl)} is of type {' '.join(have)}, but "
            f"the {s.role} of action {schema.name!r} is of type {' '.join(role_types[s.role])}")
    other = [o for o in bad if o is not s]
    if other and hierarchy.overlaps(role_types[s.role], decl.params[other[0].index].types) \
            and hierarchy.overlaps(role_types[other[0].role], have):
        text += (f"; the positions look swapped: expected {s.role}: {other[0].index + 1}, "
                 f"{other[0].role}: {s.index + 1}")
    else:
        fits = [i + 1 for i, p in enumerate(decl.params)
                if hierarchy.overlaps(role_types[s.role], p.types)]
        text += f"; expected {s.role}: " + (" or ".join(map(str, fits)) if fits else
                                            f"a position of type {' '.join(role_types[s.role])}")
    return r.error(s.node, f"{s.binding}.{s.role}", text)


def _effect_atoms(schema: Action) -> Iterator[Atom]:
    stack = [schema.effect] if schema.effect is not None else []
    while stack:
        e = stack.pop()
        if isinstance(e, AndEffect):
            stack.extend(e.parts)
        elif isinstance(e, (AddEffect, DelEffect)):
            yield e.atom


def _check_effects(r: LocatedReader, schema: Action, ab, pair: list[Slot], pred: str) -> None:
    """A pick that adds (holding ...), a place that adds (located ...): the atom's arguments at
    the bound positions are the action's bound parameters (decides swaps in untyped domains)."""
    names = [p.name for p in schema.params]
    want = {s.role: names[getattr(ab, f"{s.role}_arg")] for s in pair}
    for atom in _effect_atoms(schema):
        if atom.predicate != pred or len(atom.args) <= max(s.index for s in pair):
            continue
        got = {s.role: atom.args[s.index] for s in pair}
        if not all(isinstance(t, Variable) for t in got.values()) or \
                set(want.values()) != {t.name for t in got.values()}:
            continue
        wrong = [s for s in pair if got[s.role].name != want[s.role]]
        if wrong:
            s = wrong[0]
            shown = "(" + " ".join([atom.predicate, *(t.name for t in atom.args)]) + ")"
            raise r.error(s.node, f"{s.binding}.{s.role}",
                          f"action {schema.name!r} has the effect {shown}, whose argument "
                          f"{s.index + 1} is {got[s.role].name}, but the {s.role} of "
                          f"{schema.name!r} is {want[s.role]}: either these positions or the "
                          f"action's roles are swapped")


def check_grasp_names(r: LocatedReader, domain: Domain, grasp_types: tuple[str, ...],
                      names: dict[str, LocatedNode]) -> None:
    """With grasp constants in the domain, every grasp name of the binding is one of them."""
    hierarchy = type_hierarchy(domain)
    consts = [c.name for c in domain.constants
              if hierarchy.fits(c.types, grasp_types) and grasp_types != ("object",)]
    if not consts:
        return  # the grasps are objects of each problem: the bridge checks those
    for name, node in names.items():
        if name not in consts:
            raise r.error(node, f"grasps.{name}",
                          f"the domain has no grasp {name!r}; its grasp constants "
                          f"({' '.join(grasp_types)}): {', '.join(consts)}")
