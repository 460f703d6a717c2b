"""The robosuite world: PickPlaceCan (Panda, ``OSC_POSITION``) with the novelties as MJCF.

The only module of ``cdi`` that imports robosuite (and, through it, MuJoCo); the registry imports it
lazily. :class:`RobosuitePickPlaceEnv` is a Gymnasium env with the tabletop world's 40-entry
observation and 4-D action, in the task frame of :mod:`cdi_rl.envs.robosuite.layout`. The
novelties are bodies, geoms, a hinge, an equality constraint and sites added to robosuite's MJCF
model before it is compiled (:mod:`cdi_rl.envs.robosuite.mjcf`); robosuite's code is not changed.
"""

from __future__ import annotations

import contextlib
import logging
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from cdi_plan.exceptions import InputError
from cdi_rl.envs.pickplace.layout import Zone
from cdi_rl.envs.pickplace.novelties import Novelty
from cdi_rl.envs.pickplace.observation import OBS_DIM, field_slice, observation_bounds
from cdi_rl.envs.robosuite.controllers import RobosuiteControllers
from cdi_rl.envs.robosuite.layout import (
    ROBOSUITE_WORLD,
    RobosuiteConfig,
    RobosuiteLayout,
    check_novelties,
    sample_robosuite_layout,
    to_task,
)


class _QuietImport(logging.Filter):
    """Drop robosuite's import-time advice (private macro file, optional robot models)."""

    def filter(self, record: logging.LogRecord) -> bool:
        return record.levelno >= logging.ERROR


_LOGGER = logging.getLogger("robosuite_logs")
_QUIET = _QuietImport()
_LOGGER.addFilter(_QUIET)
try:
    from robosuite import macros
    from robosuite.controllers import load_part_controller_config
    from robosuite.controllers.composite.composite_controller_factory import (
        refactor_composite_controller_config,
    )
    from robosuite.environments.manipulation.pick_place import PickPlace
finally:
    _LOGGER.removeFilter(_QUIET)
_LOGGER.setLevel(logging.WARNING)

from cdi_rl.envs.robosuite import mjcf  # noqa: E402  (imports robosuite too)

__all__ = ["RobosuitePickPlaceEnv", "RobosuiteSnapshot"]

_W = ROBOSUITE_WORLD


@contextlib.contextmanager
def _timestep(value: float) -> Iterator[None]:
    """Set robosuite's ``SIMULATION_TIMESTEP`` macro while the env is built (it is read then)."""
    old = macros.SIMULATION_TIMESTEP
    macros.SIMULATION_TIMESTEP = value
    try:
        yield
    finally:
        macros.SIMULATION_TIMESTEP = old


def env_kwargs(cfg: RobosuiteConfig) -> dict[str, Any]:
    """Return the robosuite ``make`` arguments every world shares.

    No renderer, no rebuild on reset, no done flag (the time limit is gymnasium's).
    """
    return {
        "robots": "Panda",
        "controller_configs": _controller_config(cfg),
        "has_renderer": False,
        "has_offscreen_renderer": False,
        "use_camera_obs": False,
        "hard_reset": False,
        "ignore_done": True,
        "control_freq": cfg.control_freq,
        "horizon": 10**9,
    }


def _controller_config(cfg: RobosuiteConfig) -> dict[str, Any]:
    part = load_part_controller_config(default_controller="OSC_POSITION")
    part["output_max"] = [cfg.osc_output_max] * 3
    part["output_min"] = [-cfg.osc_output_max] * 3
    part["kp"] = cfg.osc_kp
    config: dict[str, Any] = refactor_composite_controller_config(part, "Panda", ["right"])
    return config


class _NoveltyPickPlaceCan(PickPlace):  # type: ignore[misc]
    """robosuite's PickPlaceCan plus the novelties' MJCF, laid out by ``cdi_layout`` at reset."""

    def __init__(self, novelties: tuple[str, ...], **kwargs: Any) -> None:
        self.cdi_novelties = novelties
        self.cdi_layout = RobosuiteLayout(can=_W.pick_center)
        self.cdi_scene: mjcf.Scene | None = None
        super().__init__(single_object_mode=2, object_type="can", **kwargs)

    def _load_model(self) -> None:
        super()._load_model()
        mjcf.add_novelties(self.model, self.cdi_novelties, self.bin2_pos)

    def _setup_references(self) -> None:
        super()._setup_references()
        self.cdi_scene = mjcf.Scene(self.sim, self.robots[0], self.objects[self.object_id])

    def _reset_internal(self) -> None:
        super()._reset_internal()
        if self.cdi_scene is not None:
            self.cdi_scene.apply(self.cdi_layout)


@dataclass(frozen=True, slots=True)
class RobosuiteSnapshot:
    """Everything needed to put the world back into one moment of an episode.

    :ivar layout: the episode's layout.
    :ivar physics: MuJoCo's full physics state (``mj_getState``, ``mjSTATE_FULLPHYSICS``).
    :ivar gripper: the Panda gripper's finger command (robosuite integrates it step by step).
    :ivar locked: whether the door is locked.
    :ivar light_on: whether the light is on.
    :ivar closed: whether the last action closed the gripper.
    """

    layout: RobosuiteLayout
    physics: np.ndarray
    gripper: np.ndarray
    locked: bool
    light_on: bool
    closed: bool


class RobosuitePickPlaceEnv(gym.Env[np.ndarray, np.ndarray]):
    """robosuite's Pick and Place Can with Panda and ``OSC_POSITION``, behind the tabletop API.

    Action ``(dx, dy, dz, grip)`` in ``[-1, 1]^4`` in the task frame: the OSC goal moves
    ``osc_output_max * (dx, dy, dz)`` from the gripper; ``grip > 0`` closes, ``grip <= 0``
    opens. Observation: the tabletop layout (:mod:`cdi_rl.envs.pickplace.observation`) in the
    task frame.
    Reward 1 and ``terminated`` when the can rests in the drop bin; no truncation here (wrap in
    ``TimeLimit``; :func:`cdi_rl.envs.make_world` does).

    :param novelty: ``"base"``, a novelty name, ``"a+b"`` or novelty objects.
    :param config: world options.
    :param render_mode: ``"rgb_array"`` or ``None``; rendering needs an offscreen OpenGL
        (``MUJOCO_GL=egl`` or ``osmesa`` set before the first import of MuJoCo).
    :raises InputError: an unknown novelty, one without a robosuite version, or a bad mode.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 20}  # noqa: RUF012

    def __init__(
        self,
        novelty: str | Novelty | Sequence[str | Novelty] = "base",
        config: RobosuiteConfig | None = None,
        render_mode: str | None = None,
    ) -> None:
        if render_mode not in (None, "rgb_array"):
            raise InputError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self.novelties = check_novelties(novelty)
        self.config = config if config is not None else RobosuiteConfig()
        self.world_config = _W
        self.render_mode = render_mode
        low, high = observation_bounds()
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self._low, self._high = low, high
        self.action_space = gym.spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
        cfg = self.config
        with _timestep(cfg.sim_timestep):
            self.sim_env = _NoveltyPickPlaceCan(
                self.novelties,
                initialization_noise={"magnitude": cfg.joint_noise, "type": "gaussian"},
                bin2_pos=mjcf.bin2_position(self.novelties),
                **env_kwargs(cfg),
            )
        scene = self.sim_env.cdi_scene
        assert scene is not None  # set while robosuite builds the env
        self.scene: mjcf.Scene = scene
        self._layout = self.sim_env.cdi_layout
        self._locked = self._light = False
        self._closed = False
        self._renderer: Any = None

    # --------------------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode: sample the layout from the env's generator, reset robosuite.

        ``options={"snapshot": s}`` starts in snapshot ``s`` instead.

        :raises InputError: any other option.
        """
        super().reset(seed=seed)
        options = dict(options or {})
        snapshot = options.pop("snapshot", None)
        if options:
            raise InputError(f"unknown reset option(s): {', '.join(sorted(options))}")
        layout = sample_robosuite_layout(self.novelties, self.np_random)
        self.sim_env.rng = np.random.default_rng(int(self.np_random.integers(2**63)))
        self.sim_env.cdi_layout = self._layout = layout
        self.sim_env.reset()
        self._locked = layout.door is not None
        self._light = layout.light_on
        self._closed = False
        self.scene.set_light(self._light)
        if snapshot is not None:
            self.restore(snapshot)
        return self._observe(), {"success": False}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply one action for one control period (``1 / control_freq`` s).

        :raises InputError: the action does not have 4 finite entries.
        """
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (4,) or not np.all(np.isfinite(a)):
            raise InputError(f"an action is 4 finite numbers, got {action!r}")
        a = np.clip(a, -1.0, 1.0)
        self._closed = bool(a[3] > 0.0)
        self.sim_env.step(np.array([-a[1], a[0], a[2], 1.0 if self._closed else -1.0]))
        self._triggers()
        success = self.scene.can_in_drop_bin(self._layout)
        return self._observe(), float(success), success, False, {"success": success}

    def render(self) -> np.ndarray | None:
        """Return the front view as a ``uint8`` RGB array (``render_mode="rgb_array"``).

        :raises CdiError: no offscreen OpenGL context could be made (the message says what to
            set).
        """
        if self.render_mode is None:
            return None
        return self.frame("frontview")

    def frame(self, camera: str = "frontview") -> np.ndarray:
        """Return the view of robosuite's ``camera`` as a ``uint8`` RGB array.

        :raises CdiError: no offscreen OpenGL context could be made.
        """
        if self._renderer is None:
            self._renderer = mjcf.make_renderer(self.sim_env.sim, *self.config.render_size)
        return mjcf.render_frame(self._renderer, self.sim_env.sim, camera)

    def save_picture(self, path: str | Path, title: str) -> Path:
        """Save MuJoCo's offscreen front and bird's-eye views of the current state as a PNG.

        :raises CdiError: no offscreen OpenGL context could be made.
        :raises ImportError: matplotlib (the ``rl`` extra) is missing.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        views = [("frontview", "front"), ("birdview", "top")]
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
        for ax, (camera, label) in zip(axes, views, strict=True):
            ax.imshow(self.frame(camera))
            ax.set_title(f"{label} ({camera})")
            ax.axis("off")
        backend = os.environ.get("MUJOCO_GL", "default")
        fig.suptitle(f"{title}\nMuJoCo offscreen render (MUJOCO_GL={backend})")
        out = Path(path)
        fig.savefig(out, dpi=100)
        plt.close(fig)
        return out

    def controllers(self) -> RobosuiteControllers:
        """Return the scripted policies made for this world (for ``base_plan``/``oracle_plan``)."""
        return RobosuiteControllers()

    def close(self) -> None:
        """Free the renderer and robosuite's simulation."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if getattr(self.sim_env, "sim", None) is not None:
            self.sim_env.close()

    # --------------------------------------------------------------------------- snapshots
    def snapshot(self) -> RobosuiteSnapshot:
        """Return the current moment of the episode, for :meth:`restore`."""
        return RobosuiteSnapshot(
            self._layout,
            self.scene.physics_state(),
            np.array(self.scene.gripper.current_action, dtype=np.float64),
            self._locked,
            self._light,
            self._closed,
        )

    def restore(self, snapshot: RobosuiteSnapshot) -> None:
        """Put the world back into ``snapshot`` (taken from an env with the same novelties).

        :raises InputError: ``snapshot`` is not a :class:`RobosuiteSnapshot`.
        """
        if not isinstance(snapshot, RobosuiteSnapshot):
            raise InputError(f"expected a RobosuiteSnapshot, got {type(snapshot).__name__}")
        self.sim_env.cdi_layout = self._layout = snapshot.layout
        self.scene.apply(snapshot.layout)
        self.scene.set_physics_state(snapshot.physics)
        self.scene.gripper.current_action = np.array(snapshot.gripper)
        self._locked, self._light, self._closed = (
            snapshot.locked,
            snapshot.light_on,
            snapshot.closed,
        )
        self.scene.set_locked(self._locked)
        self.scene.set_light(self._light)

    # --------------------------------------------------------------------------- internals
    @property
    def gripper_position(self) -> tuple[float, float, float]:
        """Return the gripper's grasp site in the task frame."""
        g = to_task(self.scene.gripper_world())
        return (float(g[0]), float(g[1]), float(g[2]))

    def _triggers(self) -> None:
        layout = self._layout
        g = self.gripper_position
        if self._locked and layout.lock_zone is not None and layout.lock_zone.contains(*g):
            self._locked = False
            self.scene.set_locked(False)
        if not self._light and layout.switch_zone is not None and layout.switch_zone.contains(*g):
            self._light = True
            self.scene.set_light(True)

    def _observe(self) -> np.ndarray:
        o = np.zeros(OBS_DIM, dtype=np.float64)
        layout = self._layout
        g = np.array(self.gripper_position)
        o[field_slice("gripper_pos")] = g
        o[field_slice("gripper_closed")] = float(self._closed)
        if self._light:
            c = to_task(self.scene.can_world())
            o[field_slice("can_pos")] = c
            o[field_slice("can_rel")] = c - g
        o[field_slice("can_grasped")] = float(self.scene.grasped())
        o[field_slice("light_on")] = float(self._light)
        o[field_slice("pick_bin")] = (*_W.pick_center, 0.0)
        o[field_slice("drop_bin")] = (*_W.drop_center, layout.drop_floor)
        o[field_slice("drop_rim")] = layout.drop_floor + _W.wall_height
        if layout.hole is not None:
            o[field_slice("hole_present")] = 1.0
            o[field_slice("hole")] = layout.hole
        if layout.pole is not None:
            o[field_slice("pole_present")] = 1.0
            o[field_slice("pole")] = layout.pole
        if layout.door is not None:
            o[field_slice("door_present")] = 1.0
            o[field_slice("door_hinge")] = (layout.door.x, layout.door.hinge_y)
            o[field_slice("door_angle")] = min(max(self.scene.door_angle(), 0.0), math.pi / 2)
            o[field_slice("door_locked")] = float(self._locked)
        _zone(o, "lock", layout.lock_zone)
        _zone(o, "switch", layout.switch_zone)
        return np.clip(o, self._low, self._high).astype(np.float32)


def _zone(o: np.ndarray, name: str, zone: Zone | None) -> None:
    if zone is not None:
        o[field_slice(f"{name}_present")] = 1.0
        o[field_slice(f"{name}_zone")] = (zone.x, zone.y, zone.z)
