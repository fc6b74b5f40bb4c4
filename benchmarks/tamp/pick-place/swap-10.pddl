; Swap, 10 boxes: five pairs of boxes swap poses (on a plate and on the table, on a plate and
; under it, on the table and on the table); every goal pose is occupied at the start, so the two
; spare poses on the table are needed in between.
(define (problem swap-10)
  (:domain pick-place)
  (:objects red green blue magenta orange cyan yellow purple brown gray - box
            on-left table-1 on-right under-right on-high table-2 table-3 table-4 on-back
            table-5 spare-1 spare-2 - pose)
  (:init (handempty)
         (at red on-left) (at green table-1) (at blue on-right) (at magenta under-right)
         (at orange on-high) (at cyan table-2) (at yellow table-3) (at purple table-4)
         (at brown on-back) (at gray table-5))
  (:goal (and (at red table-1) (at green on-left) (at blue under-right) (at magenta on-right)
              (at orange table-2) (at cyan on-high) (at yellow table-4) (at purple table-3)
              (at brown table-5) (at gray on-back))))
