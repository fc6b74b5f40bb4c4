"""Lexer and parser: tokens and locations, the supported syntax, and located syntax errors."""

from __future__ import annotations

import pytest

from afp_pddl.errors import InputError, Location, PDDLError, PDDLUnsupportedError
from afp_pddl.pddl import parse_domain, parse_domain_file, parse_problem, parse_problem_file
from afp_pddl.pddl.ast import (
    AddEffect,
    And,
    AndEffect,
    Atom,
    Constant,
    DelEffect,
    Equals,
    Exists,
    ForAll,
    ForAllEffect,
    FunctionAssign,
    FunctionTerm,
    Imply,
    IncreaseCost,
    Not,
    Or,
    TypeDecl,
    TypedName,
    Variable,
    WhenEffect,
)
from afp_pddl.pddl.lexer import tokenize
from afp_pddl.pddl.parser import MAX_DEPTH

BLOCKS = """; a tiny blocks world
(define (domain BW)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x ?y - block) (clear ?x - block))
  (:action move
    :parameters (?x ?y - block)
    :precondition (and (clear ?x) (clear ?y))
    :effect (and (on ?x ?y) (not (clear ?y)))))
"""


def where(exc: pytest.ExceptionInfo) -> tuple[int | None, int | None]:
    return exc.value.location.line, exc.value.location.col


# ----------------------------------------------------------------------------- lexer


def test_tokens_carry_line_and_column_and_are_lower_case():
    toks = tokenize("(define ; comment (ignored\n  (Domain X-1)\t?Var 12 -3.5 - )", "f.pddl")
    assert toks.text == ["(", "define", "(", "domain", "x-1", ")", "?var", "12", "-3.5", "-", ")"]
    assert [toks.line_col(i) for i in range(4)] == [(1, 1), (1, 2), (2, 3), (2, 4)]
    assert toks.line_col(6) == (2, 16)  # a tab is one column
    assert toks.loc(3) == Location("f.pddl", 2, 4)
    assert toks.line_col(len(toks.text)) == (2, 32)  # end of input


def test_locations_of_non_ascii_text_and_of_every_token():
    text = "(définir ; é\n\n  ÉTÉ\r\n?x)\n"
    toks = tokenize(text)
    assert toks.text == ["(", "définir", "été", "?x", ")"]
    assert [toks.line_col(i) for i in range(5)] == [(1, 1), (1, 2), (3, 3), (4, 1), (4, 3)]


def test_non_ascii_comments_keep_locations():
    toks = tokenize("; Gerevini & Saetti, Università\n(a ; café\n  b)")
    assert toks.text == ["(", "a", "b", ")"]
    assert [toks.line_col(i) for i in range(4)] == [(2, 1), (2, 2), (3, 3), (3, 4)]


def test_empty_and_comment_only_input_is_a_clear_error():
    with pytest.raises(PDDLError, match="empty file") as e:
        parse_domain("", "d.pddl")
    assert where(e) == (1, 1)
    with pytest.raises(PDDLError, match="only comments"):
        parse_domain("; nothing\n;; here\n")


def test_binary_file_is_refused(tmp_path):
    path = tmp_path / "x.pddl"
    path.write_bytes(b"\x7fELF\x02\x01\x01\x00\x00\x00binary")
    with pytest.raises(PDDLError, match="binary file") as e:
        parse_domain_file(path)
    assert e.value.location.file == str(path)
    assert where(e) == (1, 8)  # the first NUL byte
    with pytest.raises(PDDLError, match="binary file") as e:
        parse_problem("(define\n (problem \x00))")
    assert where(e) == (2, 11)


def test_invalid_utf8_is_refused_with_its_position(tmp_path):
    path = tmp_path / "x.pddl"
    path.write_bytes(b"(define\n  (domain caf\xe9))")
    with pytest.raises(PDDLError, match="not UTF-8 text: invalid byte 0xe9") as e:
        parse_domain_file(path)
    assert where(e) == (2, 14)
    path.write_bytes("(define ; é\n  (domain é".encode() + b"caf\xe9))")
    with pytest.raises(PDDLError, match="invalid byte 0xe9") as e:
        parse_domain_file(path)
    assert where(e) == (2, 15)  # columns count characters, not bytes


def test_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="cannot read file"):
        parse_problem_file(tmp_path / "nope.pddl")


def test_deep_nesting_is_refused_not_a_recursion_error():
    text = "(define (domain d) (:action a :precondition " + "(not " * 5000 + "(p)"
    with pytest.raises(PDDLError, match=f"nested more than {MAX_DEPTH} deep"):
        parse_domain(text)


def test_utf8_bom_is_skipped():
    assert parse_domain("\ufeff(define (domain d))").name == "d"


# ----------------------------------------------------------------------------- domain syntax


def test_blocks_domain_structure_and_locations():
    d = parse_domain(BLOCKS, "bw.pddl")
    assert d.name == "bw" and (d.loc.line, d.loc.col) == (2, 17)
    assert d.requirements == (":strips", ":typing")
    assert d.types == (TypeDecl("block", ("object",)),)
    (move,) = d.actions
    assert move.params == (TypedName("?x", ("block",)), TypedName("?y", ("block",)))
    assert move.precondition == And((Atom("clear", (Variable("?x"),)),
                                     Atom("clear", (Variable("?y"),))))
    assert move.effect == AndEffect((AddEffect(Atom("on", (Variable("?x"), Variable("?y")))),
                                     DelEffect(Atom("clear", (Variable("?y"),)))))
    atom = move.precondition.parts[1]
    assert (atom.loc.line, atom.loc.col) == (8, 36)
    assert (atom.args[0].loc.line, atom.args[0].loc.col) == (8, 42)


def test_adl_conditions_and_effects():
    d = parse_domain("""(define (domain adl) (:requirements :adl)
      (:constants home - place)
      (:predicates (at ?x ?p) (p) (q ?x))
      (:action a :parameters (?x - (either thing place))
        :precondition (and (not (= ?x home)) (or (p) (imply (q ?x) (p)))
                           (exists (?y) (at ?x ?y)) (forall (?y ?z - place) (not (at ?y ?z))))
        :effect (and (forall (?y) (when (at ?y ?x) (and (not (at ?y ?x)) (at ?y home))))
                     (increase (total-cost) 2.5))))""")
    (a,) = d.actions
    assert a.params[0].types == ("thing", "place")
    assert d.constants == (TypedName("home", ("place",)),)
    pre = a.precondition.parts
    assert pre[0] == Not(Equals(Variable("?x"), Constant("home")))
    assert isinstance(pre[1], Or) and isinstance(pre[1].parts[1], Imply)
    assert isinstance(pre[2], Exists) and pre[2].params == (TypedName("?y"),)
    assert isinstance(pre[3], ForAll) and len(pre[3].params) == 2
    eff = a.effect.parts
    assert isinstance(eff[0], ForAllEffect) and isinstance(eff[0].effect, WhenEffect)
    assert eff[1] == IncreaseCost(2.5)


def test_empty_precondition_and_effect_and_missing_sections():
    d = parse_domain("(define (domain d) (:action a :parameters () :precondition () "
                     ":effect ()) (:action b))")
    assert d.actions[0].precondition == And(()) and d.actions[0].effect == AndEffect(())
    assert d.actions[1].params == () and d.actions[1].precondition is None
    assert d.actions[1].effect is None


def test_functions_and_costs_by_function_term():
    d = parse_domain("""(define (domain c) (:requirements :action-costs)
      (:functions (total-cost) (dist ?a ?b - loc) - number)
      (:action go :parameters (?a ?b - loc) :effect (increase (total-cost) (dist ?a ?b))))""")
    assert [(f.name, len(f.params), f.type) for f in d.functions] == [
        ("total-cost", 0, "number"), ("dist", 2, "number")]
    assert d.actions[0].effect == IncreaseCost(
        FunctionTerm("dist", (Variable("?a"), Variable("?b"))))


def test_problem_with_function_values_and_metric():
    p = parse_problem("""(define (problem P1) (:domain C)
      (:objects a b - loc c)
      (:init (at a) (= (dist a b) 6) (= (total-cost) 0))
      (:goal (at b)) (:metric minimize (total-cost)))""", "p.pddl")
    assert p.name == "p1" and p.domain_name == "c"
    assert (p.domain_loc.line, p.domain_loc.col) == (1, 31)
    assert p.objects == (TypedName("a", ("loc",)), TypedName("b", ("loc",)), TypedName("c"))
    assert p.init == (Atom("at", (Constant("a"),)),
                      FunctionAssign(FunctionTerm("dist", (Constant("a"), Constant("b"))), 6),
                      FunctionAssign(FunctionTerm("total-cost"), 0))
    assert p.goal == Atom("at", (Constant("b"),))
    assert p.metric is not None and p.metric.expression == FunctionTerm("total-cost")


# ----------------------------------------------------------------------------- syntax errors


def test_missing_paren_names_the_unclosed_list_and_where_it_opened():
    text = BLOCKS.replace("(clear ?y))\n", "(clear ?y)\n")
    with pytest.raises(PDDLError) as e:
        parse_domain(text, "bw.pddl")
    assert e.value.message == "expected ')' to close '(and' opened at 8:19, found ':effect'"
    assert where(e) == (9, 5)
    assert e.value.location.file == "bw.pddl"


def test_missing_paren_at_end_of_file():
    text = BLOCKS.rstrip()[:-1]
    with pytest.raises(PDDLError) as e:
        parse_domain(text)
    assert "to close '(define' opened at 2:1, found end of file" in e.value.message
    assert where(e) == (9, len(text.splitlines()[-1]) + 1)


def test_missing_paren_before_the_next_action():
    text = BLOCKS.replace("(clear ?y)))))", "(clear ?y)))\n  (:action b))")
    with pytest.raises(PDDLError) as e:
        parse_domain(text)
    assert e.value.message.startswith("expected ':parameters', ':precondition', ':effect' or ')'"
                                      " to close '(:action move' opened at 6:3, found '(:action'")
    assert where(e) == (10, 3)


def test_unclosed_predicates_section():
    with pytest.raises(PDDLError,
                       match=r"to close '\(:predicates' opened at 1:20, found '\(:action'"):
        parse_domain("(define (domain d) (:predicates (p) (q)\n (:action a))")


def test_text_after_the_end():
    with pytest.raises(PDDLError, match=r"unexpected '\(define' after the end of the domain") as e:
        parse_domain("(define (domain d))\n(define (domain e))")
    assert where(e) == (2, 1)


@pytest.mark.parametrize("text, message, line_col", [
    ("(domain d)", "expected 'define' after '(', found 'domain'", (1, 2)),
    ("(define (problem p))", "this is a problem file, expected a domain", (1, 10)),
    ("(define (domain ?d))", "expected the domain name (a name), found '?d'", (1, 17)),
    ("(define (domain d) (:foo))", "unknown domain section ':foo'", (1, 21)),
    ("(define (domain d) (:requirements :strips :magic))", "unknown requirement ':magic'",
     (1, 43)),
    ("(define (domain d) (:types a - ))", "expected a type after '-' (a name), found ')'",
     (1, 32)),
    ("(define (domain d) (:predicates (p ?x - )))", "expected a type after '-'", (1, 41)),
    ("(define (domain d) (:predicates (p x)))", "expected a ?variable, '-' or ')', found 'x'",
     (1, 36)),
    ("(define (domain d) (:predicates (and)))", "predicate 'and' needs a parameter", (1, 34)),
    ("(define (domain d) (:action a :parameters (?x) :precondition (p ?x) :precondition (q)))",
     "duplicate ':precondition' in action 'a' (the first is at 1:48)", (1, 69)),
    ("(define (domain d) (:types a) (:types b))", "duplicate ':types' section", (1, 32)),
    ("(define (domain d) (:action a :effect (or (p) (q))))", "'or' is a condition, not an effect",
     (1, 40)),
    ("(define (domain d) (:action a :effect (not (and (p)))))",
     "expected an atom to delete after '(not', found '(and'", (1, 45)),
    ("(define (domain d) (:action a :precondition (p ?x 3)))",
     "numeric term 3 (numeric fluents are not supported)", (1, 51)),
    ("(define (domain d) (:action a :precondition (p (f ?x))))",
     "expected ')' to close '(p' opened at 1:45, found '(f'", (1, 48)),
    ("(define (domain d) (:action a :effect (increase 5 5)))",
     "expected '(total-cost)' after 'increase', found '5'", (1, 49)),
])
def test_domain_syntax_errors(text, message, line_col):
    with pytest.raises(PDDLError) as e:
        parse_domain(text)
    assert message in e.value.message
    assert where(e) == line_col


@pytest.mark.parametrize("text, message, line_col", [
    ("(define (problem p) (:domain d) (:init (not (p))) (:goal (p)))",
     "negative literal in ':init'", (1, 41)),
    ("(define (problem p) (:domain d) (:init (p ?x)) (:goal (p)))",
     "expected an object name, found variable '?x'", (1, 43)),
    ("(define (problem p) (:domain d) (:init (p)))", "problem 'p' has no '(:goal ...)' section",
     (1, 18)),
    ("(define (problem p) (:domain d) (:init (p (q))) (:goal (p)))",
     "expected ')' to close '(p' opened at 1:40, found '(q'", (1, 43)),
    ("(define (problem p) (:domain d) (:init (= (f a) x)) (:goal (p)))",
     "expected a function value (a number), found 'x'", (1, 49)),
    ("(define (problem p) (:domain d) (:goal (p)) (:metric minimise (total-cost)))",
     "expected 'minimize' after ':metric', found 'minimise'", (1, 54)),
    ("(define (problem p) (:domain d) (:init (= (f a) 1e999)) (:goal (p)))",
     "expected a function value (a number), found '1e999'", (1, 49)),
    ("(define (problem p) (:domain d) (:objects a - ) (:goal (p)))",
     "expected a type after '-'", (1, 47)),
    ("(define (domain d))", "this is a domain file, expected a problem", (1, 10)),
])
def test_problem_syntax_errors(text, message, line_col):
    with pytest.raises(PDDLError) as e:
        parse_problem(text)
    assert message in e.value.message
    assert where(e) == line_col


# ----------------------------------------------------------------------------- unsupported


@pytest.mark.parametrize("text, message, line_col", [
    (BLOCKS.replace(":strips :typing", ":strips :durative-actions"),
     "requirement ':durative-actions' (durative actions) is not supported", (3, 26)),
    ("(define (domain d) (:requirements :fluents))", "requirement ':fluents'", (1, 35)),
    ("(define (domain d) (:requirements :derived-predicates))", "derived predicates", (1, 35)),
    ("(define (domain d) (:durative-action a :parameters () :duration (= ?duration 1)))",
     "durative actions (:durative-action) are not supported", (1, 21)),
    ("(define (domain d) (:derived (p) (q)))", "derived predicates (:derived)", (1, 21)),
    ("(define (domain d) (:constraints (p)))", "constraints (:constraints)", (1, 21)),
    ("(define (domain d) (:functions (f) - object))", "object fluents", (1, 38)),
    ("(define (domain d) (:action a :precondition (> (fuel) 1)))",
     "numeric comparison '(> ...)'", (1, 46)),
    ("(define (domain d) (:action a :precondition (= (fuel) 1)))",
     "numeric comparison '(= ...)'", (1, 46)),
    ("(define (domain d) (:action a :precondition (at start (p))))", "temporal condition",
     (1, 46)),
    ("(define (domain d) (:action a :precondition (preference x (p))))", "preferences",
     (1, 46)),
    ("(define (domain d) (:action a :effect (decrease (fuel) 1)))",
     "numeric effect '(decrease ...)'", (1, 40)),
    ("(define (domain d) (:action a :effect (increase (fuel) 1)))",
     "numeric effect '(increase (fuel) ...)'", (1, 50)),
    ("(define (domain d) (:action a :effect (increase (total-cost) (+ 1 (f)))))",
     "arithmetic expression '(+ ...)'", (1, 63)),
    ("(define (domain d) (:action a :precondition (= ?x (f ?x))))", "function terms", (1, 51)),
])
def test_unsupported_domain_constructs(text, message, line_col):
    with pytest.raises(PDDLUnsupportedError) as e:
        parse_domain(text)
    assert message in e.value.message
    assert where(e) == line_col


@pytest.mark.parametrize("text, message, line_col", [
    ("(define (problem p) (:domain d) (:init (at 10 (p))) (:goal (p)))",
     "timed initial literals", (1, 41)),
    ("(define (problem p) (:domain d) (:goal (p)) (:metric maximize (total-cost)))",
     "'(:metric maximize ...)' is not supported", (1, 54)),
    ("(define (problem p) (:domain d) (:goal (p)) (:metric minimize (total-time)))",
     "only '(:metric minimize (total-cost))'", (1, 63)),
    ("(define (problem p) (:domain d) (:goal (p)) (:constraints (p)))", "constraints", (1, 46)),
])
def test_unsupported_problem_constructs(text, message, line_col):
    with pytest.raises(PDDLUnsupportedError) as e:
        parse_problem(text)
    assert message in e.value.message
    assert where(e) == line_col


def test_errors_format_with_the_source_line_and_a_caret(tmp_path):
    path = tmp_path / "bw.pddl"
    path.write_text(BLOCKS.replace("(clear ?y))\n", "(clear ?y)\n"))
    with pytest.raises(PDDLError) as e:
        parse_domain_file(path)
    lines = e.value.format().splitlines()
    assert lines[0] == f"{path}:9:5: expected ')' to close '(and' opened at 8:19, found ':effect'"
    assert lines[1].strip().startswith(":effect")
    assert lines[2] == "    " + " " * 4 + "^"
