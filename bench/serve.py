"""Start-up and round-trip latency of `afp-pddl serve`, measured by a client through the pipe.

    python -m bench.serve [--problem reorder-5] [--predictor afpnet] [--repeats 100]

Start-up: from spawning the process to the answer to its first request (an empty predict),
wall time and the server's CPU time (user + system, from /proc) at that moment. Then 12
actions applicable in the initial state: a first predict (the latents are computed), and
`--repeats` round trips of the same request (median and 90th percentile, ms): the answers
come from the service's cache. Last, `--repeats` round trips that each ask the same 12 actions
in a state written anew (extra spaces: the atoms are read and checked again, the answers come
from the cache of the same geometry).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _cpu(pid: int) -> float:
    with open(f"/proc/{pid}/stat", encoding="ascii") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--problem", default="reorder-5")
    ap.add_argument("--predictor", default="afpnet")
    ap.add_argument("--repeats", type=int, default=100)
    args = ap.parse_args()
    d = ROOT / "domains" / "pick-place"
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "afp_pddl.cli.main", "serve",
                             str(d / "domain.pddl"), str(d / f"{args.problem}.pddl"),
                             "--predictor", args.predictor],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, bufsize=1)

    def ask(req: dict) -> tuple[dict, float]:
        t = time.perf_counter()
        proc.stdin.write(json.dumps(req) + "\n")
        proc.stdin.flush()
        reply = json.loads(proc.stdout.readline())
        return reply, time.perf_counter() - t

    ask({"op": "predict", "actions": []})
    startup, cpu = time.perf_counter() - t0, _cpu(proc.pid)
    print(f"start-up: {startup:.2f} s wall, {cpu:.2f} s CPU ({args.problem}, {args.predictor})")
    from afp_pddl.tamp.solve import load_problem
    tp = load_problem(d / "domain.pddl", d / f"{args.problem}.pddl")
    atoms = tp.task.state_atoms(tp.task.init)
    actions = [op.label for op in tp.task.applicable(tp.task.init)][:12]
    req = {"op": "predict", "state": atoms, "actions": actions}
    reply, first = ask(req)
    assert reply["ok"] and len(reply["p"]) == 12, reply
    print(f"first predict of 12 actions: {first * 1000:.2f} ms")
    times = [ask(req)[1] for _ in range(args.repeats)]
    print(f"cached predict of 12 actions, {args.repeats} round trips: median "
          f"{statistics.median(times) * 1000:.3f} ms, p90 "
          f"{statistics.quantiles(times, n=10)[-1] * 1000:.3f} ms")
    times = []
    for k in range(args.repeats):
        spaced = ["(" + " " * (k + 1) + atoms[0][1:], *atoms[1:]]   # the same atoms, new text
        times.append(ask({"op": "predict", "state": spaced, "actions": actions})[1])
    print(f"same, each state new as text: median {statistics.median(times) * 1000:.3f} ms")
    ask({"op": "shutdown"})
    proc.wait(timeout=60)


if __name__ == "__main__":
    main()
