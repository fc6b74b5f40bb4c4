"""Where a model's errors on a labelled dataset are: the false positives (and false negatives)
by the robot part and the phase of the check that decided the label.

    python -m bench.false_positives --data DIR [--model M] [--threshold 0.5] [--show 20]

The dataset stores only a label's coarse reason (`grasp_collision`, `no_ik`, ...). To say which
part of the robot met what, and on which move, the labeller's check is run again, with the same
seeds, for every scene that holds an error (`learn.labels.label_scene` with a checker that keeps
each check's detail). The labels it gives are checked against the stored ones, so a changed
labeller cannot go unnoticed. A part is a finger, the hand, an arm link (link0-link8) or the held
box; "arm" collisions are the ones that the hand clearances of `geometry.clearance` do not
model. Prints a table per error kind and the most confident errors with their details.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from geometry.grasp_types import GRASP_ORDER
from geometry.robot import ARM_LINK_NAMES
from learn import labels

PHASES = ("at the grasp", "at the place pose", "approach", "lift", "descent", "retreat",
          "transit", "no IK solution")
"""The phases a check's detail can name, in the order they are looked for."""


@dataclass(frozen=True)
class Check:
    """One check as the labeller ran it: feasible or not, its reason and its detail."""

    feasible: bool
    reason: str
    detail: str


class DetailChecker(labels.GeometryChecker):
    """The labeller's real checks, keeping each one's detail string in the order run."""

    def __init__(self) -> None:
        super().__init__()
        self.log: list[Check] = []

    def _check(self, kind, box, grasp, target, seed):
        res = self.result(kind, box, grasp, target, seed)
        reason = "" if res.feasible else str(res.reason)
        self.log.append(Check(bool(res.feasible), reason, res.detail))
        return labels.CheckOutcome(bool(res.feasible), reason)


def part_of(detail: str) -> str:
    """The robot part a check's detail names first: "finger", "hand", "arm" (a link), "held
    box", or "-" when it names none (no IK, a timeout)."""
    m = re.search(r"panda_\w+", detail)
    if m is None:
        return "held box" if " with " in detail else "-"
    name = m.group(0)
    if name in ARM_LINK_NAMES:
        return "arm"
    return "finger" if "finger" in name else "hand"


def phase_of(detail: str) -> str:
    """The phase of a check's detail (`PHASES`), or "other"."""
    for phase in PHASES:
        if phase in detail:
            return phase
    return "other"


def _kind(item_kind) -> str:
    return ("pick", "place")[int(item_kind)]


def relabel(scene_seed: int, n_boxes: int, image_size: int, place_grasps: str, local: float,
            layout: str) -> list[Check]:
    """Every check of one scene, in the order `label_scene` stores its labels."""
    checker = DetailChecker()
    try:
        labels.label_scene(scene_seed, n_boxes, image_size, checker, place_grasps, local, layout)
    finally:
        checker.close()
    return checker.log


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", type=Path, required=True, help="a labelled dataset directory")
    ap.add_argument("--model", default=None, help="checkpoint (default: the packaged weights)")
    ap.add_argument("--threshold", type=float, default=0.5)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--show", type=int, default=20, help="most confident errors to list")
    args = ap.parse_args(argv)

    from afp_pddl.cli.learn_commands import _model_logits
    from learn.calibrate import calibration_of
    from learn.dataset import recorded_local_extent
    from learn.generate import recorded_layout

    ev = _model_logits(argparse.Namespace(model=args.model, data=args.data,
                                          threads=args.threads, mirror=None))
    p = calibration_of(ev.meta, ev.model_path).probabilities(ev.logits)
    data, acts = ev.data, ev.actions
    cfg = data.manifest.get("config") or {}
    n_boxes, size = int(cfg.get("n_boxes", 2)), int(cfg.get("image_size", 64))
    place_grasps = str(cfg.get("place_grasps", "all"))
    local, layout = recorded_local_extent(data.manifest), recorded_layout(data.manifest)
    label = np.asarray(acts.label)
    scene_of = np.asarray(data.item_scene)[acts.item]
    kind_of = np.asarray(data.item_kind)[acts.item]
    said = p >= args.threshold
    errors = {"false positives": np.flatnonzero(said & (label == 0)),
              "false negatives": np.flatnonzero(~said & (label == 1))}
    detail: dict[int, Check] = {}
    for seed in sorted(set(scene_of[np.concatenate(list(errors.values()))].tolist())):
        ks = np.flatnonzero(scene_of == seed)
        log = relabel(int(seed), n_boxes, size, place_grasps, local, layout)
        if len(log) != len(ks) or any(c.feasible != bool(label[k]) for c, k in zip(log, ks,
                                                                                     strict=True)):
            print(f"{args.data}: scene {seed} labels differently now than when the dataset was "
                  f"made; its errors are left out", file=sys.stderr)
            continue
        detail.update({int(k): c for c, k in zip(log, ks, strict=True)})
    print(f"model {ev.model_path}  data {args.data}  threshold {args.threshold:g}  "
          f"{len(label)} actions")
    for name, ks in errors.items():
        known = [int(k) for k in ks if int(k) in detail]
        print(f"\n{name}: {len(ks)} ({len(known)} re-checked)")
        if name == "false positives":
            tally = Counter((_kind(kind_of[k]), detail[k].reason, part_of(detail[k].detail),
                             phase_of(detail[k].detail)) for k in known)
            head = ("kind", "reason", "part", "phase")
        else:  # a feasible check has no detail to sort by: by grasp type instead
            tally = Counter((_kind(kind_of[k]), GRASP_ORDER[int(acts.action[k]) % 6].value)
                            for k in known)
            head = ("kind", "grasp type")
        widths = (5, 18, 8, 0)
        print("     n  " + "  ".join(f"{h:<{w}}" for h, w in zip(head, widths, strict=False)))
        for row, n in tally.most_common():
            print(f"  {n:>4}  " + "  ".join(f"{x:<{w}}" for x, w in zip(row, widths,
                                                                       strict=False)))
        order = sorted(known, key=lambda k: -abs(float(p[k]) - args.threshold))
        for k in order[:args.show]:
            print(f"    p {p[k]:.3f}  {_kind(kind_of[k]):<5}  "
                  f"{GRASP_ORDER[int(acts.action[k]) % 6].value:<6}  "
                  f"{detail[k].detail[:100] or 'feasible'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
