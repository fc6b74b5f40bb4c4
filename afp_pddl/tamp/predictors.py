"""Feasibility predictors: how likely a ground pick/place is to be geometrically feasible.

The TAMP search asks `predict(state, ops)` once per expansion, for all children at once, and
orders its queue by (cost, -p). Three predictors share the interface:

- `none`: always 1, the paper's baseline (the search then knows no geometry until it verifies).
- `oracle`: asks the geometric action check itself (`geometry.actions.check_action` from the
  home configuration, the held box with the nominal grasp of its type at the target). An upper
  bound on what a classifier can give, and a test tool; its checks are counted apart from
  motion planning.
- `afpnet`: AFP-Net (the packaged default weights or `--model`), through `learn.predictor`.

Operators that move no box (not bound in bridge.yaml) get p = 1. Predictors never drop a node:
a low p only delays it, so the search stays complete.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import numpy as np

from afp_pddl.errors import InputError
from afp_pddl.planning.task import Operator
from geometry.state import BoxState

if TYPE_CHECKING:
    from afp_pddl.tamp.bridge import Bridge
    from geometry.motion import MotionSettings


class FeasibilityPredictor(Protocol):
    name: str

    def predict(self, state: int | BoxState, ops: Sequence[Operator]) -> np.ndarray:
        """Probabilities in [0, 1], one per operator applicable in `state` (a symbolic state
        of the task, or the geometric state it maps to)."""


@dataclass
class PredictorStats:
    calls: int = 0
    queries: int = 0
    time: float = 0.0
    geometric_checks: int = 0  # oracle only


class NonePredictor:
    """p = 1 for every action: the search without a feasibility heuristic."""

    name = "none"

    def __init__(self) -> None:
        self.stats = PredictorStats()

    def predict(self, state: int | BoxState, ops: Sequence[Operator]) -> np.ndarray:
        self.stats.calls += 1
        self.stats.queries += len(ops)
        return np.ones(len(ops))


class OraclePredictor:
    """p in {0, 1} from the real geometric check of the single action (see module doc)."""

    name = "oracle"

    def __init__(self, bridge: Bridge, motion: MotionSettings | None = None):
        """`motion`: the seed, OMPL budget and planner of every check (the seed is the same
        for all of them: a check depends only on the configuration and the action)."""
        from geometry.motion import MotionSettings
        from geometry.world import World  # heavy import only when used

        self.bridge = bridge
        self.motion = motion if motion is not None else MotionSettings()
        self.stats = PredictorStats()
        self._world = World(bridge.scene.with_placements({}))
        self._cache: dict[tuple[BoxState, int], float] = {}

    def close(self) -> None:
        self._world.close()

    def predict(self, state: int | BoxState, ops: Sequence[Operator]) -> np.ndarray:
        t0 = time.perf_counter()
        self.stats.calls += 1
        self.stats.queries += len(ops)
        config = state if isinstance(state, BoxState) else self.bridge.state(state)
        out = np.ones(len(ops))
        for i, op in enumerate(ops):
            key = (config, op.index)
            p = self._cache.get(key)
            if p is None:
                if self.motion.passed():
                    break  # out of time: the rest stay unchecked (p = 1); the search stops
                p = self._check(config, op)
                if not self.motion.passed():  # else its budget may have been cut short
                    self._cache[key] = p
            out[i] = p
        self.stats.time += time.perf_counter() - t0
        return out

    def _check(self, config: BoxState, op: Operator) -> float:
        from geometry.actions import check_action
        from geometry.robot import HOME_Q

        step = self.bridge.step(op)
        if step is None:
            return 1.0
        world = self._world
        world.reset(self.bridge.scene_for(config))
        world.set_q(HOME_Q)
        self.stats.geometric_checks += 1
        res = check_action(world, step.kind, step.box, step.grasp, HOME_Q, target=step.pose,
                           motion=self.motion.capped())
        return 1.0 if res.feasible else 0.0


PLANNER_THREADS = 1
"""Torch threads for the planner's predictions: its batches are small (one node's children), so
a second thread gains little on an idle machine and, on a busy one, costs many times what it
gains (threads spin-waiting for a core); see bench/RESULTS.md."""


SHARE_RADIUS = 0.25
"""The planner's `learn.predictor` share radius (m): AFP-Net's latent of a box at a pose is
reused across search states that differ only in boxes farther than this from the pose. On the
benchmark set (2 seeds) it rejects as many task plans as 0.35 m on every solved problem but
Swap-5 (3 against 9), with less prediction time on most (in all 21.8 against 26.4 s); on the
benchmark problems' own actions its AUC is 0.966 against 0.967 with exact keys (0.35 m: 0.967;
the largest loss on one problem, swap-high-3, 0.021, about one standard error). See
bench/RESULTS.md, "Shared latents"."""


class AfpNetPredictor:
    """AFP-Net through `learn.predictor.AfpPredictor` (latents cached per geometric state, box
    and pose: the bridge's `BoxState` of the node keys the cache)."""

    name = "afpnet"

    def __init__(self, bridge: Bridge, model: str | None = None, *,
                 threads: int | None = PLANNER_THREADS, mirror: bool | None = None,
                 share_radius: float | None = SHARE_RADIUS):
        """`mirror`: mirror averaging (None: as the checkpoint recommends); `share_radius`:
        latents shared across states that differ only beyond it (`learn.predictor`; None or
        0: exact keys)."""
        try:
            from learn.predictor import AfpPredictor
        except ImportError as exc:  # pragma: no cover - learn is part of the distribution
            raise InputError(f"AFP-Net is unavailable: {exc}") from None
        self.bridge = bridge
        # None or a packaged name: resolved there
        self.model = AfpPredictor(model, threads=threads, mirror=mirror,
                                  share_radius=share_radius or None)
        self.stats = PredictorStats()

    def predict(self, state: int | BoxState, ops: Sequence[Operator]) -> np.ndarray:
        t0 = time.perf_counter()
        self.stats.calls += 1
        self.stats.queries += len(ops)
        out = np.ones(len(ops))
        geo = state if isinstance(state, BoxState) else self.bridge.state(state)
        scene = self.bridge.scene_for(geo)
        queries, where = [], []
        for i, op in enumerate(ops):
            step = self.bridge.step(op)
            if step is None:
                continue
            queries.append((step.box, step.pose, step.kind, step.grasp))
            where.append(i)
        if queries:
            out[where] = self.model.predict(scene, queries, geo)
        self.stats.time += time.perf_counter() - t0
        return out


class CachedPredictor:
    """Another predictor with a bounded cache of its answers, keyed by (geometric state,
    operator): a prediction depends only on where the boxes stand and what the hand holds, so
    a query asked again (the same state by another symbolic route, a plan scored twice) costs
    a dictionary lookup. The misses of one call go to the inner predictor in one batch."""

    def __init__(self, inner: FeasibilityPredictor, bridge: Bridge, maxsize: int = 1 << 16):
        self.inner, self.bridge, self.maxsize = inner, bridge, maxsize
        self.name = inner.name
        self._cache: dict[tuple[BoxState, int], float] = {}

    @property
    def stats(self) -> PredictorStats | None:
        return getattr(self.inner, "stats", None)

    def close(self) -> None:
        close = getattr(self.inner, "close", None)
        if close is not None:
            close()

    def predict(self, state: int | BoxState, ops: Sequence[Operator]) -> np.ndarray:
        geo = state if isinstance(state, BoxState) else self.bridge.state(state)
        out = np.empty(len(ops))
        miss = []
        for i, op in enumerate(ops):
            p = self._cache.get((geo, op.index))
            if p is None:
                miss.append(i)
            else:
                out[i] = p
        if miss:
            if len(self._cache) + len(miss) > self.maxsize:
                self._cache.clear()
            fresh = self.inner.predict(geo, [ops[i] for i in miss])
            for i, p in zip(miss, fresh, strict=True):
                out[i] = self._cache[(geo, ops[i].index)] = float(p)
        return out


PREDICTORS = ("none", "oracle", "afpnet")


def make_predictor(name: str, bridge: Bridge | None, *, motion: MotionSettings | None = None,
                   model: str | None = None, mirror: bool | None = None,
                   share_radius: float | None = SHARE_RADIUS) -> FeasibilityPredictor:
    """The feasibility predictor `name` (one of `PREDICTORS`) for the problem of `bridge`.

    `none` needs no bridge; `oracle` checks each action with the motion planner under `motion`
    (seed, OMPL budget, planner; the defaults when None); `afpnet` loads `model` (a checkpoint
    path or a packaged name, "default" or "small"; None: the default weights) and averages with
    the mirror image as `mirror` says (None: as its checkpoint recommends), sharing latents
    across states that differ only beyond `share_radius` metres of an item (None or 0: never).
    An unknown name, or
    a geometric predictor without a bridge (the problem has no scene), is an InputError."""
    if name == "none":
        return NonePredictor()
    if bridge is None:
        raise InputError(f"--predictor {name} needs a scene: the problem has no scene file")
    if name == "oracle":
        return OraclePredictor(bridge, motion)
    if name == "afpnet":
        return AfpNetPredictor(bridge, model, mirror=mirror, share_radius=share_radius)
    raise InputError(f"unknown predictor {name!r}; expected one of {', '.join(PREDICTORS)}")
