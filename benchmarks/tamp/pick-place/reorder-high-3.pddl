; Reorder, 3 boxes, other shelf heights (lower shelf top at z = 0.05, upper at z = 0.45): two
; boxes on the lower shelf and one on the upper shelf of the left cupboard go to the other level
; of the right cupboard.
(define (problem reorder-high-3)
  (:domain pick-place)
  (:objects red green blue - box
            a-low-1 a-low-2 a-low-3 a-up-1 a-up-2 a-up-3
            b-low-1 b-low-2 b-low-3 b-up-1 b-up-2 b-up-3 - pose)
  (:init (handempty) (at red a-low-1) (at green a-low-2) (at blue a-up-1))
  (:goal (and (at red b-up-1) (at green b-up-2) (at blue b-low-1))))
