"""The domain binding (`bridge.yaml`): which PDDL symbols are picks, places, boxes, poses, grasps.

A user writes one per domain, no Python::

    actions:
      pick:  {kind: pick,  object: "?b", grasp: "?g", pose: "?p"}
      place: {kind: place, object: "?b", grasp: "?g", pose: "?p"}
    located: {predicate: at, object: 1, pose: 2}       # (at ?b ?p): argument positions, 1-based
    holding: {predicate: holding, object: 1, grasp: 2}
    grasps: {top-x: top_x, top-y: top_y, front: front, rear: rear, left: left, right: right}

YAML reads an unquoted `?b` inside `{...}` as a complex-key marker and fails; such values are
quoted before the YAML is read (columns in messages stay those of the file), so both spellings
work. `load_binding(path, domain)` reads it and checks it against the parsed domain: every action
named exists, its `object`/`grasp`/`pose` are three different parameters of that action, the
predicates exist and differ, the positions are within their arity and agree with the
predicates' parameter types and the actions' effects (`binding_checks`), every grasp maps to one
of the six grasp types, and grasp names are the domain's grasp constants when it has some.
Any other action schema of the domain is geometrically a no-op (say, a `move-base` the bridge
does not model). Errors are InputErrors located at `file:line:col` with the key path.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from afp_pddl.errors import InputError, Location
from afp_pddl.pddl.ast import Action, Domain
from afp_pddl.tamp.binding_checks import (
    Slot,
    check_action_roles,
    check_grasp_names,
    check_predicate_roles,
)
from geometry.grasp_types import ActionKind, GraspType
from geometry.scene_file import LocatedNode, LocatedReader, compose_located


@dataclass(frozen=True)
class ActionBinding:
    """One action schema that moves a box: its kind and the positions (0-based) of the box, the
    grasp and the pose among its parameters."""

    schema: str
    kind: ActionKind
    object_arg: int
    grasp_arg: int
    pose_arg: int


@dataclass(frozen=True)
class PredicateBinding:
    """A predicate and the positions (0-based) of its box and its pose or grasp argument."""

    predicate: str
    object_arg: int
    other_arg: int


@dataclass(frozen=True)
class Binding:
    actions: dict[str, ActionBinding]
    located: PredicateBinding
    holding: PredicateBinding
    grasps: dict[str, GraspType]
    source: str | None = None
    grasp_locations: dict[str, Location] = field(default_factory=dict, compare=False)

    def action(self, schema: str) -> ActionBinding | None:
        return self.actions.get(schema)

    def box_type(self, domain: Domain) -> tuple[str, ...]:
        """The PDDL type(s) of the box parameter of the bound actions."""
        return _param_types(domain, self.actions, "object_arg")

    def pose_type(self, domain: Domain) -> tuple[str, ...]:
        return _param_types(domain, self.actions, "pose_arg")

    def grasp_type(self, domain: Domain) -> tuple[str, ...]:
        return _param_types(domain, self.actions, "grasp_arg")


def _param_types(domain: Domain, actions: dict[str, ActionBinding], attr: str) -> tuple[str, ...]:
    types: list[str] = []
    by_name = {a.name: a for a in domain.actions}
    for ab in actions.values():
        for t in by_name[ab.schema].params[getattr(ab, attr)].types:
            if t not in types:
                types.append(t)
    return tuple(types)


def default_scene_path(problem_path: str | Path) -> Path:
    p = Path(problem_path)
    return p.with_name(p.name[:-5] + ".scene.yaml" if p.name.endswith(".pddl")
                       else p.name + ".scene.yaml")


def bridge_candidates(domain_path: str | Path) -> list[Path]:
    """Where a domain's binding is looked for, in order: `DOMAIN-STEM.bridge.yaml`, then
    `bridge.yaml`, both beside the domain file."""
    d = Path(domain_path)
    stem = d.name[:-5] if d.name.endswith(".pddl") else d.name
    return [d.with_name(stem + ".bridge.yaml"), d.with_name("bridge.yaml")]


def default_bridge_path(domain_path: str | Path) -> Path:
    """The first of `bridge_candidates` that exists (the last when none does)."""
    candidates = bridge_candidates(domain_path)
    return next((p for p in candidates if p.exists()), candidates[-1])


_ACTION_KEYS = ("kind", "object", "grasp", "pose")


def load_binding(path: str | Path, domain: Domain) -> Binding:
    """Read and check a `bridge.yaml` against `domain`."""
    path = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("bridge file not found (a domain's binding: DOMAIN.bridge.yaml or "
                         "bridge.yaml next to the domain file, or --bridge FILE)",
                         Location(path)) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read bridge file: {exc}", Location(path)) from None
    return binding_from_text(text, domain, source=path)


def binding_from_text(text: str, domain: Domain, source: str | None = None) -> Binding:
    root = _compose(text, source)
    r = LocatedReader(source)
    if root is None:
        raise InputError("empty bridge file; expected the keys actions, located, holding, grasps",
                         Location(source, 1, 1))
    top = r.mapping(root, "", allowed=("actions", "located", "holding", "grasps"),
                    required=("actions", "located", "holding", "grasps"))
    schemas = {a.name: a for a in domain.actions}
    predicates = {p.name: p for p in domain.predicates}

    actions: dict[str, ActionBinding] = {}
    action_nodes: dict[str, LocatedNode] = {}
    for name, (knode, vnode) in r.mapping(top["actions"][1], "actions").items():
        path = f"actions.{name}"
        schema = schemas.get(name.lower())
        if schema is None:
            raise r.error(knode, path, f"the domain has no action {name!r}; its actions: "
                                       f"{', '.join(schemas) or 'none'}")
        entries = r.mapping(vnode, path, allowed=_ACTION_KEYS, required=_ACTION_KEYS)
        kind_node = entries["kind"][1]
        kind_name = r.name(kind_node, f"{path}.kind").lower()
        if kind_name not in ("pick", "place"):
            raise r.error(kind_node, f"{path}.kind", f"expected pick or place, got {kind_name!r}")
        args = [_param_index(r, schema, entries[k][1], f"{path}.{k}")
                for k in ("object", "grasp", "pose")]
        check_action_roles(r, name, schema, {k: entries[k][1] for k in entries}, args)
        actions[schema.name] = ActionBinding(schema.name, ActionKind(kind_name), *args)
        action_nodes[schema.name] = knode
    if not any(a.kind is ActionKind.PICK for a in actions.values()) or \
            not any(a.kind is ActionKind.PLACE for a in actions.values()):
        raise r.error(top["actions"][1], "actions", "expected at least one pick and one place "
                                                    "action")

    slots: list[Slot] = []
    located = _predicate(r, top["located"][1], "located", ("object", "pose"), predicates, slots)
    holding = _predicate(r, top["holding"][1], "holding", ("object", "grasp"), predicates, slots)
    hp_node = r.mapping(top["holding"][1], "holding")["predicate"][1]
    check_predicate_roles(r, domain, actions, action_nodes, slots, located.predicate,
                          holding.predicate, hp_node)

    grasps: dict[str, GraspType] = {}
    grasp_nodes: dict[str, LocatedNode] = {}
    for name, (knode, vnode) in r.mapping(top["grasps"][1], "grasps").items():
        value = r.name(vnode, f"grasps.{name}")
        try:
            grasps[name.lower()] = GraspType.parse(value)
        except ValueError as exc:
            raise r.error(vnode, f"grasps.{name}", str(exc)) from None
        grasp_nodes[name.lower()] = knode
    if not grasps:
        raise r.error(top["grasps"][1], "grasps", "expected at least one grasp name")
    binding = Binding(actions, located, holding, grasps, source,
                      {n: Location(source, k.line, k.col) for n, k in grasp_nodes.items()})
    check_grasp_names(r, domain, binding.grasp_type(domain), grasp_nodes)
    return binding


def _param_index(r: LocatedReader, schema: Action, node: LocatedNode, path: str) -> int:
    name = r.name(node, path).lower()
    names = [p.name for p in schema.params]
    if not name.startswith("?"):
        name = "?" + name
    if name not in names:
        raise r.error(node, path, f"action {schema.name!r} has no parameter {name!r}; its "
                                  f"parameters: {' '.join(names) or 'none'}")
    return names.index(name)


def _predicate(r: LocatedReader, node: LocatedNode, path: str, roles: tuple[str, str],
               predicates: dict, slots: list[Slot]) -> PredicateBinding:
    """The `located` or `holding` entry; appends its two role slots to `slots`."""
    entries = r.mapping(node, path, allowed=("predicate", *roles),
                        required=("predicate", *roles))
    pnode = entries["predicate"][1]
    pname = r.name(pnode, f"{path}.predicate").lower()
    decl = predicates.get(pname)
    if decl is None:
        raise r.error(pnode, f"{path}.predicate", f"the domain has no predicate {pname!r}; its "
                                                  f"predicates: {', '.join(predicates)}")
    arity = len(decl.params)
    positions = []
    for role in roles:
        vnode = entries[role][1]
        v = vnode.value
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= arity:
            raise r.error(vnode, f"{path}.{role}", f"expected an argument position 1..{arity} "
                                                   f"of ({pname} ...), got {v!r}")
        positions.append(v - 1)
        slots.append(Slot(path, role, v - 1, vnode))
    return PredicateBinding(pname, positions[0], positions[1])


# A `?name` where a YAML value starts (after `:`, `,`, `[`, `{` and spaces), outside quotes.
_BARE = re.compile(r"(?<=[:,\[{])(\s+)(\?[A-Za-z_][A-Za-z0-9_-]*)(?=\s*[,}\]#]|\s*$)")


def _compose(text: str, source: str | None) -> LocatedNode | None:
    """`compose_located` of `text` with every bare `?name` value quoted, and the columns of
    what follows a quoted value on its line moved back to where the file has them."""
    shifts: dict[int, list[int]] = {}   # line -> new-text columns (1-based) of inserted quotes
    lines = text.split("\n")
    for n, line in enumerate(lines):
        if "?" not in line:
            continue
        out, cols, last = [], [], 0
        for m in _BARE.finditer(line):
            if _in_quotes_or_comment(line, m.start(2)):
                continue
            out.append(line[last:m.start(2)])
            cols.append(len("".join(out)) + 1)
            out.append(f'"{m.group(2)}"')
            last = m.end(2)
        if cols:
            out.append(line[last:])
            lines[n] = "".join(out)
            shifts[n + 1] = cols
    if not shifts:
        return compose_located(text, source)
    try:
        root = compose_located("\n".join(lines), source)
    except InputError as exc:
        loc = exc.location
        raise InputError(exc.message, Location(loc.file, loc.line, _back(shifts, loc.line,
                                                                         loc.col))) from None
    return None if root is None else _unshift(root, shifts)


def _back(shifts: dict[int, list[int]], line: int | None, col: int | None) -> int | None:
    if line is None or col is None or line not in shifts:
        return col
    return col - 2 * sum(1 for c in shifts[line] if c < col)


def _unshift(node: LocatedNode, shifts: dict[int, list[int]]) -> LocatedNode:
    v = node.value
    if isinstance(v, dict):
        v = {k: (_unshift(kn, shifts), _unshift(vn, shifts)) for k, (kn, vn) in v.items()}
    elif isinstance(v, list):
        v = [_unshift(x, shifts) for x in v]
    return LocatedNode(v, node.line, _back(shifts, node.line, node.col), node.raw)


def _in_quotes_or_comment(line: str, i: int) -> bool:
    """Whether position i of a YAML line is inside a quoted string or a comment."""
    quote = None
    for j, ch in enumerate(line[:i]):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (j == 0 or line[j - 1].isspace()):
            return True
    return quote is not None
