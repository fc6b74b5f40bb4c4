; Swap, 2 boxes (Ait Bouhsain et al., ICRA 2023, Fig. 4c): a box on a raised plate and a box on
; the table swap poses; both goal poses are occupied, so a spare pose is needed in between.
(define (problem swap-2)
  (:domain pick-place)
  (:objects red green - box  left front spare-1 spare-2 - pose)
  (:init (handempty) (at red left) (at green front))
  (:goal (and (at red front) (at green left))))
