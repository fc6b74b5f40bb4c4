; Unpack, 3 boxes, loose spacing: boxes 0.15 m apart on a tray go onto the lower level of a
; shelf (top z = 0.20) under an upper level, where top grasps do not fit.
(define (problem unpack-loose-3)
  (:domain pick-place)
  (:objects red green blue - box  tray-1 tray-2 tray-3 shelf-1 shelf-2 shelf-3 - pose)
  (:init (handempty) (at red tray-1) (at green tray-2) (at blue tray-3))
  (:goal (and (at blue shelf-1) (at red shelf-2) (at green shelf-3))))
