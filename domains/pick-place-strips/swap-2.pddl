; Swap, 2 boxes (Ait Bouhsain et al., ICRA 2023, Fig. 4c): a box on a raised plate and a box on
; the table swap poses; both goal poses are occupied, so a spare pose is needed in between.
; STRIPS version: every pose that no box stands at starts (clear).
(define (problem swap-2)
  (:domain pick-place-strips)
  (:objects red green - box on-left table-front spare-1 spare-2 - pose)
  (:init
    (handempty)
    (at red on-left)
    (at green table-front)
    (clear spare-1)
    (clear spare-2))
  (:goal (and (at red table-front) (at green on-left)))
)
