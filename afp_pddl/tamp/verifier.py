"""Geometric verification of task plans for the TAMP search, with a verified-prefix cache.

`GeometricVerifier.verify(plan)` maps the plan's pick/place operators to geometric steps
(through the bridge) and replays them with `geometry.verify.verify` in one reused PyBullet
world. Every verified step's end state (arm configuration, held grasp, box poses) is cached
under the plan prefix that led to it: a later task plan that starts with the same operators
starts its check where that prefix ended, and only its new steps count as motion-planning
calls. (A prefix that ends with a pick is not reused, so that the verifier can still re-sample
that pick's grasp if the place after it fails.) Operators that move no box are skipped.

The verdict's `result` covers every geometric step of the plan, the cached ones included.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Self

from afp_pddl.planning.task import Operator
from afp_pddl.tamp.bridge import Bridge
from afp_pddl.tamp.search import Verdict
from geometry.grasp_types import ActionKind
from geometry.motion import DEFAULT_MOTION, MotionSettings
from geometry.robot import HOME_Q
from geometry.verify import PlanState, StepResult, verify
from geometry.world import World


class GeometricVerifier:
    """Verifies complete task plans geometrically (see module docstring)."""

    def __init__(self, bridge: Bridge, motion: MotionSettings = DEFAULT_MOTION, *,
                 cache: bool = True):
        self.bridge = bridge
        self.motion = motion
        self.use_cache = cache
        self.scene = bridge.scene_for(bridge.task.init)
        self._start = PlanState(HOME_Q.astype(float), bridge.state(bridge.task.init))
        self._world = World(self.scene)
        self._cache: dict[tuple[int, ...], tuple[PlanState, list[StepResult]]] = {}

    def close(self) -> None:
        self._world.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def verify(self, plan: Sequence[Operator]) -> Verdict:
        """Replay `plan` (task operators, applicable in order from the initial state) with
        the motion planner from the home configuration under `self.motion`, continuing from
        the longest cached prefix that ends with a place. The verdict says whether every
        step is feasible, else the first infeasible one (`failed_index`, into `plan`), why
        (`reason`, `detail`) and what collided; `result` holds every step's trajectory and
        end state; `motion_calls` counts only the steps checked in this call."""
        geo = self.bridge.steps(plan)  # (plan index, step)
        # prefix keys (quadratic in the plan's length: only for the cache)
        keys = [tuple(op.index for op in plan[: idx + 1]) for idx, _ in geo] \
            if self.use_cache else []
        # longest cached prefix of geometric steps, not ending with a pick
        prior: list[StepResult] = []
        start_at, state = 0, self._start
        if self.use_cache:
            for j in range(len(geo) - 1, -1, -1):
                hit = self._cache.get(keys[j])
                if hit is not None and geo[j][1].kind is ActionKind.PLACE:
                    start_at, (state, prior) = j + 1, hit
                    break
        rest = [s for _, s in geo[start_at:]]
        res = verify(self.scene, rest, start=state, motion=self.motion, first_index=start_at,
                     world=self._world)
        results = list(prior)
        for j, sr in enumerate(res.step_results):
            if sr.state is None:
                break
            results.append(sr)
            if self.use_cache:
                self._cache[keys[start_at + j]] = (sr.state, list(results))
        full = res.after(list(prior), self._start)
        verdict = Verdict(full.ok, motion_calls=res.n_motion_calls,
                          infeasible_motions=res.n_infeasible, time=res.time,
                          reason=full.reason, detail=full.detail, collision=full.collision,
                          result=full)
        if not full.ok:
            assert full.failed_step is not None   # a failed replay names its step
            verdict.failed_index = geo[full.failed_step][0]
        return verdict
