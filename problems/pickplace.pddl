; The base task of the tabletop world: put the can into the drop bin. The initial state is what
; the detector reports after `reset(seed=0)` of the base world (cdi_rl.envs, 1 cm grid).
(define (problem pickplace-base)
  (:domain pickplace)
  (:objects
    gripper - arm
    can - item
    pick_bin drop_bin - location)
  (:init
    (at can pick_bin)
    (gripper_open gripper)
    (light_on)
    (= (distance can drop_bin) 0.64)
    (= (distance gripper can) 0.24)
    (= (distance gripper drop_bin) 0.46)
    (= (distance gripper pick_bin) 0.2)
    (= (height can) 0)
    (= (height gripper) 0.15))
  (:goal (at can drop_bin)))
