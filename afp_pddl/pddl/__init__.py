"""Our own PDDL front end: lexer, recursive-descent parser, AST, printer and semantic checks.

`afp_pddl.pddl.ast` documents the tree. Typical use::

    from afp_pddl.pddl import parse_domain_file, parse_problem_file, check_problem
    domain = parse_domain_file("domain.pddl")
    problem = parse_problem_file("p01.pddl")
    check_problem(problem, domain)   # also checks the domain; raises a located PDDLError

Every error a user can cause is a `PDDLError` (an `InputError`) with a `Location`.
"""

from afp_pddl.pddl.parser import (
    parse_domain,
    parse_domain_file,
    parse_problem,
    parse_problem_file,
)

__all__ = ["parse_domain", "parse_domain_file", "parse_problem", "parse_problem_file"]
