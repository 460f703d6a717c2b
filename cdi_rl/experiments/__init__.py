"""Experiments: the methods compared, the paper's metrics, grids, backends and reports.

``cdi-experiment experiment.toml`` (:mod:`.cli`) reads a grid (:mod:`.grid`), runs each
method (:mod:`.methods`, :mod:`.her`) on each world, novelty and seed in local processes or Ray
tasks (:mod:`.backends`, :mod:`.runs`), and writes its report (:mod:`.report`: ``results.csv``,
``summary.md``, ``km.csv``, ``curves.png``, ``km.png``) with ``T_adapt`` and ``SR_post``
(:mod:`.metrics`) and their statistics (:mod:`.survival`, :mod:`.intervals`,
:mod:`.significance`). See ``docs/experiments.md``. Importing this package loads no torch.
"""
