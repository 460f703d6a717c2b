; A robot moves between rooms through doors; a door opens only when unlocked, and a key unlocks
; it. Action costs are the low-level steps each operator takes. The cdi-plan demo domain
; (docs/planning.md): the problems in problems/rooms-*.pddl are solvable, need a key, or are
; provably unsolvable.
(define (domain rooms)
  (:requirements :strips :typing :negative-preconditions :action-costs)
  (:types room door key - object)
  (:predicates
    (robot-at ?r - room)
    (connects ?d - door ?a - room ?b - room)
    (open ?d - door)
    (locked ?d - door)
    (key-at ?k - key ?r - room)
    (holding ?k - key)
    (unlocks ?k - key ?d - door)
    (handempty))
  (:functions (total-cost))
  (:action move
    :parameters (?d - door ?from - room ?to - room)
    :precondition (and (robot-at ?from) (connects ?d ?from ?to) (open ?d))
    :effect (and (robot-at ?to) (not (robot-at ?from)) (increase (total-cost) 4)))
  (:action open-door
    :parameters (?d - door ?r - room ?other - room)
    :precondition (and (robot-at ?r) (connects ?d ?r ?other) (not (open ?d)) (not (locked ?d)))
    :effect (and (open ?d) (increase (total-cost) 2)))
  (:action unlock
    :parameters (?d - door ?k - key ?r - room ?other - room)
    :precondition (and (robot-at ?r) (connects ?d ?r ?other) (locked ?d) (holding ?k)
                       (unlocks ?k ?d))
    :effect (and (not (locked ?d)) (increase (total-cost) 3)))
  (:action pick-key
    :parameters (?k - key ?r - room)
    :precondition (and (robot-at ?r) (key-at ?k ?r) (handempty))
    :effect (and (holding ?k) (not (key-at ?k ?r)) (not (handempty)) (increase (total-cost) 1))))
