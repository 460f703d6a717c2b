"""Reward machines: automata over a plan's checkpoints that pay an RL agent (no torch).

- :mod:`.machine`: :class:`~cdi_rl.rm.machine.RewardMachine` (from an LTLf formula or a plan),
  stepping, counterfactual steps for CRM;
- :mod:`.labelling`: atomic formulas -> bit masks of a symbolic state;
- :mod:`.compile`: guards compiled to mask tests;
- :mod:`.shaping`: potential-based shaping over machine states;
- :mod:`.io`: the JSON format and Graphviz output;
- :mod:`.wrapper`: the Gymnasium wrapper that pays an agent through a machine.
"""
