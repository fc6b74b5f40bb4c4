; Unpack, 10 boxes packed on one tray (the set's first Unpack-10, now kept outside set.yaml as a
; hard open problem): ten boxes on a tray go, in a given order, onto the lower levels of two long
; shelves (five on the left, five on the right), where top grasps do not fit. No planner has
; found a plan for it, and whether one exists is open (benchmarks/tamp/INDEX.md, Open points).
(define (problem unpack-10-packed)
  (:domain pick-place)
  (:objects red green blue magenta orange cyan yellow purple brown gray - box
            tray-1 tray-2 tray-3 tray-4 tray-5 tray-6 tray-7 tray-8 tray-9 tray-10
            left-1 left-2 left-3 left-4 left-5 right-1 right-2 right-3 right-4 right-5 - pose)
  (:init (handempty)
         (at red tray-1) (at green tray-2) (at blue tray-3) (at magenta tray-4)
         (at orange tray-5) (at cyan tray-6) (at yellow tray-7) (at purple tray-8)
         (at brown tray-9) (at gray tray-10))
  (:goal (and (at blue left-1) (at yellow left-2) (at gray left-3) (at green left-4)
              (at cyan left-5)
              (at red right-1) (at magenta right-2) (at orange right-3) (at purple right-4)
              (at brown right-5))))
