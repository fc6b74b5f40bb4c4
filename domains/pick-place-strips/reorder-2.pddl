; Reorder, 2 boxes: boxes on a two-shelf cupboard on the robot's left go to the cupboard on its
; right, in another order (Ait Bouhsain et al., ICRA 2023, Fig. 4a). Boxes on a lower shelf
; cannot be grasped from the top.
; STRIPS version: every pose that no box stands at starts (clear).
(define (problem reorder-2)
  (:domain pick-place-strips)
  (:objects
    red green - box
    a-low-1 a-low-2 a-up-1 a-up-2 b-low-1 b-low-2 b-up-1 b-up-2 - pose)
  (:init
    (handempty)
    (at red a-low-1)
    (at green a-up-1)
    (clear a-low-2)
    (clear a-up-2)
    (clear b-low-1)
    (clear b-low-2)
    (clear b-up-1)
    (clear b-up-2))
  (:goal (and (at red b-up-1) (at green b-low-1)))
)
