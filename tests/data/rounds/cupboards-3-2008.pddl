; A random problem: bench.random_problems, seed 2008, layout cupboards, 3 boxes, 2 spare poses.
(define (problem cupboards-3-2008)
  (:domain pick-place)
  (:objects b0 b1 b2 - box  p0 p1 p2 p3 p4 - pose)
  (:init (handempty) (at b0 p0) (at b1 p1) (at b2 p2))
  (:goal (and (at b1 p3) (at b2 p4) (at b0 p0))))
