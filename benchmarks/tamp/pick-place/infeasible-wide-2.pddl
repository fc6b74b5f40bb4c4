; No feasible plan, symbolically solvable: the orange box, too wide for the gripper on every
; side, must go onto the plate; the green box must go where it stood.
(define (problem infeasible-wide-2)
  (:domain pick-place)
  (:objects orange green - box  table-1 table-2 on-plate spare-1 - pose)
  (:init (handempty) (at orange table-1) (at green table-2))
  (:goal (and (at orange on-plate) (at green table-1))))
