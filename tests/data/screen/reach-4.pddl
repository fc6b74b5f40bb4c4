; A random problem: bench.random_problems, seed 2000, layout reach, 4 boxes, 2 spare poses.
(define (problem reach-4-2000)
  (:domain pick-place)
  (:objects b0 b1 b2 b3 - box  p0 p1 p2 p3 p4 p5 - pose)
  (:init (handempty) (at b0 p0) (at b1 p1) (at b2 p2) (at b3 p3))
  (:goal (and (at b0 p3) (at b1 p5) (at b2 p1) (at b3 p2))))
