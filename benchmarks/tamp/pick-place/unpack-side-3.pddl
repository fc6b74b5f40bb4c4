; Unpack, 3 boxes, with a box under the shelf: the gray box on the lower level of the shelf
; must make room and go to the tray (by a side grasp), and the two boxes on the tray go onto the
; shelf, one of them where the gray box stood.
(define (problem unpack-side-3)
  (:domain pick-place)
  (:objects red green gray - box  tray-1 tray-2 tray-3 shelf-1 shelf-2 shelf-3 - pose)
  (:init (handempty) (at red tray-1) (at green tray-2) (at gray shelf-2))
  (:goal (and (at red shelf-2) (at green shelf-3) (at gray tray-3))))
