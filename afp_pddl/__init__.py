"""afp-pddl: PDDL task-and-motion planning guided by learned action feasibility (AFP-Net)."""

__version__ = "0.1.0"
