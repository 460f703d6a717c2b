"""SBX's SAC, its policy drawing an exploring action in one compiled call instead of three.

SBX's ``SACPolicy._predict`` splits its key (``jax.random.split``, one dispatch), then samples
(a jitted call), then the key halves live on as two device arrays: on the small tabletop
networks the dispatches, not the arithmetic, are most of an env step's cost. :class:`FastSACPolicy`
does the same split and the same draw inside one jitted function, so it draws exactly the
actions SBX's policy draws with the same key (``tests/rl/test_backends.py``) at a fraction of
the overhead. Needs ``sbx-rl`` (``pip install 'cdi[sbx]'``); imported only by
:mod:`cdi_rl.learning.backends` when ``[sac] backend = "sbx"``.

:class:`SBXSAC` is SBX's ``SAC`` with :class:`FastSACPolicy` as its ``"MlpPolicy"`` and
``"MultiInputPolicy"`` (HER's): nothing
else changes (updates, entropy, target networks are SBX's).
"""

from __future__ import annotations

from typing import Any, ClassVar

import jax
import numpy as np
from sbx import SAC
from sbx.sac.policies import SACPolicy

__all__ = ["SBXSAC", "FastSACPolicy", "random_keys", "set_random_keys"]


@jax.jit
def _split_and_sample(actor_state: Any, observations: Any, key: jax.Array) -> Any:
    key, noise_key = jax.random.split(key, 2)
    action = actor_state.apply_fn(actor_state.params, observations).sample(seed=noise_key)
    return key, noise_key, action


class FastSACPolicy(SACPolicy):
    """SBX's ``SACPolicy``; an exploring action is one compiled call (same keys, same draws)."""

    def _predict(  # type: ignore[override]  # SBX's policies take numpy, not torch
        self, observation: np.ndarray, deterministic: bool = False
    ) -> Any:
        if deterministic or self.use_sde:
            return super()._predict(observation, deterministic=deterministic)
        self.key, self.noise_key, action = _split_and_sample(
            self.actor_state, observation, self.key
        )
        return action


class SBXSAC(SAC):
    """SBX's ``SAC``; ``"MlpPolicy"`` and ``"MultiInputPolicy"`` are :class:`FastSACPolicy`."""

    policy_aliases: ClassVar[dict[str, type[SACPolicy]]] = {
        **SAC.policy_aliases,
        "MlpPolicy": FastSACPolicy,
        "MultiInputPolicy": FastSACPolicy,  # SBX flattens Dict observations into the same MLP
    }


def random_keys(model: SAC) -> dict[str, np.ndarray]:
    """Return the JAX keys of ``model`` and its policy (what a checkpoint must restore)."""
    policy = model.policy
    return {
        "key": np.asarray(model.key),
        "policy.key": np.asarray(policy.key),
        "policy.noise_key": np.asarray(policy.noise_key),
    }


def set_random_keys(model: SAC, keys: dict[str, np.ndarray]) -> None:
    """Restore the keys :func:`random_keys` returned."""
    model.key = jax.numpy.asarray(keys["key"])
    model.policy.key = jax.numpy.asarray(keys["policy.key"])
    model.policy.noise_key = jax.numpy.asarray(keys["policy.noise_key"])
