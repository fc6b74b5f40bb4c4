"""Generate large instances of domains of the vendored corpus, benchmarks/pddl (for the grounding
benchmark).

    python -m bench.gen_large logistics:250 --out /tmp/large [--seed 0]
    python -m bench.gen_large gripper:25000 --out /tmp/large

``logistics:P`` writes a logistics00 problem (untyped STRIPS, the corpus domain file copied
beside it) with P packages, 20 cities of 5 locations (one airport each, one truck per city) and
5 airplanes: about 2*P*100 + 2*P*100 + 2,300 = ~102k ground actions for P = 250.
``gripper:B`` writes a gripper problem with B balls in two rooms (4*B + 2 ground actions).
Package/ball positions and goals are drawn with the seed; the same seed gives the same files.
"""

from __future__ import annotations

import argparse
import random
import shutil
import sys
from pathlib import Path

CORPUS = Path(__file__).resolve().parents[1] / "benchmarks" / "pddl"


def logistics(packages: int, seed: int, cities: int = 20, per_city: int = 5,
              airplanes: int = 5) -> str:
    rng = random.Random(seed)
    locs = [[f"l{c}-{i}" for i in range(per_city)] for c in range(cities)]
    airports = [locs[c][0] for c in range(cities)]
    objs = ([f"c{c}" for c in range(cities)] + [f"t{c}" for c in range(cities)]
            + [f"a{i}" for i in range(airplanes)] + [x for ls in locs for x in ls]
            + [f"p{i}" for i in range(packages)])
    init = []
    for c in range(cities):
        init.append(f"(city c{c})")
        init.append(f"(truck t{c})")
        init.append(f"(at t{c} {locs[c][rng.randrange(per_city)]})")
        for x in locs[c]:
            init.append(f"(location {x})")
            init.append(f"(in-city {x} c{c})")
        init.append(f"(airport {airports[c]})")
    for i in range(airplanes):
        init.append(f"(airplane a{i})")
        init.append(f"(at a{i} {rng.choice(airports)})")
    goal = []
    for i in range(packages):
        init.append(f"(package p{i})")
        init.append(f"(at p{i} {rng.choice(rng.choice(locs))})")
        goal.append(f"(at p{i} {rng.choice(rng.choice(locs))})")
    return _problem(f"logistics-large-{packages}", "logistics", objs, init, goal)


def gripper(balls: int, seed: int) -> str:
    rng = random.Random(seed)
    objs = ["rooma", "roomb", "left", "right"] + [f"ball{i}" for i in range(balls)]
    init = ["(room rooma)", "(room roomb)", "(gripper left)", "(gripper right)",
            "(at-robby rooma)", "(free left)", "(free right)"]
    goal = []
    for i in range(balls):
        init.append(f"(ball ball{i})")
        init.append(f"(at ball{i} {rng.choice(['rooma', 'roomb'])})")
        goal.append(f"(at ball{i} {rng.choice(['rooma', 'roomb'])})")
    return _problem(f"gripper-large-{balls}", "gripper-strips", objs, init, goal)


def _problem(name: str, domain: str, objs: list[str], init: list[str], goal: list[str]) -> str:
    lines = [f"(define (problem {name}) (:domain {domain})", "  (:objects"]
    lines += [f"    {' '.join(objs[i:i + 12])}" for i in range(0, len(objs), 12)]
    lines.append("  )")
    lines.append("  (:init")
    lines += [f"    {a}" for a in init]
    lines.append("  )")
    lines.append("  (:goal (and")
    lines += [f"    {g}" for g in goal]
    lines.append("  )))")
    return "\n".join(lines) + "\n"


GENERATORS = {"logistics": (logistics, "logistics00"), "gripper": (gripper, "gripper")}


def write_instance(spec: str, out: Path, seed: int = 0, corpus: Path = CORPUS
                   ) -> tuple[Path, Path, str]:
    """Write the instance ``NAME:SIZE`` into ``out``; returns (domain, problem, label)."""
    name, _, size = spec.partition(":")
    if name not in GENERATORS or not size.isdigit():
        raise ValueError(f"expected one of {', '.join(GENERATORS)} followed by :SIZE, "
                         f"got {spec!r}")
    make, folder = GENERATORS[name]
    out.mkdir(parents=True, exist_ok=True)
    dom = out / f"{name}-domain.pddl"
    shutil.copyfile(corpus / folder / "domain.pddl", dom)
    prob = out / f"{name}-{size}.pddl"
    prob.write_text(make(int(size), seed), encoding="utf-8")
    return dom, prob, f"generated/{name}-{size}"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("spec", nargs="+", help="NAME:SIZE, e.g. logistics:250")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    for spec in args.spec:
        dom, prob, _ = write_instance(spec, args.out, args.seed)
        print(f"{dom} {prob}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
