"""Pictures of plans for people: each step, the step that failed, the search that found none.

The PDDL side of `geometry.render`: it turns operators into captions ("step 3 of 6: (pick
green top-y table-front)") and hands the renderer plain names and states.

- `render_result`: the start and the state after each verified step, the held box in the hand
  with its grasp type named; when the result failed, a last picture of the failing step from
  the state before it, with what collided tinted and named (or the step's box, when the step
  failed for want of a grasp, an IK solution or a path), a place's target footprint, and the
  reason in the caption.
- `render_run` (`afp-pddl plan --render`): `render_result` of the verified plan; for a run
  without a plan, the start state and the most frequent failing step of the rejected plans.
- `render_check` (`afp-pddl verify --render`): `render_result` of the plan's check.
- `animate_result` (`--animate OUT`): the whole verified trajectory as a GIF or MP4.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from afp_pddl.errors import InputError, Location
from afp_pddl.planning.task import Operator
from afp_pddl.tamp.bridge import Bridge
from geometry.grasp_types import ActionKind
from geometry.render import Moment, PictureSpec
from geometry.robot import HOME_Q
from geometry.scene import Pose
from geometry.verify import PlanState, StepResult, VerifyResult

if TYPE_CHECKING:
    from afp_pddl.tamp.solve import PlanCheck, TampProblem, TampRun
    from geometry.animate import Animation

ANIMATION_FORMATS = (".gif", ".mp4")


def check_animation_path(path: str | None, option: str = "--animate") -> None:
    """Reject, before any planning, an animation name that cannot be written: an unknown
    extension, or MP4 without imageio's ffmpeg plugin."""
    if path is None:
        return
    suffix = Path(path).suffix.lower()
    if suffix not in ANIMATION_FORMATS:
        raise InputError(f"expected a file name ending in .gif or .mp4, got {path!r}",
                         Location(option))
    if suffix == ".mp4":
        try:
            import imageio_ffmpeg  # noqa: F401
        except ImportError:
            raise InputError("writing MP4 needs the imageio-ffmpeg package (pip install "
                             "imageio-ffmpeg); a .gif name needs nothing more",
                             Location(option)) from None


def _caption(plan: Sequence[Operator], index: int) -> str:
    return f"step {index + 1} of {len(plan)}: {plan[index].label}"


def _hand(state: PlanState | None) -> str:
    held = None if state is None else state.held
    return "hand empty" if held is None else f"holding {held.box} ({held.grasp.type.value})"


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_" else "_" for c in name)


def render_result(bridge: Bridge, plan: Sequence[Operator], result: VerifyResult,
                  out_dir: str | Path, *, width: int = 960, height: int = 400) -> list[Path]:
    """The pictures of a verified (or failed) plan; see the module docstring."""
    from geometry.render import render_pictures

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    start = result.start or PlanState(HOME_Q, bridge.state(bridge.task.init))
    geo = bridge.steps(plan)
    specs = [PictureSpec(out / "step-00-start.png", _moment(start), ("start", _hand(start)))]
    before = start
    for j, sr in enumerate(result.step_results):
        index = geo[j][0] if j < len(geo) else j
        step = sr.step
        if sr.state is None:
            reason = sr.result.reason.value if sr.result.reason is not None else "infeasible"
            specs.append(_failure_spec(sr, result, before,
                                       out / f"step-{index + 1:02d}-infeasible.png",
                                       f"{_caption(plan, index)} is infeasible: {reason}"))
            break
        name = f"step-{index + 1:02d}-{step.kind.value}-{_safe(step.box)}.png"
        specs.append(PictureSpec(out / name, _moment(sr.state),
                                 (_caption(plan, index), _hand(sr.state))))
        before = sr.state
    scene = bridge.scene_for(bridge.task.init).with_state(start.boxes)
    return render_pictures(scene, specs, width=width, height=height)


def _moment(state: PlanState, target: tuple[str, Pose] | None = None) -> Moment:
    return Moment(state.placements, tuple(map(float, state.q)), state.held, target)


def _failure_spec(sr: StepResult, result: VerifyResult, before: PlanState, out: Path,
                  headline: str) -> PictureSpec:
    """The state before the failing step, what collided tinted and named, the reason below."""
    step = sr.step
    collision = result.collision if result.collision is not None else sr.result.collision
    parts = list(collision.names) if collision is not None else [step.box]
    lines = [headline]
    if sr.result.detail:
        lines.append(sr.result.detail)
    lines.append("tinted: " + " and ".join(dict.fromkeys(parts)) + " (the arm as the step "
                 "starts); " + _hand(before))
    target = (step.box, step.pose) if step.kind is ActionKind.PLACE else None
    return PictureSpec(out, _moment(before, target), tuple(lines), tuple(parts))


def render_run(run: TampRun, out_dir: str | Path) -> list[Path]:
    """`render_result` of a solved run; for one without a plan, `render_no_plan`."""
    if run.verified is not None and run.result.plan is not None:
        return render_result(run.problem.bridge, run.result.plan, run.verified, out_dir)
    return render_no_plan(run, out_dir)


def render_no_plan(run: TampRun, out_dir: str | Path) -> list[Path]:
    """The start state, and the most frequent failing step among the rejected plans (from the
    first rejected plan that failed there). Only the start when no plan was rejected."""
    from geometry.render import render_pictures

    bridge = run.problem.bridge
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    init = bridge.state(bridge.task.init)
    why = run.explain() or "no task plan reached the goal"
    status = str(getattr(run.result.status, "value", run.result.status))
    ended = "no plan" if status == "unsolvable" else f"no plan within the {status}"
    start = PlanState(HOME_Q, init)
    specs = [PictureSpec(out / "start.png", _moment(start),
                         (f"{ended}: the start state", why[:160]))]
    scene = bridge.scene_for(init)
    failed = run.result.failed_steps
    if not failed:
        return render_pictures(scene, specs)
    words = [_step_words(bridge, op) for op in failed]
    (what, count), = Counter(words).most_common(1)
    k = words.index(what)
    verdict = run.result.rejected[k]
    res = verdict.result
    sr = res.step_results[-1] if res is not None and res.step_results else None
    before = None
    if res is not None and sr is not None and sr.state is None:
        before = res.step_results[-2].state if len(res.step_results) > 1 else res.start
    if res is None or sr is None or before is None:
        return render_pictures(scene, specs)
    head = (f"{ended}: {count} of {len(failed)} rejected plans failed at {what}, e.g. "
            f"{failed[k].label}: {sr.result.reason.value if sr.result.reason else 'infeasible'}")
    specs.append(_failure_spec(sr, res, before, out / "most-frequent-failure.png", head))
    return render_pictures(scene, specs)


def _step_words(bridge: Bridge, op: Operator) -> str:
    """'a pick of red': how the failures of one kind of step are counted together."""
    step = bridge.step(op)
    return op.label if step is None else f"a {step.kind.value} of {step.box}"


def render_check(tp: TampProblem, plan: Sequence[Operator], check: PlanCheck,
                 out_dir: str | Path) -> list[Path]:
    """`render_result` of a plan checked by `verify_plan` (nothing for a symbolically invalid
    plan: there is no geometric result to draw)."""
    verdict = check.verdict
    if verdict is None or verdict.result is None:
        return []
    return render_result(tp.bridge, plan, verdict.result, out_dir)


def animate_result(bridge: Bridge, plan: Sequence[Operator], result: VerifyResult,
                   out: str | Path) -> Animation:
    """The trajectory of `result` (its feasible steps) as an animation, captioned by step."""
    from geometry.animate import write_animation

    geo = bridge.steps(plan)
    captions = [_caption(plan, index) for index, _ in geo]
    start = result.start
    scene = bridge.scene_for(bridge.task.init)
    if start is not None:
        scene = scene.with_state(start.boxes)
    return write_animation(scene, result, out, captions)


def write_pictures(bridge: Bridge, plan: Sequence[Operator] | None,
                   result: VerifyResult | None, *, render: str | None, animate: str | None,
                   run: TampRun | None = None) -> list[str]:
    """What `--render DIR` and `--animate OUT` ask for, as lines to print ("wrote ...").

    With a run and no verified plan: the no-plan pictures, and no animation."""
    lines: list[str] = []
    if render:
        if run is not None and run.verified is None:
            paths = render_no_plan(run, render)
        elif result is not None and plan is not None:
            paths = render_result(bridge, plan, result, render)
        else:
            paths = []
        lines += [f"wrote {p}" for p in paths]
    if animate:
        if result is not None and plan is not None and result.ok:
            a = animate_result(bridge, plan, result, animate)
            lines.append(f"wrote {a.path} ({a.frames} frames, {a.seconds:.1f} s, "
                         f"{a.bytes / 1024:.0f} kB)")
        else:
            lines.append(f"no animation written to {animate}: there is no feasible trajectory")
    return lines
