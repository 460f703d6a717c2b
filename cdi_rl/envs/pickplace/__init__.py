"""The pick-and-place task that the tabletop and robosuite worlds share.

Observation layout (:mod:`.observation`), detector, known domain and base operators
(:mod:`.operators`), scripted controllers and executors, novelties (:mod:`.novelties`) and their
oracles (:mod:`.oracles`), landmark pokes (:mod:`.pokes`), the tabletop geometry, and
:class:`~cdi_rl.envs.pickplace.world.PickPlaceWorld`, the task as a
:class:`~cdi_rl.envs.world.World`.
"""
