; Swap, 4 boxes, with a box under a low plate: the box on the plate and the box under it swap
; poses, and so do two boxes on the table; spare poses on the table are needed in between.
(define (problem swap-side-4)
  (:domain pick-place)
  (:objects red green blue orange - box
            on-plate under-plate table-1 table-2 spare-1 spare-2 - pose)
  (:init (handempty) (at red on-plate) (at green under-plate) (at blue table-1)
         (at orange table-2))
  (:goal (and (at red under-plate) (at green on-plate) (at blue table-2) (at orange table-1))))
