; No feasible plan, symbolically solvable: the jar, out of reach on the far end of the counter,
; must go onto the lower level of the rack; the tin goes up to the upper level.
(define (problem rack-far-2)
  (:domain stockroom)
  (:objects jar tin - crate  low-1 low-2 up-1 far-counter counter-1 - slot)
  (:init (gripper-idle) (stored jar far-counter) (stored tin counter-1)
         (free low-1) (free low-2) (free up-1))
  (:goal (and (stored jar low-2) (stored tin up-1))))
