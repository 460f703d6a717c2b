; The known (base) domain of the pick-and-place worlds (cdi_rl.envs): a gripper puts a can from
; the pick bin into the drop bin. Same vocabulary as the tabletop detector (docs/worlds.md):
; the door, zone objects, light_on and the numeric fluents are perceived but used by no base
; operator; they are declared so that learned operators can use them. Types are named apart from
; the objects (gripper - arm, door - doorway) since unified-planning rejects a shared name.
(define (domain pickplace)
  (:requirements :strips :typing :negative-preconditions :numeric-fluents)
  (:types arm item location doorway zone - object)
  (:predicates
    (at ?o - item ?l - location)
    (at_gripper ?g - arm ?l - location)
    (near ?g - arm ?o - item)
    (grasped ?o - item)
    (gripper_open ?g - arm)
    (open ?d - doorway)
    (locked ?d - doorway)
    (light_on))
  (:functions
    (distance ?a - object ?b - object)
    (height ?a - object)
    (opening ?d - doorway))
  (:action reach_pick
    :parameters (?g - arm ?o - item ?l - location)
    :precondition (and (at ?o ?l) (gripper_open ?g) (not (grasped ?o)))
    :effect (and (at_gripper ?g ?l) (near ?g ?o)))
  (:action pick
    :parameters (?g - arm ?o - item ?l - location)
    :precondition (and (at_gripper ?g ?l) (near ?g ?o) (at ?o ?l) (gripper_open ?g)
                       (not (grasped ?o)))
    :effect (and (grasped ?o) (not (at ?o ?l)) (not (gripper_open ?g))))
  (:action reach_drop
    :parameters (?g - arm ?o - item ?from - location ?to - location)
    :precondition (and (at_gripper ?g ?from) (grasped ?o))
    :effect (and (at_gripper ?g ?to) (not (at_gripper ?g ?from))))
  (:action drop
    :parameters (?g - arm ?o - item ?l - location)
    :precondition (and (at_gripper ?g ?l) (grasped ?o))
    :effect (and (at ?o ?l) (gripper_open ?g) (not (grasped ?o)) (not (near ?g ?o)))))
