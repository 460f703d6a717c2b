"""Which SAC implementation learns: SB3's (torch, the reference) or SBX's (JAX, jitted updates).

``[sac] backend`` names one (:data:`cdi_rl.configs.SACBackend`). Both classes are SB3
off-policy algorithms with SB3's API (``learn``, ``predict``, ``save``, callbacks, replay
buffers), so the rest of cdi (the sample-time reward buffer, the CDI callback, the knowledge
folder) does not know which one it drives. SBX (``sbx-rl``, the SB3 team's JAX port) runs
SAC's gradient steps in one compiled call per update, ``gradient_steps`` of them on one sampled
batch: on the tabletop task 1.6x (one env step per update) to 2.8x (eight) the env steps/s of
SB3's (``benchmarks/bench_learning.py``, ``docs/learning-stack.md``). It is an optional extra:
``pip install 'cdi[sbx]'``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, get_args

import numpy as np
from stable_baselines3.common.off_policy_algorithm import OffPolicyAlgorithm

from cdi_plan.exceptions import InputError
from cdi_rl.configs import SACBackend

__all__ = ["backend_of", "load_sac", "random_keys", "sac_class", "set_random_keys"]


def sac_class(backend: str) -> type[OffPolicyAlgorithm]:
    """Return the SAC class of ``backend``.

    :raises InputError: ``backend`` is unknown, or ``sbx`` is not installed.
    """
    if backend == "sb3":
        from stable_baselines3 import SAC

        return SAC
    if backend == "sbx":
        try:
            from cdi_rl.learning.sbx_sac import SBXSAC
        except ImportError as e:
            raise InputError(
                "[sac] backend = \"sbx\" needs sbx-rl: pip install 'cdi[sbx]' "
                '(or set [sac] backend = "sb3")'
            ) from e
        return SBXSAC
    raise InputError(f"[sac] backend: {backend!r} is not one of {', '.join(get_args(SACBackend))}")


def load_sac(path: Path, backend: str, **kwargs: Any) -> OffPolicyAlgorithm:
    """Load a SAC model saved by ``backend``'s class (``kwargs`` as SB3's ``load``)."""
    return sac_class(backend).load(path, **kwargs)


def backend_of(model: OffPolicyAlgorithm) -> str:
    """Return ``model``'s backend: ``sbx`` for SBX's class or a subclass of it, else ``sb3``."""
    return "sbx" if any(c.__module__.split(".")[0] == "sbx" for c in type(model).__mro__) else "sb3"


def random_keys(model: OffPolicyAlgorithm) -> dict[str, np.ndarray]:
    """Return the backend's own random state beside torch's and numpy's (SBX: its JAX keys)."""
    if backend_of(model) != "sbx":
        return {}
    from cdi_rl.learning import sbx_sac

    return sbx_sac.random_keys(model)  # type: ignore[arg-type]


def set_random_keys(model: OffPolicyAlgorithm, keys: dict[str, np.ndarray]) -> None:
    """Restore what :func:`random_keys` returned (nothing for SB3)."""
    if keys and backend_of(model) == "sbx":
        from cdi_rl.learning import sbx_sac

        sbx_sac.set_random_keys(model, keys)  # type: ignore[arg-type]
