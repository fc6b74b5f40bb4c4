; The pick-and-place domain of domains/pick-place in plain STRIPS, for planners that read no
; `forall` and no negative preconditions (pyperplan; Fast Downward-based planners without axioms,
; such as the K* top-k planner). Instead of asking that no box stands at a pose, a (clear ?p)
; fact says so, and every pick and place keeps it up to date. The actions, their parameters and
; the predicates at, holding and handempty are those of the ADL domain, so a plan of this domain
; is, line for line, a plan of the ADL one (and the other way round).
(define (domain pick-place-strips)
  (:requirements :strips :typing)
  (:types box pose grasp)
  (:constants top-x top-y front rear left right - grasp)
  (:predicates
    (at ?b - box ?p - pose)          ; box ?b stands at pose ?p
    (holding ?b - box ?g - grasp)    ; the hand holds ?b with grasp type ?g
    (handempty)                      ; the hand holds nothing
    (clear ?p - pose))               ; no box stands at pose ?p
  (:action pick
    :parameters (?b - box ?g - grasp ?p - pose)
    :precondition (and (handempty) (at ?b ?p))
    :effect (and (holding ?b ?g) (clear ?p) (not (handempty)) (not (at ?b ?p))))
  (:action place
    :parameters (?b - box ?g - grasp ?p - pose)
    :precondition (and (holding ?b ?g) (clear ?p))
    :effect (and (at ?b ?p) (handempty) (not (clear ?p)) (not (holding ?b ?g)))))
