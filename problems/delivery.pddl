; The base task of the rooms world (domain domains/delivery.pddl): carry the parcel from mid into
; east. The initial state is what the rooms detector reports after `reset(seed=0)` of the base
; world, its distances on the 1 cm grid (cdi_rl.envs.rooms; tests/rl/envs/test_rooms.py checks it).
(define (problem delivery-base)
  (:domain delivery)
  (:objects
    robot - agent
    parcel - item
    west mid east - room
    d1 d2 - doorway)
  (:init
    (in robot west)
    (at parcel mid)
    (hand_open robot)
    (connects d1 west mid)
    (connects d1 mid west)
    (connects d2 mid east)
    (connects d2 east mid)
    (light_on west)
    (light_on mid)
    (light_on east)
    (= (distance robot d1) 0.52)
    (= (distance robot d2) 1.47)
    (= (distance robot parcel) 0.76))
  (:goal (at parcel east)))
