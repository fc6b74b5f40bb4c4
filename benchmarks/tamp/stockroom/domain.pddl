; A stockroom: crates stand in slots (on a counter or on the levels of a rack), and a gripper
; carries one crate at a time, held the way it was taken. Plain STRIPS: instead of asking that
; no crate is in a slot, a `free` fact says so, and every take and stow keeps it up to date.
(define (domain stockroom)
  (:requirements :strips :typing)
  (:types crate slot hold)
  (:constants overhand crosswise facing reverse leftward rightward - hold)
  (:predicates
    (stored ?c - crate ?s - slot)      ; crate ?c stands in slot ?s
    (carrying ?c - crate ?h - hold)    ; the gripper carries ?c, taken with hold ?h
    (gripper-idle)                     ; the gripper carries nothing
    (free ?s - slot))                  ; no crate stands in slot ?s
  (:action take
    :parameters (?c - crate ?s - slot ?h - hold)
    :precondition (and (gripper-idle) (stored ?c ?s))
    :effect (and (carrying ?c ?h) (free ?s) (not (gripper-idle)) (not (stored ?c ?s))))
  (:action stow
    :parameters (?h - hold ?c - crate ?s - slot)
    :precondition (and (carrying ?c ?h) (free ?s))
    :effect (and (stored ?c ?s) (gripper-idle) (not (free ?s)) (not (carrying ?c ?h)))))
