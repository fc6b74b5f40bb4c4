; Restock: the jar goes up to the upper level of the rack, the can next to it out to the
; counter, and the tin from the counter onto the lower level of the rack.
(define (problem rack-3)
  (:domain stockroom)
  (:objects jar can tin - crate  low-1 low-2 low-3 up-1 up-2 counter-1 counter-2 - slot)
  (:init (gripper-idle) (stored jar low-1) (stored can low-2) (stored tin counter-1)
         (free low-3) (free up-1) (free up-2) (free counter-2))
  (:goal (and (stored jar up-1) (stored can counter-2) (stored tin low-3))))
