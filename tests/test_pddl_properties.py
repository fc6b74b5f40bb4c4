"""Property tests (hypothesis): no input makes the front end raise anything but PDDLError, and
generated ASTs survive print -> parse unchanged."""

from __future__ import annotations

import contextlib
import os
import re

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pddl_corpus import CORPUS

from afp_pddl.errors import PDDLError
from afp_pddl.pddl import (
    check_domain,
    check_problem,
    parse_domain,
    parse_domain_file,
    parse_problem,
    print_domain,
    print_problem,
)
from afp_pddl.pddl.ast import (
    Action,
    AddEffect,
    And,
    AndEffect,
    Atom,
    Constant,
    DelEffect,
    Domain,
    Equals,
    Exists,
    ForAll,
    ForAllEffect,
    FunctionAssign,
    FunctionDecl,
    FunctionTerm,
    Imply,
    IncreaseCost,
    Metric,
    Not,
    Or,
    PredicateDecl,
    Problem,
    TypeDecl,
    TypedName,
    Variable,
    WhenEffect,
)
from afp_pddl.pddl.lexer import scan_ascii, scan_regex
from afp_pddl.pddl.parser import RESERVED, SUPPORTED_REQUIREMENTS

FILES = sorted(CORPUS.glob("*/*.pddl"))
# AFP_FUZZ_EXAMPLES=5000 for a deeper run than the default suite's.
SETTINGS = settings(max_examples=int(os.environ.get("AFP_FUZZ_EXAMPLES", "150")), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def parses_or_pddl_error(text: str | bytes, check: bool = True) -> None:
    """Parse (and check) as a domain and as a problem; only PDDLError may come out."""
    domain = None
    try:
        domain = parse_domain(text, "fuzz.pddl")
        if check:
            check_domain(domain)
    except PDDLError as exc:
        assert exc.location.file in ("fuzz.pddl", None)
        assert exc.message
    try:
        problem = parse_problem(text, "fuzz.pddl")
        if check and domain is not None:
            check_problem(problem, domain)
    except PDDLError as exc:
        assert exc.message


# ----------------------------------------------------------------------------- robustness

@SETTINGS
@given(st.text(max_size=400))
def test_random_text_raises_only_pddl_errors(text):
    parses_or_pddl_error(text)


@SETTINGS
@given(st.binary(max_size=400))
def test_random_bytes_raise_only_pddl_errors(data):
    parses_or_pddl_error(data)


VOCAB = ["(", ")", "(", ")", "define", "domain", "problem", ":domain", ":requirements", ":strips",
         ":typing", ":adl", ":action-costs", ":durative-actions", ":types", ":constants",
         ":predicates", ":functions", ":action", ":parameters", ":precondition", ":effect",
         ":objects", ":init", ":goal", ":metric", "minimize", "total-cost", "increase",
         "decrease", "and", "or", "not", "imply", "exists", "forall", "when", "either", "=",
         "-", "?x", "?y", "a", "b", "t", "p", "q", "object", "number", "1", "2.5", "-3", "at",
         "start", ">", ":derived"]


@SETTINGS
@given(st.lists(st.sampled_from(VOCAB), max_size=80))
def test_token_soup_raises_only_pddl_errors(words):
    parses_or_pddl_error(" ".join(words))


_CHUNK = re.compile(r"\s+|;[^\n]*|[()]|[^\s();]+")


@st.composite
def mutated_corpus_text(draw):
    """A real corpus file with a few tokens deleted, inserted, duplicated or swapped."""
    path = draw(st.sampled_from(FILES))
    chunks = _CHUNK.findall(path.read_text())
    for _ in range(draw(st.integers(1, 4))):
        if not chunks:
            break
        i = draw(st.integers(0, len(chunks) - 1))
        op = draw(st.sampled_from(["delete", "insert", "duplicate", "swap"]))
        if op == "delete":
            del chunks[i]
        elif op == "insert":
            chunks.insert(i, draw(st.sampled_from(VOCAB + [" ", "\n"])))
        elif op == "duplicate":
            chunks.insert(i, chunks[i])
        else:
            j = draw(st.integers(0, len(chunks) - 1))
            chunks[i], chunks[j] = chunks[j], chunks[i]
    return path, "".join(chunks)


@SETTINGS
@given(mutated_corpus_text())
def test_mutated_real_pddl_raises_only_pddl_errors(case):
    path, text = case
    parses_or_pddl_error(text)
    if "domain" not in path.name:
        own = path.with_name(path.stem + "-domain.pddl")
        domain = parse_domain_file(own if own.exists() else path.with_name("domain.pddl"))
        with contextlib.suppress(PDDLError):
            check_problem(parse_problem(text), domain)


@SETTINGS
@given(st.text(alphabet=st.characters(max_codepoint=127), max_size=300))
def test_fast_ascii_scanner_agrees_with_the_regex_scanner(text):
    fast_toks, fast_starts, newlines = scan_ascii(text)
    toks, starts = scan_regex(text)
    assert fast_toks == toks
    assert fast_starts.tolist() == starts.tolist()
    assert newlines.tolist() == [i for i, c in enumerate(text) if c == "\n"]


def test_scanners_agree_on_the_corpus():
    for path in FILES:
        text = path.read_text().lower()
        fast_toks, fast_starts, _ = scan_ascii(text)
        toks, starts = scan_regex(text)
        assert fast_toks == toks and fast_starts.tolist() == starts.tolist(), path


# ----------------------------------------------------------------------------- round trip

_word = st.from_regex(r"[a-z][a-z0-9_\-]{0,5}", fullmatch=True).filter(
    lambda w: w not in RESERVED and w != "object")
# A keyword is a keyword only where the grammar expects one: anywhere a name goes, keywords
# (or, and, not, either, forall, ...) must parse as names too.
names = st.one_of(_word, _word, st.sampled_from(sorted(RESERVED)))
variables = _word.map(lambda w: "?" + w)
terms = st.one_of(variables.map(Variable), names.map(Constant))
type_tuples = st.one_of(st.just(("object",)),
                        st.lists(names, min_size=1, max_size=3, unique=True).map(tuple))
numbers = st.one_of(st.integers(0, 10**6),
                    st.floats(0, 1e6, allow_nan=False, allow_infinity=False))


def typed(name_strategy):
    return st.builds(TypedName, name_strategy, type_tuples)


params = st.lists(typed(variables), max_size=3).map(tuple)


def _needs_args(predicate: str, args: tuple) -> bool:
    """A keyword-named atom or predicate with no argument reads as the keyword: `(and)`."""
    return bool(args) or predicate not in RESERVED


atoms = st.builds(Atom, names, st.lists(terms, max_size=3).map(tuple)).filter(
    lambda a: _needs_args(a.predicate, a.args))

conditions = st.recursive(
    st.one_of(atoms, st.builds(Equals, terms, terms)),
    lambda sub: st.one_of(
        st.builds(Not, sub),
        st.builds(And, st.lists(sub, max_size=3).map(tuple)),
        st.builds(Or, st.lists(sub, max_size=3).map(tuple)),
        st.builds(Imply, sub, sub),
        st.builds(Exists, params, sub),
        st.builds(ForAll, params, sub),
    ),
    max_leaves=8,
)

function_terms = st.builds(FunctionTerm, names, st.lists(terms, max_size=2).map(tuple))
effects = st.recursive(
    st.one_of(st.builds(AddEffect, atoms), st.builds(DelEffect, atoms),
              st.builds(IncreaseCost, st.one_of(numbers, function_terms))),
    lambda sub: st.one_of(
        st.builds(AndEffect, st.lists(sub, max_size=3).map(tuple)),
        st.builds(ForAllEffect, params, sub),
        st.builds(WhenEffect, conditions, sub),
    ),
    max_leaves=8,
)

requirements = st.lists(st.sampled_from(SUPPORTED_REQUIREMENTS), unique=True, max_size=4).map(
    tuple)


@st.composite
def type_decls(draw):
    decl_names = draw(st.lists(names, unique=True, max_size=4))
    return tuple(TypeDecl(n, tuple(draw(st.lists(st.one_of(names, st.just("object")),
                                                 min_size=1, max_size=2, unique=True))))
                 for n in decl_names)


domains = st.builds(
    Domain,
    names,
    requirements,
    type_decls(),
    st.lists(typed(names), max_size=3).map(tuple),
    st.lists(st.builds(PredicateDecl, names, params).filter(
        lambda p: _needs_args(p.name, p.params)), max_size=3).map(tuple),
    st.lists(st.builds(FunctionDecl, names, params), max_size=2).map(tuple),
    st.lists(st.builds(Action, names, params, st.none() | conditions, st.none() | effects),
             max_size=3).map(tuple),
)

ground_atoms = st.builds(Atom, names, st.lists(names.map(Constant), max_size=3).map(tuple)
                         ).filter(lambda a: _needs_args(a.predicate, a.args))
problems = st.builds(
    Problem,
    names,
    names,
    requirements,
    st.lists(typed(names), max_size=4).map(tuple),
    st.lists(st.one_of(ground_atoms, st.builds(
        FunctionAssign, st.builds(FunctionTerm, names,
                                  st.lists(names.map(Constant), max_size=2).map(tuple)),
        st.one_of(st.integers(-100, 100), numbers))), max_size=5).map(tuple),
    conditions,
    st.none() | st.just(Metric("minimize", FunctionTerm("total-cost"))),
)


@SETTINGS
@given(domains)
def test_generated_domains_round_trip(domain):
    text = print_domain(domain)
    assert parse_domain(text) == domain, text


@SETTINGS
@given(problems)
def test_generated_problems_round_trip(problem):
    text = print_problem(problem)
    assert parse_problem(text) == problem, text
