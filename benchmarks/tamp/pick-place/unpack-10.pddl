; Unpack, 10 boxes: two trays in front of the robot, one to its right and one to its left, each
; with a row of five boxes; each row goes, in a given order, onto the lower level of the long shelf
; on its own side, where top grasps do not fit.
(define (problem unpack-10)
  (:domain pick-place)
  (:objects red green blue magenta orange cyan yellow purple brown gray - box
            tray-1 tray-2 tray-3 tray-4 tray-5 tray-6 tray-7 tray-8 tray-9 tray-10
            left-1 left-2 left-3 left-4 left-5 right-1 right-2 right-3 right-4 right-5 - pose)
  (:init (handempty)
         (at red tray-1) (at green tray-2) (at blue tray-3) (at magenta tray-4)
         (at orange tray-5) (at cyan tray-6) (at yellow tray-7) (at purple tray-8)
         (at brown tray-9) (at gray tray-10))
  (:goal (and (at blue right-1) (at red right-2) (at green right-3) (at orange right-4)
              (at magenta right-5)
              (at cyan left-1) (at gray left-2) (at yellow left-3) (at brown left-4)
              (at purple left-5))))
