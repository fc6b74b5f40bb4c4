"""The bridge: where PDDL symbols meet geometry.

Given a parsed domain and problem, the grounded task, the domain's binding (`bridge.yaml`) and
the problem's scene file, a `Bridge` maps any symbolic state of the search to a geometric
`BoxState` (`geometry.state`: every located box at its named pose, the held box in the hand
with the nominal grasp of its type) and the `Scene` that shows it, and any ground pick/place
operator to a geometric `Step` (box, grasp type, pose). It checks, with located
errors, that every box and pose object of the problem has geometry, every grasp object a grasp
type, and that the initial state puts each box somewhere and collision-free.

File lookup defaults (DESIGN.md): the binding is `bridge.yaml` next to the domain file, the
scene is the problem file with `.pddl` replaced by `.scene.yaml`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from afp_pddl.errors import InputError, Location
from afp_pddl.pddl.ast import Atom, Domain, Problem
from afp_pddl.pddl.checks import objects_by_type
from afp_pddl.planning.task import Operator, Task, bits
from afp_pddl.tamp.binding import Binding, default_bridge_path, default_scene_path, load_binding
from geometry.grasps import nominal_grasp
from geometry.scene import Pose, Scene
from geometry.scene_file import load_scene, validate_placements
from geometry.state import BoxState, Held
from geometry.verify import Step


class Bridge:
    """Maps the states and operators of one grounded problem to geometry (see module doc)."""

    def __init__(self, domain: Domain, problem: Problem, task: Task, binding: Binding,
                 scene: Scene, problem_file: str | None = None):
        self.domain, self.problem, self.task = domain, problem, task
        self.binding, self.scene = binding, scene
        self.problem_file = problem_file
        self._check_objects()
        self._index_facts()
        self._scene_cache: dict[BoxState, Scene] = {}
        self._steps: dict[tuple[str, tuple[str, ...]], Step | None] = {}  # by (name, args)
        init = self.state(task.init)
        located = {b for b, _ in init.placements} | ({init.held.box} if init.held else set())
        for obj in problem.objects + domain.constants:
            if obj.name in self.boxes and self.boxes[obj.name] not in located:
                raise InputError(f"box {obj.name!r} is nowhere in the initial state: expected a "
                                 f"({binding.located.predicate} ...) or "
                                 f"({binding.holding.predicate} ...) fact for it", obj.loc)
        problems = validate_placements(self.scene_for(task.init))
        if problems:
            raise self._init_collision(problems)

    def _init_collision(self, problems: list) -> InputError:
        """The first collision of the initial state, located at the :init atom that places
        the box, naming its pose and what it collides with."""
        loc = self.binding.located
        first = problems[0]
        placed: dict[str, Atom] = {}  # scene box -> the first :init atom that places it
        for a in self.problem.init:
            if isinstance(a, Atom) and a.predicate == loc.predicate:
                box = self.boxes.get(a.args[loc.object_arg].name)
                if box is not None:
                    placed.setdefault(box, a)
        atom = placed.get(first.box)
        where = atom.loc if atom is not None else Location(self.problem_file)
        poses = [f"{b!r} at pose {a.args[loc.other_arg].name!r}"
                 for b, a in ((first.box, atom), (first.other, placed.get(first.other or "")))
                 if a is not None]
        more = f" (and {len(problems) - 1} more problem(s))" if len(problems) > 1 else ""
        return InputError(f"the initial state is not collision-free: {first.message}{more}; "
                          f"{' and '.join(poses) or 'as placed'} in the scene "
                          f"{self.scene.source}", where)

    # -- loading ----------------------------------------------------------------------------
    @classmethod
    def load(cls, domain: Domain, problem: Problem, task: Task, *, domain_path: str | Path,
             problem_path: str | Path, scene_path: str | Path | None = None,
             bridge_path: str | Path | None = None) -> Bridge:
        bpath = Path(bridge_path) if bridge_path else default_bridge_path(domain_path)
        spath = Path(scene_path) if scene_path else default_scene_path(problem_path)
        binding = load_binding(bpath, domain)
        if not spath.exists():
            raise InputError("scene file not found (expected a sidecar PROBLEM.scene.yaml or "
                             "--scene FILE)", Location(str(spath)))
        return cls(domain, problem, task, binding, load_scene(spath), str(problem_path))

    # -- checks -----------------------------------------------------------------------------
    def _check_objects(self) -> None:
        by_type = objects_by_type(self.problem, self.domain)
        b = self.binding

        def of(types: tuple[str, ...]) -> list[str]:
            names: list[str] = []
            for t in types:
                names += [n for n in by_type.get(t, ()) if n not in names]
            return names

        locs = {o.name: o.loc for o in (*self.domain.constants, *self.problem.objects)}
        scene_boxes = {x.name.lower(): x.name for x in self.scene.boxes}
        scene_poses = {x.name.lower(): x.name for x in self.scene.poses}
        src = self.scene.source or "the scene"
        self.boxes: dict[str, str] = {}
        for name in of(b.box_type(self.domain)):
            if name not in scene_boxes:
                raise InputError(f"box {name!r} has no geometry: the scene {src} has no box of "
                                 f"that name (its boxes: {', '.join(scene_boxes) or 'none'})",
                                 locs.get(name))
            self.boxes[name] = scene_boxes[name]
        self.poses: dict[str, str] = {}
        for name in of(b.pose_type(self.domain)):
            if name not in scene_poses:
                raise InputError(f"pose {name!r} has no geometry: the scene {src} has no pose of "
                                 f"that name (its poses: {', '.join(scene_poses) or 'none'})",
                                 locs.get(name))
            self.poses[name] = scene_poses[name]
        for name in of(b.grasp_type(self.domain)):
            if name not in b.grasps:
                raise InputError(f"grasp {name!r} has no grasp type: add it to 'grasps' in "
                                 f"{b.source} (one of top_x, top_y, front, rear, left, right)",
                                 locs.get(name))

    def _index_facts(self) -> None:
        """Which fact indices say where a box stands (scene box, resolved pose), or what the
        hand holds (scene box, the nominal grasp of the bound grasp type)."""
        loc, hold = self.binding.located, self.binding.holding
        self._located: dict[int, tuple[str, Pose]] = {}
        self._holding: dict[int, Held] = {}
        for i, fact in enumerate(self.task.facts):
            pred, args = fact[0], fact[1:]
            if pred == loc.predicate and args[loc.object_arg] in self.boxes \
                    and args[loc.other_arg] in self.poses:
                self._located[i] = self._placement(args[loc.object_arg], args[loc.other_arg])
            elif pred == hold.predicate and args[hold.object_arg] in self.boxes \
                    and args[hold.other_arg] in self.binding.grasps:
                box = self.boxes[args[hold.object_arg]]
                grasp = self.binding.grasps[args[hold.other_arg]]
                self._holding[i] = Held(box, nominal_grasp(self.scene.box(box),
                                                           Pose(0.0, 0.0, 0.0), grasp))
        self._geo_mask = sum(1 << i for i in (*self._located, *self._holding))
        # Static located facts (a box that never moves) are not in the task: take them from init.
        self._static_located = [
            self._placement(a.args[loc.object_arg].name, a.args[loc.other_arg].name)
            for a in self.problem.init
            if isinstance(a, Atom) and a.predicate == loc.predicate
            and (a.predicate, *(t.name for t in a.args)) not in self.task.fact_index
            and a.args[loc.object_arg].name in self.boxes
        ]

    def _placement(self, box: str, pose: str) -> tuple[str, Pose]:
        """(scene box, its pose) for the PDDL objects `box` and `pose`."""
        name = self.boxes[box]
        return name, self.scene.resolve(self.poses[pose], name)

    # -- states -----------------------------------------------------------------------------
    def state(self, state: int) -> BoxState:
        """The geometric content of a symbolic state: where each box stands, what the hand
        holds. Equal results are the same geometric situation."""
        placements = list(self._static_located)
        held = None
        for i in bits(state & self._geo_mask):
            if i in self._located:
                placements.append(self._located[i])
            else:
                held = self._holding[i]
        return BoxState(tuple(sorted(placements)), held)

    def scene_for(self, state: int | BoxState) -> Scene:
        """The geometric scene of a symbolic state (the held box is not placed)."""
        geo = state if isinstance(state, BoxState) else self.state(state)
        scene = self._scene_cache.get(geo)
        if scene is None:
            scene = self.scene.with_state(geo)
            if len(self._scene_cache) > 4096:
                self._scene_cache.clear()
            self._scene_cache[geo] = scene
        return scene

    # -- operators --------------------------------------------------------------------------
    def step(self, op: Operator) -> Step | None:
        """The geometric step of a ground operator, or None if it moves nothing (kept by the
        operator's name and arguments: the planner asks about the same operators again and
        again)."""
        key = (op.name, op.args)
        if key in self._steps:
            return self._steps[key]
        step = self._step(op)
        self._steps[key] = step
        return step

    def _step(self, op: Operator) -> Step | None:
        ab = self.binding.action(op.name)
        if ab is None:
            return None
        box = self.boxes.get(op.args[ab.object_arg])
        pose_name = self.poses.get(op.args[ab.pose_arg])
        grasp = self.binding.grasps.get(op.args[ab.grasp_arg])
        if box is None or pose_name is None or grasp is None:
            return None
        return Step(ab.kind, box, grasp, self.scene.resolve(pose_name, box))

    def steps(self, plan: Sequence[Operator]) -> list[tuple[int, Step]]:
        """(plan index, step) for the operators of `plan` that move a box."""
        out = []
        for k, op in enumerate(plan):
            s = self.step(op)
            if s is not None:
                out.append((k, s))
        return out
