"""``afp-pddl recheck DOMAIN PROBLEM TRAJ.json``: replay a trajectory file (``plan
--trajectory``, ``verify --trajectory``) in a fresh world of the problem's scene with the
independent collision check of `geometry.trajectory.recheck`.

It exits OK when the trajectory is clean; NO_PLAN with the first defect (the step, the segment,
the state and what collided, or which pick, release or join is wrong); BAD_INPUT for a file
that is not a trajectory of this problem's boxes (the message names the file, the line and
column of a JSON syntax error, or the key that is wrong and what was expected).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from afp_pddl.cli.exit_codes import ExitCode
from afp_pddl.cli.problem_args import add_problem_files, add_scene_files
from afp_pddl.errors import InputError, Location

MAX_JOINT = 10.0
"""Joint values beyond this many radians are no Panda configuration (its limits are within
pi); the check refuses them as bad input."""


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add ``recheck`` to the ``afp-pddl`` command line."""
    r = subparsers.add_parser(
        "recheck", help="re-check a trajectory file for collisions, independently",
        description="Replay a trajectory file (written by plan or verify --trajectory) in "
                    "the problem's scene with an independent collision check (pairwise "
                    "closest points, 1 cm / 1 degree resolution) and check that each box is "
                    "picked where it stands and released at one of the scene's poses. Exit "
                    "codes: 0 clean, 1 a defect (the first is printed), 2 bad input.")
    add_problem_files(r)
    r.add_argument("trajectory", metavar="TRAJ.json")
    add_scene_files(r)
    r.set_defaults(func=recheck_command)


def recheck_command(args: argparse.Namespace) -> int:
    """Handler of ``afp-pddl recheck``."""
    from afp_pddl.tamp.solve import load_problem
    from geometry.trajectory import recheck

    tp = load_problem(args.domain, args.problem, scene=args.scene, bridge=args.bridge)
    scene = tp.bridge.scene
    data = read_json(args.trajectory)
    steps, segments = parse_trajectory(data, args.trajectory, scene)
    name = args.trajectory
    for k, step in enumerate(steps):
        if step.kind.value == "place" and not _at_a_named_pose(scene, step):
            print(f"{name}: step {k + 1} (place {step.box}): the target {step.pose} is none "
                  "of the scene's poses")
            return ExitCode.NO_PLAN
    init = tp.bridge.state(tp.task.init)
    issue = recheck(tp.bridge.scene_for(init), steps, segments, held=init.held)
    if issue is not None:
        st = steps[issue.step]
        print(f"{name}: step {issue.step + 1} ({st.kind.value} {st.box}), segment "
              f"{issue.segment}, state {issue.index}: {issue.kind.replace('_', ' ')}: "
              f"{issue.detail}")
        return ExitCode.NO_PLAN
    if data["ok"] is False:
        print(f"{name}: the first {len(steps)} steps are clean, but the trajectory ends where "
              f"its plan failed (step {data.get('failed_step')}: {data.get('reason')})")
        return ExitCode.NO_PLAN
    states = sum(len(seg.path) for segs in segments for seg in segs)
    print(f"{name}: clean: {len(steps)} steps, {states} waypoints re-checked")
    return ExitCode.OK


def read_json(path: str) -> dict:
    """The JSON object in ``path``; an `InputError` at the line and column of a syntax error."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read file: {exc.strerror or exc}", Location(path)) from None
    except UnicodeDecodeError as exc:
        raise InputError(f"not UTF-8 text (byte {exc.start})", Location(path)) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"not JSON: {exc.msg}", Location(path, exc.lineno, exc.colno)) from None
    except RecursionError:
        raise InputError("not a trajectory: nested too deeply", Location(path)) from None
    if not isinstance(data, dict):
        raise InputError("expected a JSON object (a trajectory file)", Location(path))
    return data


def parse_trajectory(data: dict, path: str, scene):
    """The geometric steps and their segments of a trajectory dict (`geometry.trajectory`'s
    format), every field checked; boxes must be the scene's."""
    from geometry.trajectory import FORMAT

    loc = Location(path)
    if data.get("format") != FORMAT:
        raise InputError(f"expected {FORMAT!r}, got {_short(data.get('format'))}", loc,
                         key="format")
    if not isinstance(data.get("ok"), bool):
        raise InputError("expected true or false", loc, key="ok")
    raw_steps = data.get("steps")
    if not isinstance(raw_steps, list):
        raise InputError("expected a list of steps", loc, key="steps")
    steps, segments = [], []
    for k, raw in enumerate(raw_steps):
        step, segs = _step(raw, f"steps[{k}]", loc, scene)
        steps.append(step)
        segments.append(segs)
    return steps, segments


def _step(raw, key: str, loc: Location, scene):
    from geometry.actions import Segment
    from geometry.grasp_types import ActionKind, GraspType
    from geometry.verify import Step

    if not isinstance(raw, dict):
        raise InputError("expected an object", loc, key=key)
    kind = _choice(raw.get("kind"), ActionKind, f"{key}.kind", loc)
    box = raw.get("box")
    names = [b.name for b in scene.boxes]
    if box not in names:
        raise InputError(f"expected a box of the scene ({', '.join(names)}), got {_short(box)}",
                         loc, key=f"{key}.box")
    grasp = _choice(raw.get("grasp"), GraspType, f"{key}.grasp", loc)
    pose = _pose(raw.get("pose"), f"{key}.pose", loc)
    raw_segs = raw.get("segments")
    if not isinstance(raw_segs, list) or not raw_segs:
        raise InputError("expected a non-empty list of segments", loc, key=f"{key}.segments")
    segs = []
    for j, s in enumerate(raw_segs):
        skey = f"{key}.segments[{j}]"
        if not isinstance(s, dict) or not isinstance(s.get("name"), str):
            raise InputError("expected an object with a name", loc, key=skey)
        holding = s.get("holding")
        if holding is not None and holding not in names:
            raise InputError(f"expected null or a box of the scene, got {_short(holding)}",
                             loc, key=f"{skey}.holding")
        grasp_of = _grasp(s, skey, loc) if holding is not None else None
        path = _path(s.get("q"), f"{skey}.q", loc)
        segs.append(Segment(s["name"], path, holding, grasp_of))
    return Step(kind, box, grasp, pose), segs


def _grasp(s: dict, key: str, loc: Location):
    import numpy as np

    from geometry.grasp_types import GraspType
    from geometry.grasps import Grasp

    gtype = _choice(s.get("grasp_type"), GraspType, f"{key}.grasp_type", loc)
    m = s.get("box_T_hand")
    if not (isinstance(m, list) and len(m) == 4 and all(
            isinstance(r, list) and len(r) == 4 and all(_finite(x) for x in r) for r in m)):
        raise InputError("expected a 4x4 matrix of finite numbers", loc, key=f"{key}.box_T_hand")
    T = np.array(m, float)
    if not (np.allclose(T[3], (0, 0, 0, 1)) and np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3),
                                                               atol=1e-6)):
        raise InputError("expected a rigid transform (rotation and translation)", loc,
                         key=f"{key}.box_T_hand")
    return Grasp(gtype, T)


def _path(q, key: str, loc: Location) -> list:
    import numpy as np

    if not isinstance(q, list) or not q:
        raise InputError("expected a non-empty list of joint configurations", loc, key=key)
    out = []
    for i, row in enumerate(q):
        if not (isinstance(row, list) and len(row) == 7
                and all(_finite(x) and abs(x) <= MAX_JOINT for x in row)):
            raise InputError(f"expected 7 joint values (radians, at most {MAX_JOINT:g} in size)",
                             loc, key=f"{key}[{i}]")
        out.append(np.array(row, float))
    return out


def _pose(raw, key: str, loc: Location):
    from geometry.scene import Pose

    if not (isinstance(raw, dict) and all(_finite(raw.get(c)) and abs(raw[c]) < 1e3
                                          for c in ("x", "y", "z", "yaw"))):
        raise InputError("expected {x, y, z, yaw}: finite numbers (metres, radians)", loc,
                         key=key)
    return Pose(float(raw["x"]), float(raw["y"]), float(raw["z"]), float(raw["yaw"]))


def _choice(value, enum, key: str, loc: Location):
    try:
        return enum(value)
    except (ValueError, TypeError):
        known = ", ".join(e.value for e in enum)
        raise InputError(f"expected one of {known}, got {_short(value)}", loc,
                         key=key) from None


def _finite(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def _short(value) -> str:
    text = json.dumps(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _at_a_named_pose(scene, step) -> bool:
    """Whether a place step's target is where the box stands at one of the scene's poses."""
    from geometry.trajectory import POSE_MATCH

    for named in scene.poses:
        try:
            at = scene.resolve(named, step.box)
        except KeyError:
            continue
        turn = abs(math.remainder(at.yaw - step.pose.yaw, 2 * math.pi))
        if math.dist(at.position, step.pose.position) <= POSE_MATCH and turn <= math.radians(1):
            return True
    return False
