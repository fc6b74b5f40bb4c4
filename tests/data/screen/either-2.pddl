; Either green to "far", which no grasp type reaches, or green onto the plate: the screen
; drops the places at "far" and the search plans the other way.
(define (problem either-2)
  (:domain pick-place)
  (:objects red green - box  far near on-plate spare-1 - pose)
  (:init (handempty) (at red spare-1) (at green near))
  (:goal (or (at green far) (at green on-plate))))
