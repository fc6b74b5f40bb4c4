"""Geometric verification of task plans for the TAMP search, with a verified-prefix cache.

`GeometricVerifier.verify(plan)` maps the plan's pick/place operators to geometric steps
(through the bridge) and replays them with `geometry.verify.verify` in one reused PyBullet
world. Every verified step's end state (arm configuration, held grasp, box poses) is cached
under the plan prefix that led to it: a later task plan that starts with the same operators
starts its check where that prefix ended, and only its new steps count as motion-planning
calls. (A prefix that ends with a pick is not reused, so that the verifier can still re-sample
that pick's grasp if the place after it fails.) Operators that move no box are skipped.

Pre-check (`precheck`, the TAMP search's verifier): the local parts of every step (IK at the
grasp and place poses, the straight approach, lift, descent and retreat) are checked for the
whole plan first, with the transits and transfers between them taken as given
(`geometry.verify`, "Local parts only"); only a plan whose every step passes goes on to the
full replay, which plans the motions. The local parts are what fails most often and cost a
fraction of a planned motion, so a plan that fails locally at step k is rejected without
planning the motions of steps 0..k-1. The pre-check reaches the states of the full replay
while the replay's transits succeed at their first grasp candidate; where one does not, the
replay tries the next candidate and may go another way, and the verdict is then the
pre-check's: a failure found with the same sampling, at a step no earlier. The states the
pre-check reaches are cached apart from the verified ones, under the same prefix keys, so a
later plan's pre-check continues from its longest pre-checked prefix.

The verdict's `result` covers every geometric step of the plan, the cached ones included.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Self

from afp_pddl.planning.task import Operator
from afp_pddl.tamp.bridge import Bridge
from afp_pddl.tamp.search_result import Verdict
from geometry.grasp_types import ActionKind
from geometry.motion import DEFAULT_MOTION, MotionSettings
from geometry.robot import HOME_Q
from geometry.verify import PlanState, Step, StepResult, VerifyResult, verify
from geometry.world import World


class GeometricVerifier:
    """Verifies complete task plans geometrically (see module docstring)."""

    def __init__(self, bridge: Bridge, motion: MotionSettings = DEFAULT_MOTION, *,
                 cache: bool = True, precheck: bool = False):
        self.bridge = bridge
        self.motion = motion
        self.use_cache = cache
        self.precheck = precheck
        self.scene = bridge.scene_for(bridge.task.init)
        self._start = PlanState(HOME_Q.astype(float), bridge.state(bridge.task.init))
        self._world = World(self.scene)
        self._cache: dict[tuple[int, ...], tuple[PlanState, list[StepResult]]] = {}
        # the states that the pre-check reached (local parts only), apart from the verified
        self._local_cache: dict[tuple[int, ...], tuple[PlanState, list[StepResult]]] = {}

    @property
    def world(self) -> World:
        """The PyBullet world the plans are replayed in (its `n_checks` counts the collision
        checks)."""
        return self._world

    def reseed(self, seed: int) -> None:
        """Draw the checks of later plans from `seed` (a new sampling round): a step that
        failed is sampled anew when a plan asks for it again. The cached prefixes stay: a
        prefix verified feasible, or passed by the pre-check, stays so whatever the seed."""
        self.motion = replace(self.motion, seed=seed)

    def close(self) -> None:
        self._world.close()

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def verify(self, plan: Sequence[Operator]) -> Verdict:
        """Replay `plan` (task operators, applicable in order from the initial state) with
        the motion planner from the home configuration under `self.motion`, continuing from
        the longest cached prefix that ends with a place (with `precheck`, the local parts of
        the plan first). The verdict says whether every step is feasible, else the first
        infeasible one (`failed_index`, into `plan`), why (`reason`, `detail`) and what
        collided; `result` holds every step's trajectory and end state; `motion_calls` counts
        only the steps checked in this call, `local_checks` those of the pre-check."""
        t0 = time.perf_counter()
        geo = self.bridge.steps(plan)  # (plan index, step)
        # prefix keys (quadratic in the plan's length: only for the cache)
        keys = [tuple(op.index for op in plan[: idx + 1]) for idx, _ in geo] \
            if self.use_cache else []
        local: VerifyResult | None = None
        resume: dict = {}
        if self.precheck and self.motion.transits:
            local = self._replay(geo, keys, self._local_cache,
                                 replace(self.motion, transits=False))
            resume, local.resumes = local.resumes, {}   # the searches go on in the replay
            if not local.ok and not local.timed_out:
                return self._verdict(geo, local, t0, local_checks=local.n_motion_calls,
                                     prechecked=True)
        res = self._replay(geo, keys, self._cache, self.motion, resume)
        return self._verdict(geo, res, t0, motion_calls=res.n_motion_calls,
                             infeasible_motions=res.n_infeasible,
                             local_checks=0 if local is None else local.n_motion_calls)

    def _replay(self, geo: list[tuple[int, Step]], keys: list[tuple[int, ...]],
                cache: dict[tuple[int, ...], tuple[PlanState, list[StepResult]]],
                motion: MotionSettings, resume: dict | None = None) -> VerifyResult:
        """The replay of the geometric steps `geo` under `motion`, from the longest prefix in
        `cache` that ends with a place (going on from the pre-check's candidate searches
        `resume`, where they match); the states it reaches join `cache`. The result covers the
        whole plan; its counters, the steps checked in this call."""
        prior: list[StepResult] = []
        start_at, state = 0, self._start
        if self.use_cache:
            for j in range(len(geo) - 1, -1, -1):
                hit = cache.get(keys[j])
                if hit is not None and geo[j][1].kind is ActionKind.PLACE:
                    start_at, (state, prior) = j + 1, hit
                    break
        rest = [s for _, s in geo[start_at:]]
        res = verify(self.scene, rest, start=state, motion=motion, first_index=start_at,
                     world=self._world, resume=resume)
        results = list(prior)
        for j, sr in enumerate(res.step_results):
            if sr.state is None:
                break
            results.append(sr)
            if self.use_cache:
                cache[keys[start_at + j]] = (sr.state, list(results))
        return res.after(list(prior), self._start)

    @staticmethod
    def _verdict(geo: list[tuple[int, Step]], full: VerifyResult, t0: float,
                 **counts) -> Verdict:
        """The verdict of the replay `full` of `geo`, timed from `t0` (both passes)."""
        verdict = Verdict(full.ok, time=time.perf_counter() - t0, reason=full.reason,
                          detail=full.detail, collision=full.collision, blocked=full.blocked,
                          result=full, **counts)
        if not full.ok:
            assert full.failed_step is not None   # a failed replay names its step
            verdict.failed_index = geo[full.failed_step][0]
        return verdict
