"""The classical planner: normalisation, grounding, the compact task, search and heuristics."""
