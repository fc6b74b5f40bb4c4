"""Classifier quality on the benchmark problems' own actions, for one or more checkpoints.

    python -m bench.tamp_classifier --models old.pt,new.pt [--problems bundled|all|a,b]
        [--set SET.yaml] [--per-problem 600] [--seed 0]

The random test scenes of `afp-pddl evaluate` are not the scenes that the planner meets: the
Reorder, Unpack and Swap problems have cupboards and tightly packed trays. This script collects
the (state, action) pairs that an uninformed search (`--predictor none`, which visits the most
states) asks about, draws up to `--per-problem` distinct ones per problem (seeded), labels each
with the real geometric check (the `oracle` predictor: `check_pick` / `check_place` from the
home configuration), and prints AUC, F1, TPR and TNR at 0.5 of every model on them, per problem
and over all. Mirror averaging follows each checkpoint's recommendation, as in the planner.
`--problems` takes the names of the benchmark set (`benchmarks/tamp/set.yaml`, as `bench.tamp`
does): `bundled` (the six of domains/pick-place, the default), `all`, or a comma list;
`--set` another set file of that format (e.g. the random problems of `bench.random_problems`).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


class Recorder:
    """The `none` predictor (p = 1 for all), remembering every (state, operator) it is asked."""

    name = "none"

    def __init__(self, bridge) -> None:
        from afp_pddl.tamp.predictors import PredictorStats

        self.bridge = bridge
        self.stats = PredictorStats()
        self.asked: dict[tuple, tuple[int, object]] = {}

    def predict(self, state: int, ops) -> np.ndarray:
        self.stats.calls += 1
        self.stats.queries += len(ops)
        config = self.bridge.state(state)
        for op in ops:
            if self.bridge.step(op) is not None:
                self.asked.setdefault((config, op.index), (state, op))
        return np.ones(len(ops))


def collect(entry, seed: int, node_limit: int) -> tuple[object, list[tuple[int, object]]]:
    """The problem of a benchmark-set entry and the distinct (state, operator) pairs a `none`
    search asks about."""
    from afp_pddl.tamp.failures import FailureMemory
    from afp_pddl.tamp.search import TampConfig, plan_tamp
    from afp_pddl.tamp.solve import load_problem
    from afp_pddl.tamp.verifier import GeometricVerifier
    from geometry.motion import MotionSettings

    tp = load_problem(ROOT / entry.domain, ROOT / entry.problem,
                      bridge=None if entry.bridge is None else ROOT / entry.bridge)
    rec = Recorder(tp.bridge)
    verifier = GeometricVerifier(tp.bridge, MotionSettings(seed=seed))
    try:
        plan_tamp(tp.task, rec, verifier, TampConfig(seed=seed, node_limit=node_limit),
                  failures=FailureMemory(tp.bridge))
    finally:
        verifier.close()
    return tp, list(rec.asked.values())


def main() -> int:
    from afp_pddl.tamp.predictors import AfpNetPredictor, OraclePredictor
    from geometry.motion import MotionSettings
    from learn.metrics import binary_metrics

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models", required=True, help="comma-separated checkpoints")
    ap.add_argument("--problems", default="bundled")
    ap.add_argument("--set", default=None, metavar="SET.yaml",
                    help="another set file of the benchmark set's format (default "
                         "benchmarks/tamp/set.yaml)")
    ap.add_argument("--per-problem", type=int, default=600)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--node-limit", type=int, default=3000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--share-radius", default="",
                    help="comma-separated radii (m): each model also with latents shared across "
                         "states that differ only beyond it (learn.predictor)")
    args = ap.parse_args()
    models = [f"{m}@{r}" if r else m for m in args.models.split(",")
              for r in ["", *filter(None, args.share_radius.split(","))]]
    labels: dict[str, np.ndarray] = {}
    probs: dict[tuple[str, str], np.ndarray] = {}
    t0 = time.perf_counter()
    from bench.tamp import load_set, select

    entries = load_set() if args.set is None else load_set(Path(args.set))
    for entry in select(entries, args.problems):
        problem = entry.name
        tp, asked = collect(entry, args.seed, args.node_limit)
        rng = np.random.default_rng([args.seed, len(asked)])
        pick = rng.permutation(len(asked))[:args.per_problem]
        sample = [asked[i] for i in sorted(pick)]
        oracle = OraclePredictor(tp.bridge, MotionSettings(seed=args.seed))
        try:
            labels[problem] = np.array([oracle.predict(s, [op])[0] for s, op in sample])
        finally:
            oracle.close()
        for m in models:
            name, _, radius = m.partition("@")
            pred = AfpNetPredictor(tp.bridge, name, threads=args.threads,
                                   share_radius=float(radius) if radius else None)
            probs[(problem, m)] = np.array([pred.predict(s, [op])[0] for s, op in sample])
        print(f"# {problem}: {len(asked)} distinct actions asked, {len(sample)} labelled, "
              f"{labels[problem].mean():.1%} feasible ({time.perf_counter() - t0:.0f} s)",
              file=sys.stderr)

    head = ("problem", "model", "n", "feas%", "AUC", "F1", "TPR", "TNR")
    short = {m: Path(m).name for m in models}
    label = short if len(set(short.values())) == len(models) else {m: m for m in models}
    rows = []
    for problem in [*labels, "all"]:
        y = (np.concatenate(list(labels.values())) if problem == "all" else labels[problem])
        for m in models:
            p = (np.concatenate([probs[(q, m)] for q in labels]) if problem == "all"
                 else probs[(problem, m)])
            if 0 < y.sum() < y.size:
                b = binary_metrics(p, y.astype(np.uint8))
                vals = (f"{b.auc:.3f}", f"{b.f1:.3f}", f"{b.tpr:.3f}", f"{b.tnr:.3f}")
            else:
                vals = ("-",) * 4
            rows.append((problem, label[m], str(y.size), f"{100 * y.mean():.1f}", *vals))
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows, strict=False)]
    for r in (head, *rows):
        print("  ".join(str(x).rjust(w) for x, w in zip(r, widths, strict=False)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
