; Unpack, 2 boxes (Ait Bouhsain et al., ICRA 2023, Fig. 4b): boxes close together on a tray go
; under a long shelf, where top grasps do not fit.
; STRIPS version: every pose that no box stands at starts (clear).
(define (problem unpack-2)
  (:domain pick-place-strips)
  (:objects red green - box tray-1 tray-2 shelf-1 shelf-2 - pose)
  (:init
    (handempty)
    (at red tray-1)
    (at green tray-2)
    (clear shelf-1)
    (clear shelf-2))
  (:goal (and (at red shelf-1) (at green shelf-2)))
)
