"""Curiosity-Driven Imagination (Algorithm 2) inside hybrid planning and learning (Algorithm 1).

- :mod:`.hybrid`: the hybrid agent (Algorithm 1): plan, execute, detect a failure, call CDI;
- :mod:`.discover`: CDI (Algorithm 2) on a Stretch-IPT, with its pieces :mod:`.values`,
  :mod:`.environment` (the modified MDP), :mod:`.loop` (what each episode teaches),
  :mod:`.repairs`, :mod:`.exploration`, :mod:`.experience` (``T_k``), :mod:`.callback` and
  :mod:`.observe`;
- :mod:`.knowledge`: what the agent keeps between runs; :mod:`.run_files`: a run's files;
- :mod:`.adapt`: the toolkit's main job (``cdi-adapt``), novelty after novelty.

Everything about a world comes through :class:`cdi_rl.envs.world.World`.
"""
