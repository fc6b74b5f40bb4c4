; Unpack, 5 boxes (Ait Bouhsain et al., ICRA 2023, Fig. 4b): five boxes packed on a tray go, in a
; given order, onto the lower level of a long shelf, where top grasps do not fit.
; STRIPS version: every pose that no box stands at starts (clear).
(define (problem unpack-5)
  (:domain pick-place-strips)
  (:objects
    red green blue magenta orange - box
    tray-1 tray-2 tray-3 tray-4 tray-5 shelf-1 shelf-2 shelf-3 shelf-4 shelf-5 - pose)
  (:init
    (handempty)
    (at red tray-1)
    (at green tray-2)
    (at blue tray-3)
    (at magenta tray-4)
    (at orange tray-5)
    (clear shelf-1)
    (clear shelf-2)
    (clear shelf-3)
    (clear shelf-4)
    (clear shelf-5))
  (:goal (and
      (at magenta shelf-1)
      (at green shelf-2)
      (at red shelf-3)
      (at blue shelf-4)
      (at orange shelf-5)))
)
