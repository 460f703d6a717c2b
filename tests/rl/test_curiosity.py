"""The ICM: loss decreases on a fixed transition, the bonus formula, modes, checkpoints."""

from __future__ import annotations

import copy

import numpy as np
import pytest
import torch

from cdi_rl.configs import ICMConfig
from cdi_rl.learning.icm import ICM, Curiosity, RunningScale

torch.set_num_threads(1)  # small nets: one thread is faster, and fair to the load

SMALL = ICMConfig(feature_dim=8, encoder_hidden=(16,), model_hidden=(16,), normalise=False, clip=0)


def toy_batch(n: int = 64, seed: int = 0) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """A deterministic linear system s' = s + 0.3·[a, 0] (observations 6-D, actions 2-D)."""
    g = torch.Generator().manual_seed(seed)
    s = torch.randn(n, 6, generator=g)
    a = torch.rand(n, 2, generator=g) * 2 - 1
    s2 = s.clone()
    s2[:, :2] += 0.3 * a
    return s, a, s2


def test_icm_loss_decreases_on_a_deterministic_toy_transition() -> None:
    torch.manual_seed(0)
    cur = Curiosity(6, 2, SMALL)
    s, a, s2 = toy_batch()
    first = cur.update(s, a, s2)
    for _ in range(300):
        last = cur.update(s, a, s2)
    assert last.total < 0.3 * first.total
    assert last.inverse < 0.3 * first.inverse
    assert cur.updates == 301


def test_bonus_shrinks_where_the_forward_model_has_learned() -> None:
    torch.manual_seed(1)
    cur = Curiosity(6, 2, SMALL)
    s, a, s2 = toy_batch()
    novel = toy_batch(seed=7)
    novel[2][:, 3:] += 2.0  # a transition unlike the training data
    before = cur.raw_bonus(s, a, s2).mean()
    for _ in range(300):
        cur.update(s, a, s2)
    assert cur.raw_bonus(s, a, s2).mean() < 0.5 * before
    assert cur.raw_bonus(*novel).mean() > cur.raw_bonus(s, a, s2).mean()


def test_raw_bonus_is_eta_half_squared_feature_error() -> None:
    torch.manual_seed(2)
    cfg = ICMConfig(feature_dim=4, encoder_hidden=(8,), model_hidden=(8,), eta=3.0)
    cur = Curiosity(6, 2, cfg)
    s, a, s2 = toy_batch(5)
    m = cur.model
    with torch.no_grad():
        phi, phi2 = m.encoder(s), m.encoder(s2)
        hat = m.forward_model(torch.cat([phi, a], dim=1))
        expected = 3.0 / 2 * ((hat - phi2) ** 2).sum(dim=1)
    torch.testing.assert_close(cur.raw_bonus(s, a, s2), expected)


def test_bonus_is_computed_without_gradients_in_eval_mode() -> None:
    cur = Curiosity(6, 2, SMALL)
    modes: list[bool] = []
    cur.model.encoder.register_forward_hook(lambda mod, i, o: modes.append(mod.training))
    out = cur.bonus(*toy_batch(4))
    assert modes == [False] and not out.requires_grad  # one encoder call for s and s'
    assert cur.model.training  # restored
    cur.update(*toy_batch(4))
    assert modes[-1] is True


def test_bonus_and_update_reads_the_bonus_before_the_step() -> None:
    torch.manual_seed(3)
    cur = Curiosity(6, 2, SMALL)
    twin = copy.deepcopy(cur)
    batch = toy_batch(16)
    fused = cur.bonus_and_update(*batch)
    torch.testing.assert_close(fused, twin.bonus(*batch))
    twin.update(*batch)
    for p, q in zip(cur.model.parameters(), twin.model.parameters(), strict=True):
        torch.testing.assert_close(p, q)


def test_normalised_bonus_divides_by_the_running_std_and_clips() -> None:
    torch.manual_seed(4)
    cfg = ICMConfig(feature_dim=8, encoder_hidden=(16,), model_hidden=(16,), clip=1.5)
    cur = Curiosity(6, 2, cfg)
    batch = toy_batch(32)
    raw = cur.raw_bonus(*batch).numpy()
    out = cur.bonus(*batch).numpy()
    np.testing.assert_allclose(out, np.minimum(raw / np.sqrt(raw.var() + 1e-8), 1.5), rtol=1e-5)


def test_running_scale_matches_the_variance_of_all_batches() -> None:
    rng = np.random.default_rng(0)
    scale, seen = RunningScale(), []
    for n in (3, 10, 1, 40):
        x = rng.normal(2.0, 3.0, n)
        scale.update(x)
        seen.append(x)
    allx = np.concatenate(seen)
    assert scale.mean == pytest.approx(allx.mean())
    assert scale.var == pytest.approx(allx.var())


def test_discrete_actions_use_cross_entropy_and_learn() -> None:
    torch.manual_seed(5)
    model_cfg = ICMConfig(feature_dim=8, encoder_hidden=(16,), model_hidden=(16,))
    cur = Curiosity(4, 3, model_cfg, discrete=True)
    g = torch.Generator().manual_seed(0)
    s = torch.randn(60, 4, generator=g)
    a = torch.randint(0, 3, (60,), generator=g)
    s2 = s + torch.nn.functional.one_hot(a, 4).float()[:, :4] * 0.5
    first = cur.update(s, a, s2).inverse
    for _ in range(200):
        last = cur.update(s, a, s2).inverse
    assert first > np.log(3) * 0.8 and last < 0.5 * first


def test_state_dict_round_trip_gives_the_same_bonus_and_updates() -> None:
    torch.manual_seed(6)
    cur = Curiosity(6, 2, ICMConfig(feature_dim=8, encoder_hidden=(16,), model_hidden=(16,)))
    batch = toy_batch(16)
    for _ in range(5):
        cur.bonus_and_update(*batch)
    other = Curiosity(6, 2, cur.config)
    other.load_state_dict(copy.deepcopy(cur.state_dict()))
    torch.testing.assert_close(other.bonus_and_update(*batch), cur.bonus_and_update(*batch))
    assert other.scale.count == cur.scale.count and other.updates == cur.updates


def test_sizes_come_from_the_config() -> None:
    cfg = ICMConfig(feature_dim=5, encoder_hidden=(7, 9), model_hidden=(11,))
    m = ICM(6, 2, config=cfg)
    linears = [x for x in m.encoder if isinstance(x, torch.nn.Linear)]
    assert [(x.in_features, x.out_features) for x in linears] == [(6, 7), (7, 9), (9, 5)]
    assert m.inverse[0].in_features == 10 and m.forward_model[-1].out_features == 5
