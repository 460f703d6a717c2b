"""The Intrinsic Curiosity Module (Pathak et al., 2017), in torch.

An encoder ``φ`` maps an observation to features; an inverse model predicts the action from
``(φ(s), φ(s'))``; a forward model predicts ``φ(s')`` from ``(φ(s), a)``. The module is trained
on ``(1 - β)·L_inverse + β·L_forward`` and pays the intrinsic reward
``R_intrinsic = η/2·‖φ̂(s') - φ(s')‖²``, divided by a running standard deviation of the raw
rewards (:class:`RunningScale`) and clipped. The inverse loss is the mean squared error for
``Box`` actions and the cross-entropy for ``Discrete`` ones. The forward loss does not move the
encoder through its target ``φ(s')`` (the target is detached), so the features are shaped by the
inverse model only, as in the paper, and cannot collapse to make the forward error vanish.

Needs torch (the ``rl`` extra).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

try:
    import torch
    from torch import nn
    from torch.nn import functional as F
except ImportError as e:  # pragma: no cover - exercised only without the extra
    raise ImportError("cdi_rl.learning.icm needs torch: pip install 'cdi[rl]'") from e

from cdi_rl.configs import ICMConfig

__all__ = ["ICM", "Curiosity", "ICMLosses", "RunningScale", "mlp"]


def mlp(sizes: Sequence[int], *, out_activation: bool = False) -> nn.Sequential:
    """Return a multi-layer perceptron ``sizes[0] → … → sizes[-1]`` with ELU activations."""
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2 or out_activation:
            layers.append(nn.ELU())
    return nn.Sequential(*layers)


@dataclass(frozen=True, slots=True)
class ICMLosses:
    """The losses of one ICM update (floats, for logging)."""

    inverse: float
    forward: float
    total: float


class ICM(nn.Module):
    """Encoder, inverse model and forward model.

    :param obs_dim: length of the (flat) observation features.
    :param action_dim: length of a continuous action, or the number of discrete actions.
    :param discrete: whether actions are indices (``Discrete``) rather than vectors (``Box``).
    :param config: sizes and coefficients.
    """

    def __init__(
        self, obs_dim: int, action_dim: int, *, discrete: bool = False, config: ICMConfig
    ) -> None:
        super().__init__()
        self.obs_dim, self.action_dim, self.discrete = obs_dim, action_dim, discrete
        self.config = config
        k = config.feature_dim
        self.encoder = mlp([obs_dim, *config.encoder_hidden, k])
        self.inverse = mlp([2 * k, *config.model_hidden, action_dim])
        self.forward_model = mlp([k + action_dim, *config.model_hidden, k])

    def encode(self, obs: torch.Tensor) -> torch.Tensor:
        """Return ``φ(obs)``."""
        return self.encoder(obs)  # type: ignore[no-any-return]

    def _action_input(self, actions: torch.Tensor) -> torch.Tensor:
        if self.discrete:
            return F.one_hot(actions.reshape(-1).long(), self.action_dim).float()
        return actions.reshape(-1, self.action_dim).float()

    def forward(
        self, obs: torch.Tensor, actions: torch.Tensor, next_obs: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Return the inverse loss, the forward loss and the per-sample forward error.

        The per-sample error is ``½·‖φ̂(s') - φ(s')‖²`` (summed over features), the forward loss
        its batch mean divided by the feature size.
        """
        phi, phi_next = self.encode(torch.cat([obs, next_obs])).chunk(2)  # one encoder call
        a = self._action_input(actions)
        predicted = self.inverse(torch.cat([phi, phi_next], dim=-1))
        if self.discrete:
            inverse = F.cross_entropy(predicted, actions.reshape(-1).long())
        else:
            inverse = F.mse_loss(predicted, a)
        phi_hat = self.forward_model(torch.cat([phi, a], dim=-1))
        error = 0.5 * (phi_hat - phi_next.detach()).pow(2).sum(dim=-1)
        return inverse, error.mean() / self.config.feature_dim, error


class RunningScale:
    """A running variance (Chan et al.'s parallel update) used to divide rewards by their std.

    :param eps: added to the variance before the square root.
    """

    def __init__(self, eps: float = 1e-8) -> None:
        self.mean, self.var, self.count, self.eps = 0.0, 1.0, 0.0, eps

    def update(self, values: np.ndarray) -> None:
        """Fold a batch of values into the running mean and variance."""
        n = float(values.size)
        if n == 0:
            return
        m, v = float(values.mean()), float(values.var())
        total = self.count + n
        delta = m - self.mean
        m2 = self.var * self.count + v * n + delta**2 * self.count * n / total
        self.mean, self.var, self.count = self.mean + delta * n / total, m2 / total, total

    @property
    def std(self) -> float:
        """Return the running standard deviation."""
        return float(np.sqrt(self.var + self.eps))

    def state_dict(self) -> dict[str, float]:
        """Return the statistics (for checkpoints)."""
        return {"mean": self.mean, "var": self.var, "count": self.count}

    def load_state_dict(self, state: dict[str, float]) -> None:
        """Restore statistics saved by :meth:`state_dict`."""
        self.mean, self.var, self.count = state["mean"], state["var"], state["count"]


class Curiosity:
    """An ICM with its optimiser and reward scale: the bonus and the updates.

    :param obs_dim: length of the observation features the ICM reads.
    :param action_dim: action length (or number of discrete actions).
    :param config: ICM configuration.
    :param discrete: whether actions are discrete.
    :param device: torch device.
    """

    def __init__(
        self,
        obs_dim: int,
        action_dim: int,
        config: ICMConfig | None = None,
        *,
        discrete: bool = False,
        device: str | torch.device = "cpu",
    ) -> None:
        self.config = config or ICMConfig()
        self.device = torch.device(device)
        self.model = ICM(obs_dim, action_dim, discrete=discrete, config=self.config)
        self.model.to(self.device)
        self.optimizer = _adam(self.model, self.config.learning_rate)
        self.scale = RunningScale()
        self.updates = 0
        self.last_losses: ICMLosses | None = None
        self._mode_dependent = any(
            isinstance(m, (nn.Dropout, nn.modules.batchnorm._BatchNorm))
            for m in self.model.modules()
        )

    def raw_bonus(
        self, obs: torch.Tensor, actions: torch.Tensor, next_obs: torch.Tensor
    ) -> torch.Tensor:
        """Return ``η/2·‖φ̂(s') - φ(s')‖²`` per sample, in eval mode and without gradients."""
        was_training = self.model.training
        self.model.eval()
        with torch.no_grad():
            _, _, error = self.model(obs, actions, next_obs)
        self.model.train(was_training)
        return torch.as_tensor(self.config.eta * error)

    def bonus(
        self,
        obs: torch.Tensor,
        actions: torch.Tensor,
        next_obs: torch.Tensor,
        *,
        update_scale: bool = True,
    ) -> torch.Tensor:
        """Return the normalised, clipped intrinsic reward per sample.

        :param update_scale: fold this batch's raw rewards into the running scale first.
        """
        return self._scaled(self.raw_bonus(obs, actions, next_obs), update_scale=update_scale)

    def _scaled(self, raw: torch.Tensor, *, update_scale: bool) -> torch.Tensor:
        if not self.config.normalise:
            out = raw
        else:
            if update_scale:
                self.scale.update(raw.cpu().numpy())
            out = raw / self.scale.std
        return out.clamp(max=self.config.clip) if self.config.clip > 0 else out

    def update(self, obs: torch.Tensor, actions: torch.Tensor, next_obs: torch.Tensor) -> ICMLosses:
        """Take one gradient step on ``(1 - β)·L_inverse + β·L_forward``."""
        self.model.train()
        inverse, forward, _ = self.model(obs, actions, next_obs)
        return self._step(inverse, forward)

    def bonus_and_update(
        self, obs: torch.Tensor, actions: torch.Tensor, next_obs: torch.Tensor
    ) -> torch.Tensor:
        """Return :meth:`bonus` under the current model, then :meth:`update` on the batch.

        The ICM has no layer that behaves differently in train and eval mode (checked), so one
        forward pass serves both: the bonus is read before the optimiser step.
        """
        if self._mode_dependent:
            out = self.bonus(obs, actions, next_obs)
            self.update(obs, actions, next_obs)
            return out
        self.model.train()
        inverse, forward, error = self.model(obs, actions, next_obs)
        out = self._scaled(self.config.eta * error.detach(), update_scale=True)
        self._step(inverse, forward)
        return out

    def _step(self, inverse: torch.Tensor, forward: torch.Tensor) -> ICMLosses:
        beta = self.config.beta
        loss = (1.0 - beta) * inverse + beta * forward
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()  # type: ignore[no-untyped-call,unused-ignore]
        self.optimizer.step()
        self.updates += 1
        values = torch.stack([inverse.detach(), forward.detach(), loss.detach()]).tolist()
        self.last_losses = ICMLosses(*values)
        return self.last_losses

    def state_dict(self) -> dict[str, Any]:
        """Return everything needed to resume: parameters, optimiser, scale, update count."""
        return {
            "model": self.model.state_dict(),
            "optimizer": self.optimizer.state_dict(),
            "scale": self.scale.state_dict(),
            "updates": self.updates,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Restore a state saved by :meth:`state_dict`."""
        self.model.load_state_dict(state["model"])
        self.optimizer.load_state_dict(state["optimizer"])
        self.scale.load_state_dict(state["scale"])
        self.updates = int(state["updates"])


def _adam(model: nn.Module, lr: float) -> torch.optim.Adam:
    """Return Adam, fused (one kernel for all parameters: 4x faster here) where torch has it."""
    try:
        return torch.optim.Adam(model.parameters(), lr=lr, fused=True)
    except (RuntimeError, TypeError, ValueError):  # pragma: no cover - older torch or device
        return torch.optim.Adam(model.parameters(), lr=lr)
