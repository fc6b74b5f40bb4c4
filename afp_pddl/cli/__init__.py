"""The `afp-pddl` command line."""
