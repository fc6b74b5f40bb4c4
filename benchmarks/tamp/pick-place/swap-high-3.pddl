; Swap, 3 boxes, other plate heights: the box on the low plate goes onto the high plate, the
; one there onto the table, and the one on the table onto the low plate; every goal pose is
; occupied at the start, so the spare pose is needed in between.
(define (problem swap-high-3)
  (:domain pick-place)
  (:objects red green blue - box  on-low on-high table-1 spare-1 - pose)
  (:init (handempty) (at red on-low) (at green on-high) (at blue table-1))
  (:goal (and (at red on-high) (at green table-1) (at blue on-low))))
