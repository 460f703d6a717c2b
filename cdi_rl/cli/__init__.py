"""The console scripts of ``cdi_rl``, one module each.

``cdi-world`` (:mod:`.world`), ``cdi-rm`` (:mod:`.rm`), ``cdi-train`` (:mod:`.train`),
``cdi-adapt`` (:mod:`.adapt`) and ``cdi-experiment`` (:mod:`.experiment`), all
:class:`cdi_plan.cli.common.CdiCommand` commands; :mod:`.options` holds what they share beyond
it. Only these modules print or exit.
"""
