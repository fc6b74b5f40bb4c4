"""PDDL text to the planner's states and operators, checked: what the feasibility API reads.

`PddlReader` turns atoms written as PDDL text, ``(at b1 p3)``, into a symbolic state of the
grounded task (the bitset the search uses) and, through the bridge, into the one geometric
state type, `geometry.state.BoxState`; and ground actions, ``(pick b1 top-x p3)``, into the
task's operators. Everything is checked, and every failure is a `QueryError` whose code says
what was wrong:

- `unknown_atom`: an unknown predicate or object, a wrong arity or type, or an atom that can
  never hold in this problem (not reachable from the initial state, or a static fact that is
  false);
- `inconsistent_state`: a box at two poses, two boxes at one pose, two boxes (or grasps) in
  the hand, a held box that also stands somewhere, a box that is nowhere, or boxes whose
  named poses make them intersect;
- `unknown_action`: an unknown schema or object, or a wrong number of arguments;
- `not_applicable`: an action whose precondition is false in the state (the message names the
  first false literal), or one that the grounder found never applicable.

Static facts (predicates no action changes, boxes that never move) hold in every state: a
caller may list them or leave them out.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

from afp_pddl.pddl.ast import Atom
from afp_pddl.pddl.checks import objects_by_type
from afp_pddl.planning.task import Operator, bits
from afp_pddl.tamp.bridge import Bridge
from afp_pddl.tamp.query_errors import ErrorCode, QueryError
from geometry.grasp_types import ActionKind, GraspType
from geometry.scene_file import validate_placements
from geometry.state import BoxState

Fact = tuple[str, ...]

_TEXT = re.compile(r"\s*\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)\s*")
STATE_CACHE = 4096
"""How many distinct atom sets `PddlReader.state` remembers."""
POSE_TOL = 1e-6
"""How close (m, rad) a standing box must be to a named pose to count as standing there."""


def parse_literal(text: object, what: str) -> Fact:
    """``(name arg ...)`` as a lower-case tuple; a `bad_request` QueryError otherwise."""
    m = _TEXT.fullmatch(text) if isinstance(text, str) else None
    if m is None:
        example = "(at b1 p1)" if what == "atom" else "(pick b1 top-x p1)"
        raise QueryError(ErrorCode.BAD_REQUEST,
                         f"expected an {what} as PDDL text like {example!r}, got {text!r}")
    return (m.group(1).lower(), *m.group(2).lower().split())


def label(fact: Sequence[str]) -> str:
    """A fact or a ground action as PDDL text."""
    return "(" + " ".join(fact) + ")"


def plan_facts(plan: object) -> list[Fact]:
    """The steps of a plan as (name, arg, ...): `plan` is IPC plan text (one string, as a plan
    file holds it), or a list of action texts or of steps with `name` and `args` (`PlanStep`s
    read by `afp_pddl.pddl.plan_io`, task `Operator`s)."""
    from afp_pddl.errors import InputError
    from afp_pddl.pddl.plan_io import parse_plan

    if isinstance(plan, str):
        try:
            return [(s.name, *s.args) for s in parse_plan(plan, "<plan>")]
        except InputError as exc:
            raise QueryError(ErrorCode.BAD_REQUEST, exc.format(with_source=False)) from None
    if not isinstance(plan, list | tuple):
        raise QueryError(ErrorCode.BAD_REQUEST,
                         f"expected a plan: a list of actions as PDDL text, got {plan!r}")
    out: list[Fact] = []
    for step in plan:
        if isinstance(step, str):
            out.append(parse_literal(step, "action"))
        elif hasattr(step, "name") and hasattr(step, "args"):
            out.append((str(step.name).lower(), *(str(a).lower() for a in step.args)))
        else:
            raise QueryError(ErrorCode.BAD_REQUEST,
                             f"expected an action as PDDL text in the plan, got {step!r}")
    return out


class PddlReader:
    """Reads states and actions of one grounded problem (see the module docstring)."""

    def __init__(self, bridge: Bridge):
        self.bridge = bridge
        self.task = bridge.task
        self.task.prepare()   # operator bitmasks, for the applicability checks
        domain, problem = bridge.domain, bridge.problem
        self._predicates = {p.name: p for p in domain.predicates}
        self._schemas = {a.name: a for a in domain.actions}
        self._by_type = {t: set(names) for t, names in objects_by_type(problem, domain).items()}
        self._objects = set().union(*self._by_type.values()) if self._by_type else set()
        init = {(a.predicate, *(t.name for t in a.args))
                for a in problem.init if isinstance(a, Atom)}
        self._static_true = {f for f in init if f not in self.task.fact_index}
        self._states: dict[frozenset[str], tuple[int, BoxState]] = {}
        self._ops: dict[Fact, list[Operator]] = {}
        for op in self.task.operators:
            self._ops.setdefault((op.name, *op.args), []).append(op)

    # -- states -----------------------------------------------------------------------------
    def state(self, atoms: object) -> tuple[int, BoxState]:
        """The symbolic and the geometric state that the true `atoms` make (checked; the
        states of the last `STATE_CACHE` distinct atom sets are kept)."""
        if not isinstance(atoms, list | tuple | set | frozenset):
            raise QueryError(ErrorCode.BAD_REQUEST,
                             f"expected a list of atoms as PDDL text, got {atoms!r}")
        texts = [a for a in atoms if isinstance(a, str)]
        if len(texts) < len(atoms):
            bad = next(a for a in atoms if not isinstance(a, str))
            raise QueryError(ErrorCode.BAD_REQUEST,
                             f"expected an atom as PDDL text like '(at b1 p1)', got {bad!r}")
        key = frozenset(texts)
        hit = self._states.get(key)
        if hit is None:
            hit = self._read_state(texts)
            if len(self._states) >= STATE_CACHE:
                self._states.clear()
            self._states[key] = hit
        return hit

    def _read_state(self, atoms: list[str]) -> tuple[int, BoxState]:
        facts = {self._atom(parse_literal(a, "atom")) for a in atoms}
        symbolic = 0
        for f in facts:
            i = self.task.fact_index.get(f)
            if i is not None:
                symbolic |= 1 << i
        self._check_consistent(facts | self._static_true)
        geometric = self.bridge.state(symbolic)
        problems = validate_placements(self.bridge.scene_for(geometric))
        if problems:
            raise QueryError(ErrorCode.INCONSISTENT_STATE,
                             "the boxes cannot stand where the atoms say: "
                             + "; ".join(p.message for p in problems))
        return symbolic, geometric

    def _atom(self, fact: Fact) -> Fact:
        name, args = fact[0], fact[1:]
        decl = self._predicates.get(name)
        if decl is None:
            raise QueryError(ErrorCode.UNKNOWN_ATOM,
                             f"{label(fact)}: the domain has no predicate {name!r} (its "
                             f"predicates: {', '.join(self._predicates)})")
        if len(args) != len(decl.params):
            raise QueryError(ErrorCode.UNKNOWN_ATOM,
                             f"{label(fact)}: {name} takes {len(decl.params)} argument(s), "
                             f"got {len(args)}")
        for arg, param in zip(args, decl.params, strict=True):
            self._check_object(fact, arg, param.types, ErrorCode.UNKNOWN_ATOM)
        if fact not in self.task.fact_index and fact not in self._static_true:
            raise QueryError(ErrorCode.UNKNOWN_ATOM,
                             f"{label(fact)} can never hold in this problem (a static fact "
                             "that is false, or not reachable from the initial state)")
        return fact

    def _check_object(self, fact: Fact, arg: str, types: tuple[str, ...],
                      code: ErrorCode) -> None:
        if arg not in self._objects:
            raise QueryError(code, f"{label(fact)}: no object or constant named {arg!r} in "
                                   "this problem")
        if not any(arg in self._by_type.get(t, ()) for t in types):
            raise QueryError(code, f"{label(fact)}: {arg!r} is not of type "
                                   f"{' or '.join(types)}")

    def _check_consistent(self, facts: set[Fact]) -> None:
        """The checks of `inconsistent_state` on located and holding facts (module doc)."""
        b = self.bridge
        loc, hold = b.binding.located, b.binding.holding
        where: dict[str, list[str]] = {}
        held: list[Fact] = []
        for f in sorted(facts):
            args = f[1:]
            if f[0] == loc.predicate and args[loc.object_arg] in b.boxes \
                    and args[loc.other_arg] in b.poses:
                where.setdefault(args[loc.object_arg], []).append(args[loc.other_arg])
            elif f[0] == hold.predicate and args[hold.object_arg] in b.boxes:
                held.append(f)
        bad = ErrorCode.INCONSISTENT_STATE
        for box, poses in where.items():
            if len(poses) > 1:
                raise QueryError(bad, f"box {box!r} is at two poses: {', '.join(poses)}")
        at_pose: dict[str, str] = {}
        for box, (pose,) in where.items():
            if pose in at_pose:
                raise QueryError(bad, f"two boxes at pose {pose!r}: {at_pose[pose]!r} and "
                                      f"{box!r}")
            at_pose[pose] = box
        if len(held) > 1:
            raise QueryError(bad, "the hand holds more than one box or grasp: "
                                  + ", ".join(label(f) for f in held))
        for f in held:
            box = f[1:][hold.object_arg]
            if box in where:
                raise QueryError(bad, f"box {box!r} is held {label(f)} and also stands at "
                                      f"{where[box][0]!r}")
        holding = {f[1:][hold.object_arg] for f in held}
        for box in b.boxes:
            if box not in where and box not in holding:
                raise QueryError(bad, f"box {box!r} is nowhere: expected a ({loc.predicate} "
                                      f"...) or ({hold.predicate} ...) atom for it")

    # -- actions ----------------------------------------------------------------------------
    def operator(self, text: object | Fact, state: int | BoxState | None, check: bool = True
                 ) -> Operator:
        """The operator that the action `text` names, applicable in `state` if `check`.

        With a symbolic state (int) the whole precondition is checked; with a `BoxState`, for
        a pick or a place, that the box stands at the pick's pose with the hand empty, or that
        the hand holds the box with the place's grasp and nothing stands at its pose (other
        actions move nothing and are not checked); with None, nothing."""
        fact = text if isinstance(text, tuple) else parse_literal(text, "action")
        ops = self._ops.get(fact)
        if ops is None:
            self._diagnose_unknown(fact)
            raise QueryError(ErrorCode.NOT_APPLICABLE,
                             f"{label(fact)} is never applicable in this problem (the grounder "
                             "found its precondition unreachable from the initial state)")
        if not check or state is None:
            return ops[0]
        if isinstance(state, int):
            for op in ops:
                if op.is_applicable(state):
                    return op
            raise QueryError(ErrorCode.NOT_APPLICABLE,
                             f"{label(fact)} is not applicable: {self._why_not(ops[0], state)}")
        why = self._geometric_why_not(ops[0], state)
        if why:
            raise QueryError(ErrorCode.NOT_APPLICABLE, f"{label(fact)} is not applicable: {why}")
        return ops[0]

    def _diagnose_unknown(self, fact: Fact) -> None:
        name, args = fact[0], fact[1:]
        schema = self._schemas.get(name)
        if schema is None:
            raise QueryError(ErrorCode.UNKNOWN_ACTION,
                             f"{label(fact)}: the domain has no action {name!r} (its actions: "
                             f"{', '.join(self._schemas)})")
        if len(args) != len(schema.params):
            raise QueryError(ErrorCode.UNKNOWN_ACTION,
                             f"{label(fact)}: {name} takes {len(schema.params)} argument(s) "
                             f"({' '.join(p.name for p in schema.params)}), got {len(args)}")
        for arg, param in zip(args, schema.params, strict=True):
            self._check_object(fact, arg, param.types, ErrorCode.UNKNOWN_ACTION)

    def _why_not(self, op: Operator, state: int) -> str:
        false = [self.task.fact_name(i) for i in bits((op.pre or 0) & ~state)]
        true = [f"(not {self.task.fact_name(i)})" for i in bits((op.neg or 0) & state)]
        return "false in this state: " + ", ".join(false + true)

    def _geometric_why_not(self, op: Operator, state: BoxState) -> str:
        step = self.bridge.step(op)
        if step is None:
            return ""
        held = state.held
        if step.kind is ActionKind.PICK:
            if held is not None:
                return f"the hand holds {held.box!r}"
            at = state.pose(step.box)
            if at is None or not _same_pose(at, step.pose):
                return f"box {step.box!r} does not stand at that pose"
            return ""
        if held is None or held.box != step.box:
            return f"the hand does not hold {step.box!r}"
        if held.grasp.type != GraspType(step.grasp):
            return f"{step.box!r} is held with {held.grasp.type.value}, not {step.grasp.value}"
        ab = self.bridge.binding.action(op.name)
        assert ab is not None   # bridge.step found it
        pose_name = self.bridge.poses[op.args[ab.pose_arg]]
        for box, pose in state.placements:
            if _same_pose(pose, self.bridge.scene.resolve(pose_name, box)):
                return f"box {box!r} stands at that pose"
        return ""


def _same_pose(a, b) -> bool:
    return (all(abs(x - y) <= POSE_TOL for x, y in zip(a.position, b.position, strict=True))
            and abs(math.remainder(a.yaw - b.yaw, 2 * math.pi)) <= POSE_TOL)
