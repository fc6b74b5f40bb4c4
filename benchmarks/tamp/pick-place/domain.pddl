; A pick-and-place domain for one arm with a parallel gripper.
; Boxes stand at named poses; the hand holds at most one box, by one of six grasp types
; (seen from the robot: from above with the fingers along x or y, or from the front, rear,
; left or right side). Which grasp types and poses are geometrically feasible is not
; modelled here: the planner asks the motion planner (and AFP-Net) about that.
(define (domain pick-place)
  (:requirements :strips :typing :negative-preconditions :universal-preconditions)
  (:types box pose grasp)
  (:constants top-x top-y front rear left right - grasp)
  (:predicates
    (at ?b - box ?p - pose)          ; box ?b stands at pose ?p
    (holding ?b - box ?g - grasp)    ; the hand holds ?b with grasp type ?g
    (handempty))
  (:action pick
    :parameters (?b - box ?g - grasp ?p - pose)
    :precondition (and (handempty) (at ?b ?p))
    :effect (and (holding ?b ?g) (not (handempty)) (not (at ?b ?p))))
  (:action place
    :parameters (?b - box ?g - grasp ?p - pose)
    :precondition (and (holding ?b ?g) (forall (?o - box) (not (at ?o ?p))))
    :effect (and (at ?b ?p) (handempty) (not (holding ?b ?g)))))
