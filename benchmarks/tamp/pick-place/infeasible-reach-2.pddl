; No feasible plan, symbolically solvable: the red box, out of reach, must go onto the plate,
; and the green box must go where the red box stood.
(define (problem infeasible-reach-2)
  (:domain pick-place)
  (:objects red green - box  far near on-plate spare-1 - pose)
  (:init (handempty) (at red far) (at green near))
  (:goal (and (at red on-plate) (at green far))))
