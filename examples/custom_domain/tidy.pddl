; Put the mug on the shelf and the tin where the mug was.
(define (problem tidy)
  (:domain counter)
  (:objects mug tin - item  counter-left counter-right shelf-middle - spot)
  (:init (free-hand) (on-spot mug counter-left) (on-spot tin counter-right)
         (vacant shelf-middle))
  (:goal (and (on-spot mug shelf-middle) (on-spot tin counter-left))))
