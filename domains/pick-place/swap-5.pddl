; Swap, 5 boxes (Ait Bouhsain et al., ICRA 2023, Fig. 4c): boxes on the table, on raised plates
; and under a plate move in a cycle to each other's poses; every goal pose is occupied at the
; start, so spare poses on the table are needed in between.
(define (problem swap-5)
  (:domain pick-place)
  (:objects red green blue magenta orange - box
            on-left on-high on-right under-right table-front spare-1 spare-2 spare-3 - pose)
  (:init (handempty) (at red on-left) (at orange on-high) (at blue on-right) (at magenta under-right)
         (at green table-front))
  (:goal (and (at red on-high) (at orange on-left) (at green on-right) (at blue under-right)
              (at magenta table-front))))
