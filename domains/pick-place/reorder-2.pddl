; Reorder, 2 boxes: boxes on a two-shelf cupboard on the robot's left go to the cupboard on its
; right, in another order (Ait Bouhsain et al., ICRA 2023, Fig. 4a). Boxes on a lower shelf
; cannot be grasped from the top.
(define (problem reorder-2)
  (:domain pick-place)
  (:objects red green - box
            a-low-1 a-low-2 a-up-1 a-up-2 b-low-1 b-low-2 b-up-1 b-up-2 - pose)
  (:init (handempty) (at red a-low-1) (at green a-up-1))
  (:goal (and (at red b-up-1) (at green b-low-1))))
