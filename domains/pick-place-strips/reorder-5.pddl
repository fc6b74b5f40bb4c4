; Reorder, 5 boxes (Ait Bouhsain et al., ICRA 2023, Fig. 4a): three boxes on the lower shelf
; and two on the upper shelf of the left cupboard; in the goal, the three are on the upper
; shelf of the right cupboard and the two on its lower shelf.
; STRIPS version: every pose that no box stands at starts (clear).
(define (problem reorder-5)
  (:domain pick-place-strips)
  (:objects
    red green blue magenta orange - box
    a-low-1 a-low-2 a-low-3 a-up-1 a-up-2 a-up-3 b-low-1 b-low-2 b-low-3 b-up-1 b-up-2 b-up-3 - pose)
  (:init
    (handempty)
    (at red a-low-1)
    (at green a-low-2)
    (at blue a-low-3)
    (at magenta a-up-1)
    (at orange a-up-2)
    (clear a-up-3)
    (clear b-low-1)
    (clear b-low-2)
    (clear b-low-3)
    (clear b-up-1)
    (clear b-up-2)
    (clear b-up-3))
  (:goal (and
      (at red b-up-1)
      (at green b-up-2)
      (at blue b-up-3)
      (at magenta b-low-1)
      (at orange b-low-2)))
)
