; A random problem: bench.random_problems, seed 2028, layout cupboards, 4 boxes, 2 spare poses.
(define (problem cupboards-4)
  (:domain pick-place)
  (:objects b0 b1 b2 b3 - box  p0 p1 p2 p3 p4 p5 - pose)
  (:init (handempty) (at b0 p0) (at b1 p1) (at b2 p2) (at b3 p3))
  (:goal (and (at b1 p4) (at b0 p0) (at b2 p2) (at b3 p3))))
