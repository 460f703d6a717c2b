"""Planning and simulation through unified-planning: random walks, the solving check.

The only package of cdi_plan whose modules import unified_planning. This ``__init__`` imports none
of them, so ``import cdi_plan.planning`` stays cheap; import the submodules where they are used.
"""
