"""Label noise: the same scenes labelled again with other check seeds; how often labels differ.

    python -m bench.label_noise [--first 100000] [--scenes 30]

Every scene is labelled three times (every place grasp) with three independent streams of check
seeds (IK restarts, grasp candidates, OMPL); a label "disagrees" when the three are not all
equal. Prints the share per action (kind x grasp type) and the most common reason patterns.
The scenes and targets are the same in all three: only the checks' randomness changes.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from geometry.grasp_types import GRASP_ORDER
from learn import labels

STREAMS = (labels.CHECK_STREAM, 0x1111, 0x2222)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--first", type=int, default=100_000, help="first scene seed")
    ap.add_argument("--scenes", type=int, default=30)
    args = ap.parse_args()
    t0 = time.perf_counter()
    acts, labs, reasons = [], [], []
    default = labels.CHECK_STREAM
    try:
        for seed in range(args.first, args.first + args.scenes):
            runs = []
            for stream in STREAMS:
                labels.CHECK_STREAM = stream
                runs.append(labels.label_scene(seed, 2, 64, place_grasps="all"))
            acts.extend(runs[0].action.tolist())
            labs.extend(zip(*(r.label.tolist() for r in runs), strict=False))
            reasons.extend(zip(*(r.reason for r in runs), strict=False))
    finally:
        labels.CHECK_STREAM = default
    a, y = np.array(acts), np.array(labs)
    differ = y.min(1) != y.max(1)
    print(f"{len(a)} labels of {args.scenes} scenes, three labellings, "
          f"{time.perf_counter() - t0:.0f} s; {100 * differ.mean():.2f}% disagree")
    print(f"{'action':<14} {'n':>5} {'feasible':>9} {'disagree':>9}")
    for k in sorted(set(acts)):
        m = a == k
        kind = "pick" if k < len(GRASP_ORDER) else "place"
        print(f"{kind + ' ' + GRASP_ORDER[k % len(GRASP_ORDER)].value:<14} {m.sum():>5} "
              f"{y[m, 0].mean():>9.2f} {differ[m].mean():>9.3f}")
    print("reason patterns of the disagreeing labels:",
          Counter(r for r, d in zip(reasons, differ, strict=False) if d).most_common(8))


if __name__ == "__main__":
    main()
