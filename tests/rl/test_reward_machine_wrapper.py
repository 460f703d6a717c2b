from fractions import Fraction
from typing import ClassVar

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
from gymnasium import spaces  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

from cdi_plan.model import Atom, FluentMap, State  # noqa: E402
from cdi_rl.rm.labelling import UnknownAtomWarning  # noqa: E402
from cdi_rl.rm.machine import RewardConfig, RewardMachine  # noqa: E402
from cdi_rl.rm.shaping import machine_shaping  # noqa: E402
from cdi_rl.rm.wrapper import RewardMachineWrapper, machine_step  # noqa: E402


class Corridor(gym.Env):
    """A point on [0, 10]; zones a = [2, 4), b = [5, 7), c = [8, 10]; 'floor' while x >= 0.5."""

    metadata: ClassVar[dict] = {"render_modes": []}

    def __init__(self, dict_obs: bool = False):
        self.dict_obs = dict_obs
        box = spaces.Box(0.0, 10.0, shape=(1,), dtype=np.float32)
        self.observation_space = spaces.Dict({"x": box}) if dict_obs else box
        self.action_space = spaces.Box(-3.0, 3.0, shape=(1,), dtype=np.float32)
        self.x = 1.0

    def _obs(self):
        x = np.array([self.x], dtype=np.float32)
        return {"x": x} if self.dict_obs else x

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.x = 1.0
        return self._obs(), {}

    def step(self, action):
        self.x = float(np.clip(self.x + float(np.asarray(action).reshape(-1)[0]), 0.0, 10.0))
        return self._obs(), -1.0, False, False, {"x": self.x}


class ZoneDetector:
    vocabulary = (
        Atom("in", ("a",)),
        Atom("in", ("b",)),
        Atom("in", ("c",)),
        Atom("floor"),
        Atom("pos"),
    )

    def __call__(self, observation, info):
        x = float(np.asarray(observation["x"] if isinstance(observation, dict) else observation)[0])
        facts = {
            Atom("in", (z,))
            for z, lo, hi in (("a", 2, 4), ("b", 5, 7), ("c", 8, 11))
            if lo <= x < hi
        }
        if x >= 0.5:
            facts.add(Atom("floor"))
        return State(frozenset(facts), FluentMap({Atom("pos"): Fraction(round(x))}))


def zone(*names):
    facts = {Atom("in", (n,)) for n in names} | {Atom("floor")}
    return State(frozenset(facts))


PLAN = [zone(), zone("a"), zone("b"), zone("c")]


def machine(**config):
    return RewardMachine.from_plan(PLAN, config=RewardConfig(**config))


def test_passes_gymnasium_check_env():
    for dict_obs in (False, True):
        env = RewardMachineWrapper(Corridor(dict_obs), machine(), ZoneDetector())
        check_env(env, skip_render_check=True)


def test_passes_sb3_check_env():
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    sb3.check_env(RewardMachineWrapper(Corridor(), machine(), ZoneDetector()), warn=True)


def test_episode_along_the_plan():
    rm = machine(checkpoint=1.0, goal=5.0, step=-0.01)
    env = RewardMachineWrapper(Corridor(), rm, ZoneDetector(), env_reward_scale=0.5)
    obs, info = env.reset(seed=0)
    assert obs.shape == (1 + rm.n_states,) and obs[1 + rm.initial] == 1.0
    rewards, ends = [], []
    for action in (2.0, 3.0, 3.0):  # x = 3 (a), 6 (b), 9 (c)
        obs, reward, terminated, _, info = env.step(np.array([action], np.float32))
        rewards.append(reward)
        ends.append(terminated)
    assert rewards == pytest.approx([1.0 - 0.5, 1.0 - 0.5, 6.0 - 0.5])
    assert ends == [False, False, True]
    step = machine_step(info)
    assert step.accepting and step.after in rm.accepting and step.before == 2
    assert set(step.label) == {"(in c)", "floor"}
    assert step.label_bits.dtype == bool and step.env_reward == -1.0
    assert step.reward == pytest.approx(rewards[-1])
    assert obs[1 + step.after] == 1.0 and obs[1:].sum() == 1.0


def test_dead_state_ends_the_episode_and_shaping_is_added():
    rm = machine(violation=-3.0)
    shaping = machine_shaping(rm, gamma=0.9, sign=-1, potential="distance")
    env = RewardMachineWrapper(Corridor(), rm, ZoneDetector(), shaping=shaping)
    env.reset()
    _, reward, terminated, _, info = env.step(np.array([2.0], np.float32))  # reach a
    assert reward == pytest.approx(1.0 + shaping.reward(0, 1))
    _, reward, terminated, _, info = env.step(np.array([-3.0], np.float32))  # x = 0: off floor
    after = machine_step(info).after
    assert after in rm.dead and terminated
    assert reward == pytest.approx(-3.0 + shaping.reward(1, after))
    keep = RewardMachineWrapper(Corridor(), rm, ZoneDetector(), terminate_on_dead=False)
    keep.reset()
    keep.step(np.array([-3.0], np.float32))
    assert keep.step(np.array([0.0], np.float32))[2] is False


def test_empty_plan_ends_at_the_first_step():
    rm = RewardMachine.from_plan([zone()])
    env = RewardMachineWrapper(Corridor(), rm, ZoneDetector())
    env.reset()
    _, reward, terminated, _, _ = env.step(np.array([0.0], np.float32))
    assert terminated and reward == 0.0


def test_misuse_is_refused():
    rm = machine()
    with pytest.raises(ValueError, match="another machine"):
        other = machine_shaping(RewardMachine.from_formula("F a"), gamma=0.9, sign=-1)
        RewardMachineWrapper(Corridor(), rm, ZoneDetector(), shaping=other)

    class Discrete(Corridor):
        def __init__(self):
            super().__init__()
            self.observation_space = spaces.Discrete(3)

    with pytest.raises(TypeError, match="Box and Dict"):
        RewardMachineWrapper(Discrete(), rm, ZoneDetector())


def test_detector_vocabulary_is_checked():
    class Partial(ZoneDetector):
        vocabulary = (Atom("in", ("a",)), Atom("floor"))

    with pytest.warns(UnknownAtomWarning, match=r"\(in b\)"):
        RewardMachineWrapper(Corridor(), machine(), Partial())


def test_sb3s_copy_of_info_shares_the_immutable_step_and_state():
    """SB3's DummyVecEnv deep-copies ``info`` every step: the machine must not be copied."""
    import copy

    from stable_baselines3.common.vec_env import DummyVecEnv

    rm = machine()
    vec = DummyVecEnv([lambda: RewardMachineWrapper(Corridor(), rm, ZoneDetector())])
    vec.reset()
    _, _, _, infos = vec.step(np.array([[2.0]], np.float32))
    step = machine_step(infos[0])
    assert step.machine is rm and copy.deepcopy(step) is step
    state = State(frozenset({Atom("in", ("a",))}), FluentMap({Atom("x", ()): Fraction(1, 2)}))
    assert copy.deepcopy(state) is state and copy.copy(state) is state
