; Three rooms in a row, doors closed but unlocked: open, move, open, move.
(define (problem rooms-open)
  (:domain rooms)
  (:objects hall kitchen lab - room d1 d2 - door)
  (:init (robot-at hall) (handempty)
         (connects d1 hall kitchen) (connects d1 kitchen hall)
         (connects d2 kitchen lab) (connects d2 lab kitchen))
  (:goal (robot-at lab))
  (:metric minimize (total-cost)))
