; The known (base) domain of the rooms world (cdi_rl.envs.rooms, world "rooms"): a disc robot in
; three rooms in a row (west | mid | east), joined by doorways d1 and d2 with sliding doors,
; delivers a parcel from mid into east. Same vocabulary as the rooms detector (docs/worlds.md,
; "The rooms world"): locked, light_on, the pads and the distance fluents are perceived but used
; by no base operator; they are declared so that learned operators can use them. Types are named
; apart from the objects (robot - agent), since unified-planning rejects a shared name. (Not the
; cdi-plan demo domain domains/rooms.pddl, a symbolic puzzle with no world behind it.)
(define (domain delivery)
  (:requirements :strips :typing :negative-preconditions :numeric-fluents)
  (:types agent item room doorway pad - object)
  (:predicates
    (in ?r - agent ?m - room)
    (at ?o - item ?m - room)
    (near ?r - agent ?o - item)
    (holding ?r - agent ?o - item)
    (hand_open ?r - agent)
    (connects ?d - doorway ?from - room ?to - room)
    (open ?d - doorway)
    (locked ?d - doorway)
    (light_on ?m - room))
  (:functions
    (distance ?a - object ?b - object))
  (:action reach
    :parameters (?r - agent ?o - item ?m - room)
    :precondition (and (in ?r ?m) (at ?o ?m) (hand_open ?r))
    :effect (near ?r ?o))
  (:action pick
    :parameters (?r - agent ?o - item ?m - room)
    :precondition (and (in ?r ?m) (at ?o ?m) (near ?r ?o) (hand_open ?r))
    :effect (and (holding ?r ?o) (not (at ?o ?m)) (not (hand_open ?r))))
  (:action move
    :parameters (?r - agent ?from - room ?to - room ?d - doorway)
    :precondition (and (in ?r ?from) (connects ?d ?from ?to))
    :effect (and (in ?r ?to) (not (in ?r ?from)) (open ?d)))
  (:action drop
    :parameters (?r - agent ?o - item ?m - room)
    :precondition (and (in ?r ?m) (holding ?r ?o))
    :effect (and (at ?o ?m) (hand_open ?r) (not (holding ?r ?o)))))
