"""The binding's role checks on an untyped domain (the actions' effects decide), the quoting of
bare `?name` values with the file's own columns, and a fuzz test: any text gives a binding or
a located InputError, nothing else."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from afp_pddl.errors import InputError
from afp_pddl.pddl import parse_domain
from afp_pddl.tamp.binding import binding_from_text

UNTYPED = parse_domain("""
(define (domain u) (:predicates (at ?b ?p) (holding ?b ?g) (handempty))
  (:action pick :parameters (?b ?g ?p) :precondition (and (at ?b ?p) (handempty))
    :effect (and (holding ?b ?g) (not (at ?b ?p)) (not (handempty))))
  (:action place :parameters (?b ?g ?p) :precondition (holding ?b ?g)
    :effect (and (at ?b ?p) (handempty) (not (holding ?b ?g)))))
""")

GOOD = """\
actions:
  pick:  {kind: pick,  object: ?b, grasp: ?g, pose: ?p}
  place: {kind: place, object: ?b, grasp: ?g, pose: ?p}
located: {predicate: at, object: 1, pose: 2}
holding: {predicate: holding, object: 1, grasp: 2}
grasps: {g1: top_x}
"""


def test_the_unquoted_binding_reads_like_the_quoted_one():
    b = binding_from_text(GOOD, UNTYPED, "u.yaml")
    assert b.actions["pick"].object_arg == 0 and b.actions["pick"].pose_arg == 2
    assert b == binding_from_text(GOOD.replace("?b", '"?b"'), UNTYPED, "u.yaml")


def test_untyped_swapped_positions_are_found_from_the_effects():
    text = GOOD.replace("{predicate: at, object: 1, pose: 2}", "{predicate: at, object: 2, "
                                                               "pose: 1}")
    with pytest.raises(InputError) as e:
        binding_from_text(text, UNTYPED, "u.yaml")
    assert str(e.value.location) == "u.yaml:4:34"
    assert "has the effect (at ?b ?p), whose argument 2 is ?p, but the object" in e.value.message


def test_columns_after_a_quoted_value_are_the_files():
    text = GOOD.replace("pose: ?p}\n  place", "pose: ?q}\n  place", 1)
    with pytest.raises(InputError) as e:
        binding_from_text(text, UNTYPED, "u.yaml")
    assert e.value.location.col == text.splitlines()[1].index("?q") + 1
    assert "has no parameter '?q'" in e.value.message


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.sampled_from(["actions:", "\n", "  ", "pick:", "{", "}", "[", "]", ",", " ",
                                 "?b", "?g", "'", '"', "#", "kind: pick", "object:", "1",
                                 "located:", "grasps:", ":", "?"]), max_size=40))
def test_any_text_gives_a_binding_or_a_located_error(words):
    try:
        binding_from_text("".join(words), UNTYPED, "u.yaml")
    except InputError as exc:
        assert exc.location.file == "u.yaml"
        assert exc.location.col is None or exc.location.col >= 1
