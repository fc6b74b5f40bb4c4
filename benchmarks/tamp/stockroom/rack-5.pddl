; Restock, 5 crates: the jar (hemmed in by the can) goes up, the can out to the counter, the
; soap from the upper level down, and the tin and cup from the counter into the rack, the cup
; where the soap stood.
(define (problem rack-5)
  (:domain stockroom)
  (:objects jar can soap tin cup - crate
            low-1 low-2 low-3 low-4 up-1 up-2 up-3 counter-1 counter-2 counter-3 - slot)
  (:init (gripper-idle) (stored jar low-1) (stored can low-2) (stored soap up-1)
         (stored tin counter-1) (stored cup counter-2)
         (free low-3) (free low-4) (free up-2) (free up-3) (free counter-3))
  (:goal (and (stored jar up-3) (stored can counter-3) (stored soap low-3) (stored tin low-4)
              (stored cup up-1))))
