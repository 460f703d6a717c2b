; The lab door is locked and no key opens it: provably unsolvable (cdi-plan exits with 1).
(define (problem rooms-locked)
  (:domain rooms)
  (:objects hall kitchen lab - room d1 d2 - door k1 - key)
  (:init (robot-at hall) (handempty) (key-at k1 hall) (unlocks k1 d1) (locked d2)
         (connects d1 hall kitchen) (connects d1 kitchen hall)
         (connects d2 kitchen lab) (connects d2 lab kitchen))
  (:goal (robot-at lab))
  (:metric minimize (total-cost)))
