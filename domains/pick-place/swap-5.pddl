; Swap, 5 boxes (Ait Bouhsain et al., ICRA 2023, Fig. 4c): boxes on the table, on raised plates
; and under a plate move in a cycle to each other's poses; every goal pose is occupied at the
; start, so spare poses on the table are needed in between.
(define (problem swap-5)
  (:domain pick-place)
  (:objects red green blue magenta orange - box
            left high right-top right-under front spare-1 spare-2 spare-3 - pose)
  (:init (handempty) (at red left) (at orange high) (at blue right-top) (at magenta right-under)
         (at green front))
  (:goal (and (at red high) (at orange left) (at green right-top) (at blue right-under)
              (at magenta front))))
