"""The planner's prediction work alone: record the AFP-Net calls of one planner run per problem,
then time them again on fresh predictors and print a table.

    python -m bench.prediction_replay --problems unpack-side-3,swap-side-4,swap-5 --repeats 7

The planner's own `time_prediction` also holds the cache misses that motion planning between
calls causes and shifts with the machine's load; a replay of the same calls in a row, best of
`--repeats`, each on a fresh predictor (empty caches, as at a run's start), measures the
prediction code itself, so two versions of it can be compared on one machine.
"""

from __future__ import annotations

import argparse
import time

from bench.tamp import ROOT, load_set, markdown, select


def record(entry, seed: int) -> tuple[object, list]:
    """(the problem's bridge, the (state, ops) of every AFP-Net call of one planner run)."""
    import afp_pddl.tamp.predictors as predictors
    from afp_pddl.tamp.solve import load_problem, solve

    tp = load_problem(ROOT / entry.domain, ROOT / entry.problem,
                      bridge=ROOT / entry.bridge if entry.bridge else None)
    calls: list = []
    original = predictors.AfpNetPredictor.predict

    def recording(self, state, ops):
        calls.append((state, list(ops)))
        return original(self, state, ops)

    predictors.AfpNetPredictor.predict = recording
    try:
        solve(tp, predictor="afpnet", seed=seed, time_limit=120)
    finally:
        predictors.AfpNetPredictor.predict = original
    return tp.bridge, calls


def replay(bridge, calls: list, repeats: int) -> float:
    """The least time (s) of `repeats` replays of `calls`, each on a fresh predictor."""
    from afp_pddl.tamp.predictors import AfpNetPredictor

    best = float("inf")
    for _ in range(repeats):
        predictor = AfpNetPredictor(bridge)
        t0 = time.perf_counter()
        for state, ops in calls:
            predictor.predict(state, ops)
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problems", default="unpack-side-3,swap-side-4,swap-5,unpack-5,swap-2",
                    help="problems of benchmarks/tamp/set.yaml, comma-separated, or 'all'")
    ap.add_argument("--seed", type=int, default=0, help="the planner run's seed")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args(argv)
    rows = []
    for entry in select(load_set(), args.problems):
        if not entry.feasible:
            continue
        bridge, calls = record(entry, args.seed)
        best = replay(bridge, calls, args.repeats)  # the planner's threads (one)
        queries = sum(len(ops) for _, ops in calls)
        rows.append((entry.name, len(calls), queries, f"{1e3 * best:.1f}",
                     f"{1e6 * best / max(queries, 1):.0f}"))
    print(markdown(("problem", "predict calls", "queries", "best ms", "us per query"), rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
