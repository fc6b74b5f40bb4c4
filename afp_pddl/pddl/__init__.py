"""Our own PDDL front end: lexer, recursive-descent parser, AST, printer and semantic checks.

`afp_pddl.pddl.ast` documents the tree; parsing lives in `parser`, printing in `printer`,
semantic checks in `checks`.
"""
