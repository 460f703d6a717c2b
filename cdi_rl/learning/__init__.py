"""The learning stack: SB3's SAC, unchanged, extended through its hooks (needs the ``rl`` extra).

- :mod:`.icm`: the intrinsic curiosity module (ICM);
- :mod:`.rewards`: rewards computed at sample time (machine reward, CRM, dense potential,
  curiosity), numpy only;
- :mod:`.buffer`: the replay buffer SAC gets as ``replay_buffer_class``;
- :mod:`.agent`: the one agent factory;
- :mod:`.callbacks`, :mod:`.progress`: evaluation, checkpoints and progress during ``learn``;
- :mod:`.eval_log`: ``eval.csv``; :mod:`.curves`: learning curves as PNG;
- :mod:`.task`: a novelty's failed operator as a learning task (its oracle plan), and
  :mod:`.train`: ``cdi-train``'s resumable run.
"""
