; A kitchen-counter domain written from scratch, with its own names: items on spots, a hand
; that holds one item "how" it was grabbed. bridge.yaml maps these names to geometry.
(define (domain counter)
  (:requirements :strips :typing :negative-preconditions)
  (:types item spot approach)
  (:constants overhead across frontal behind port starboard - approach)
  (:predicates (on-spot ?i - item ?s - spot) (in-hand ?i - item ?a - approach)
               (free-hand) (vacant ?s - spot))
  (:action grab
    :parameters (?a - approach ?i - item ?s - spot)
    :precondition (and (free-hand) (on-spot ?i ?s))
    :effect (and (in-hand ?i ?a) (vacant ?s) (not (free-hand)) (not (on-spot ?i ?s))))
  (:action put
    :parameters (?i - item ?s - spot ?a - approach)
    :precondition (and (in-hand ?i ?a) (vacant ?s))
    :effect (and (on-spot ?i ?s) (free-hand) (not (vacant ?s)) (not (in-hand ?i ?a)))))
