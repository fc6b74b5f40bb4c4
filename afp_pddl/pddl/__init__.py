"""Our own PDDL front end: lexer, recursive-descent parser, AST, printer and semantic checks.

`afp_pddl.pddl.ast` documents the tree. Typical use::

    from afp_pddl.pddl import parse_domain_file, parse_problem_file, check_problem
    domain = parse_domain_file("domain.pddl")
    problem = parse_problem_file("p01.pddl")
    check_problem(problem, domain)   # checks the domain too; raises a located PDDLError
    text = print_problem(problem)    # parse_problem(text) == problem

Every error a user can cause is a `PDDLError` (an `InputError`) with a `Location`.
"""

from afp_pddl.pddl.checks import (
    TypeHierarchy,
    check_domain,
    check_problem,
    load,
    objects_by_type,
    type_hierarchy,
)
from afp_pddl.pddl.parser import (
    parse_domain,
    parse_domain_file,
    parse_problem,
    parse_problem_file,
)
from afp_pddl.pddl.printer import print_domain, print_problem

__all__ = [
    "TypeHierarchy", "check_domain", "check_problem", "load", "objects_by_type",
    "parse_domain", "parse_domain_file", "parse_problem", "parse_problem_file", "print_domain",
    "print_problem", "type_hierarchy",
]
