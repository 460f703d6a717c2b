"""One run of an experiment grid: world, novelty, method, seed and the full configuration."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from cdi_rl.configs import TrainConfig

__all__ = ["RunSpec"]


@dataclass(frozen=True, slots=True)
class RunSpec:
    """One run of the grid.

    :ivar world: the world.
    :ivar novelty: the novelty injected.
    :ivar method: the experiment method (``cdi_rl.experiments.methods``).
    :ivar seed: the run's seed.
    :ivar config: the full cdi-train configuration of the run (its ``method`` is the method's
        cdi-train preset; budget, evaluation and seed included).
    :ivar threshold: the success rate that counts as adapted (``T_adapt``).
    """

    world: str
    novelty: str
    method: str
    seed: int
    config: TrainConfig
    threshold: float = 0.8

    @property
    def key(self) -> tuple[str, str, str, int]:
        """Return ``(world, novelty, method, seed)``."""
        return (self.world, self.novelty, self.method, self.seed)

    @property
    def budget(self) -> int:
        """Return the run's step budget."""
        return self.config.steps

    def folder(self, root: str | Path) -> Path:
        """Return the run folder under an experiment's output folder."""
        return Path(root) / self.world / self.novelty / self.method / f"s{self.seed}"

    def label(self) -> str:
        """Return ``world/novelty/method/s<seed>``."""
        return f"{self.world}/{self.novelty}/{self.method}/s{self.seed}"
