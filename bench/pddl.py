"""Parse + ground time per problem of the PDDL corpus, ours beside pyperplan's, in one run.

    python -m bench.pddl [--corpus benchmarks/pddl] [--repeat 5] [--large] [--cold]
                         [--only SUBSTRING ...]

For every problem: our parse time (lexer, parser, semantic checks) and grounding time
(relaxed reachability to the compact task, then relevance pruning), pyperplan 2.1's parse and
ground through its Python API (`pyperplan.planner._parse`/`_ground`, which also removes
irrelevant operators but does no reachability analysis), the ground action counts of both, and
the speed-up (pyperplan total / ours). Each figure is the minimum over ``--repeat`` runs, ours and
pyperplan's interleaved so that machine load hits both alike, each run after a `gc.collect()`
and with the collector off, as `timeit` does.
``--large`` adds generated instances (`bench.gen_large`) with ~100k ground actions (ours
only: pyperplan is timed on the smallest of them when ``--large-pyperplan`` is given).
Pyperplan cannot read ADL, action costs or quantified preconditions: those rows show "-".
Our grounder memoises, per domain, the steps of its join plans (they depend only on the action
schemas), so after the first run of a domain those are reused; ``--cold`` clears them before
each of our runs (`afp_pddl.planning.grounding.clear_caches`), timing first runs. ``--only``
times just the problems whose label (``domain-folder/problem-file``) contains one of the given
strings.
"""

from __future__ import annotations

import argparse
import gc
import io
import logging
import sys
import tempfile
import time
from contextlib import redirect_stdout
from pathlib import Path

from afp_pddl.pddl import load
from afp_pddl.planning.grounding import clear_caches, ground, prune_irrelevant

CORPUS = Path(__file__).resolve().parents[1] / "benchmarks" / "pddl"


def corpus_pairs(root: Path) -> list[tuple[str, Path, Path]]:
    """(label, domain file, problem file) for every problem under ``root``."""
    pairs = []
    for d in sorted(p for p in root.iterdir() if p.is_dir()):
        for prob in sorted(d.glob("*.pddl")):
            if "domain" in prob.name:
                continue
            dom = d / "domain.pddl"
            if not dom.exists():
                dom = d / prob.name.replace(".pddl", "-domain.pddl")
            pairs.append((f"{d.name}/{prob.name}", dom, prob))
    return pairs


def time_ours(dom: Path, prob: Path, cold: bool = False) -> tuple[float, float, str]:
    """Parse+check time, ground+relevance time (pyperplan's grounding also prunes irrelevant
    operators), and the operator counts "reachable/relevant". ``cold``: forget what earlier
    runs memoised first."""
    if cold:
        clear_caches()
    t0 = time.perf_counter()
    domain, problem = load(dom, prob)
    t1 = time.perf_counter()
    task = ground(domain, problem)
    relevant = prune_irrelevant(task)
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1, f"{len(task.operators)}/{len(relevant.operators)}"


def time_pyperplan(dom: Path, prob: Path) -> tuple[float, float, int] | None:
    from pyperplan.planner import _ground, _parse
    try:
        with redirect_stdout(io.StringIO()):
            t0 = time.perf_counter()
            parsed = _parse(str(dom), str(prob))
            t1 = time.perf_counter()
            task = _ground(parsed)
            t2 = time.perf_counter()
    except Exception:  # noqa: BLE001 - pyperplan rejects ADL/costs/quantifiers in many ways
        return None
    return t1 - t0, t2 - t1, len(task.operators)


def timed(fn, *args):
    """Run one measurement as `timeit` does: collect garbage first, no collection during the
    run (for ours and pyperplan alike), so a collection owed to earlier work is not billed to
    whichever run happens to trigger it."""
    gc.collect()
    gc.disable()
    try:
        return fn(*args)
    finally:
        gc.enable()


def best(runs: list) -> tuple:
    return min(runs, key=lambda r: r[0] + r[1])


def _row(label: str, o: tuple, t: tuple | None) -> str:
    ours_total = o[0] + o[1]
    if t is None:
        pp, speed = ["-", "-", "-", "-"], "-"
    else:
        pp = [str(t[2]), f"{t[0] * 1e3:.1f}", f"{t[1] * 1e3:.1f}", f"{(t[0] + t[1]) * 1e3:.1f}"]
        speed = f"{(t[0] + t[1]) / ours_total:.1f}x"
    return (f"| {label} | {o[2]} | {pp[0]} | {o[0] * 1e3:.1f} | {o[1] * 1e3:.1f} | "
            f"{ours_total * 1e3:.1f} | {pp[1]} | {pp[2]} | {pp[3]} | {speed} |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", type=Path, default=CORPUS)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--large", action="store_true", help="add generated ~100k-action instances")
    ap.add_argument("--cold", action="store_true",
                    help="clear our memoised join plans before each of our runs")
    ap.add_argument("--large-pyperplan", action="store_true",
                    help="also time pyperplan on the generated instances (slow)")
    ap.add_argument("--only", nargs="+", metavar="SUBSTRING",
                    help="time only the problems whose label contains one of these")
    args = ap.parse_args()
    logging.disable(logging.WARNING)
    pairs = corpus_pairs(args.corpus)
    if args.only:
        pairs = [p for p in pairs if any(s in p[0] for s in args.only)]
    tmp = None
    if args.large:
        from bench.gen_large import write_instance

        tmp = tempfile.TemporaryDirectory()
        for which in ("logistics:250", "gripper:12500"):
            dom, prob, label = write_instance(which, Path(tmp.name))
            pairs.append((label, dom, prob))
    print("| problem | ops (ours: reachable/relevant) | ops (pyperplan) | our parse ms "
          "| our ground ms | our total ms "
          "| pyperplan parse ms | pyperplan ground ms | pyperplan total ms | speed-up |")
    print("|" + "---|" * 10, flush=True)
    for label, dom, prob in pairs:
        large = label.startswith("generated")
        reps = 1 if large else args.repeat
        ours, theirs = [], []
        for _ in range(reps):
            ours.append(timed(time_ours, dom, prob, args.cold))
            if not large or args.large_pyperplan:
                r = timed(time_pyperplan, dom, prob)
                if r is not None:
                    theirs.append(r)
        print(_row(label, best(ours), best(theirs) if theirs else None), flush=True)
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
