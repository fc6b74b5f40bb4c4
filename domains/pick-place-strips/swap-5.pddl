; Swap, 5 boxes (Ait Bouhsain et al., ICRA 2023, Fig. 4c): boxes on the table, on raised plates
; and under a plate move in a cycle to each other's poses; every goal pose is occupied at the
; start, so spare poses on the table are needed in between.
; STRIPS version: every pose that no box stands at starts (clear).
(define (problem swap-5)
  (:domain pick-place-strips)
  (:objects
    red green blue magenta orange - box
    on-left on-high on-right under-right table-front spare-1 spare-2 spare-3 - pose)
  (:init
    (handempty)
    (at red on-left)
    (at orange on-high)
    (at blue on-right)
    (at magenta under-right)
    (at green table-front)
    (clear spare-1)
    (clear spare-2)
    (clear spare-3))
  (:goal (and
      (at red on-high)
      (at orange on-left)
      (at green on-right)
      (at blue under-right)
      (at magenta table-front)))
)
