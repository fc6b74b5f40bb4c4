; Reorder, 10 boxes: five boxes on the lower shelf and five on the upper shelf of the left
; cupboard; in the goal, the lower five are on the upper shelf of the right cupboard and the
; upper five on its lower shelf. Boxes on a lower shelf cannot be grasped from the top.
(define (problem reorder-10)
  (:domain pick-place)
  (:objects red green blue magenta orange cyan yellow purple brown gray - box
            a-low-1 a-low-2 a-low-3 a-low-4 a-low-5 a-up-1 a-up-2 a-up-3 a-up-4 a-up-5
            b-low-1 b-low-2 b-low-3 b-low-4 b-low-5 b-up-1 b-up-2 b-up-3 b-up-4 b-up-5 - pose)
  (:init (handempty)
         (at red a-low-1) (at green a-low-2) (at blue a-low-3) (at magenta a-low-4)
         (at orange a-low-5)
         (at cyan a-up-1) (at yellow a-up-2) (at purple a-up-3) (at brown a-up-4)
         (at gray a-up-5))
  (:goal (and (at red b-up-1) (at green b-up-2) (at blue b-up-3) (at magenta b-up-4)
              (at orange b-up-5)
              (at cyan b-low-1) (at yellow b-low-2) (at purple b-low-3) (at brown b-low-4)
              (at gray b-low-5))))
