; Reorder, 4 boxes, tight spacing (poses 0.095 m apart): four boxes side by side on the lower
; shelf of the left cupboard go to the upper shelf of the right cupboard, in reverse order.
(define (problem reorder-tight-4)
  (:domain pick-place)
  (:objects red green blue orange - box
            a-low-1 a-low-2 a-low-3 a-low-4 a-up-1 a-up-2 a-up-3 a-up-4
            b-low-1 b-low-2 b-low-3 b-low-4 b-up-1 b-up-2 b-up-3 b-up-4 - pose)
  (:init (handempty) (at red a-low-1) (at green a-low-2) (at blue a-low-3) (at orange a-low-4))
  (:goal (and (at orange b-up-1) (at blue b-up-2) (at green b-up-3) (at red b-up-4))))
