; Two boxes placed so close that they intersect in the initial state.
(define (problem collide)
  (:domain pick-place)
  (:objects red green - box  near-1 near-2 spare - pose)
  (:init (handempty)
         (at red near-1)
         (at green near-2))
  (:goal (and (at red spare))))
