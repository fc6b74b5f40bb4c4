"""Plan in a domain authored from scratch: its own PDDL names, a bridge.yaml and a scene file.

    python examples/custom_domain/plan_custom_domain.py

No Python is needed to add a domain: this script only does what
`afp-pddl plan examples/custom_domain/domain.pddl examples/custom_domain/tidy.pddl` does.
"""

from pathlib import Path

from afp_pddl.tamp.solve import load_problem, solve

HERE = Path(__file__).resolve().parent

problem = load_problem(HERE / "domain.pddl", HERE / "tidy.pddl")  # bridge.yaml, tidy.scene.yaml
run = solve(problem, predictor="none", seed=0, time_limit=120)
print(run.plan_text(), end="")
print(run.stats_table())
