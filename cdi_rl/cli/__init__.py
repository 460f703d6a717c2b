"""The console scripts of ``cdi_rl``, one module each.

``cdi-world`` (:mod:`.world`), ``cdi-rm`` (:mod:`.rm`), ``cdi-train`` (:mod:`.train`),
``cdi-adapt`` (:mod:`.adapt`) and ``cdi-experiment`` (:mod:`.experiment`). Only these modules
print or exit.
"""
