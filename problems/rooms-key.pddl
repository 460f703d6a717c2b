; The lab door is locked; its key lies in the hall.
(define (problem rooms-key)
  (:domain rooms)
  (:objects hall kitchen lab - room d1 d2 - door k2 - key)
  (:init (robot-at hall) (handempty) (key-at k2 hall) (unlocks k2 d2) (locked d2)
         (connects d1 hall kitchen) (connects d1 kitchen hall)
         (connects d2 kitchen lab) (connects d2 lab kitchen))
  (:goal (and (robot-at lab) (holding k2)))
  (:metric minimize (total-cost)))
