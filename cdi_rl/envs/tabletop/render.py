"""Pictures of the tabletop world: a top view and a side view, saved with matplotlib.

Needs matplotlib (``pip install 'cdi[rl]'``). Uses matplotlib's object API with the Agg canvas:
no pyplot, no global backend change.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from cdi_rl.envs.pickplace.geometry import Box, Scene
from cdi_rl.envs.pickplace.layout import Layout, WorldConfig

__all__ = ["TabletopView", "render_array", "render_world"]


class TabletopView(Protocol):
    """What a picture shows of a tabletop world (:class:`~cdi_rl.envs.tabletop.env.TabletopEnv`)."""

    @property
    def config(self) -> WorldConfig:
        """The world's constants."""
        ...

    @property
    def layout(self) -> Layout:
        """The episode's layout (bins, door, zones)."""
        ...

    @property
    def scene(self) -> Scene:
        """The solid bodies."""
        ...

    @property
    def novelty_name(self) -> str:
        """The novelty's name."""
        ...

    @property
    def gripper_position(self) -> tuple[float, float, float]:
        """The gripper's position."""
        ...

    @property
    def can_position(self) -> tuple[float, float, float]:
        """The can's position."""
        ...

    @property
    def locked(self) -> bool:
        """Whether the door is locked."""
        ...

    @property
    def light_on(self) -> bool:
        """Whether the light is on."""
        ...

    @property
    def door_angle(self) -> float:
        """The door's opening angle (rad)."""
        ...


_WALL, _CAN, _GRIPPER, _POLE, _DOOR = "#8d6e63", "#d32f2f", "#1565c0", "#424242", "#6d4c41"


def _require_matplotlib() -> Any:
    try:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as e:
        raise ImportError(
            "rendering the world needs matplotlib: pip install 'cdi[rl]' (or matplotlib)"
        ) from e
    return Figure, FigureCanvasAgg


def render_world(
    env: TabletopView,
    path: str | Path,
    trail: Sequence[tuple[float, float, float]] = (),
    title: str | None = None,
) -> Path:
    """Save a top view (x-y) and a side view (x-z) of ``env``'s current state to ``path``.

    :param trail: gripper positions to draw as a path (e.g. the episode so far).
    :param title: a title; the novelty's name when omitted.
    :returns: the path written (its suffix picks the format: ``.png``, ``.svg``, ``.pdf``).
    :raises ImportError: matplotlib is not installed.
    """
    fig, _ = _figure(env, trail, title)
    out = Path(path)
    fig.savefig(out, dpi=110)
    return out


def render_array(env: TabletopView) -> np.ndarray:
    """Return the two views of ``env`` as an RGB image, ``uint8`` of shape ``(H, W, 3)``.

    :raises ImportError: matplotlib is not installed.
    """
    _, canvas = _figure(env, (), None, dpi=60)
    canvas.draw()
    image: np.ndarray = np.asarray(canvas.buffer_rgba())[..., :3].copy()
    return image


def _figure(
    env: TabletopView,
    trail: Sequence[tuple[float, float, float]],
    title: str | None,
    dpi: int = 110,
) -> tuple[Any, Any]:
    figure_cls, canvas_cls = _require_matplotlib()
    fig = figure_cls(figsize=(11, 4.2), dpi=dpi)
    canvas = canvas_cls(fig)
    top, side = fig.subplots(1, 2)
    _draw_view(top, env, 1, trail)
    _draw_view(side, env, 2, trail)
    fig.suptitle(title if title is not None else f"tabletop world: {env.novelty_name}")
    fig.tight_layout()
    return fig, canvas


def _draw_view(
    ax: Any, env: TabletopView, j: int, trail: Sequence[tuple[float, float, float]]
) -> None:
    """Draw the world projected on the x axis and axis ``j`` (1: top view, 2: side view)."""
    from matplotlib.patches import Circle, Rectangle

    cfg, i = env.config, 0
    for box in env.scene.boxes:
        ax.add_patch(_box_patch(Rectangle, box, i, j))
    for c in env.scene.cylinders:
        if j == 1:
            ax.add_patch(Circle((c.x, c.y), c.r, color=_POLE, alpha=0.8))
        else:
            ax.add_patch(Rectangle((c.x - c.r, c.z0), 2 * c.r, c.z1 - c.z0, color=_POLE))
    _draw_zones(ax, env, i, j, Rectangle)
    _draw_door(ax, env, i, j)
    _draw_can(ax, env, i, j, Rectangle, Circle)
    if trail:
        ax.plot([p[i] for p in trail], [p[j] for p in trail], "-", color=_GRIPPER, lw=0.8)
    g = env.gripper_position
    ax.plot([g[i]], [g[j]], marker="v" if j == 2 else "o", color=_GRIPPER, ms=8)
    ax.set_xlim(cfg.x_range[0] - 0.03, cfg.x_range[1] + 0.03)
    ax.set_ylim(*((cfg.y_range[0] - 0.03, cfg.y_range[1] + 0.03) if j == 1 else (0, cfg.z_max)))
    ax.set_aspect("equal")
    ax.set_title("top view (x, y)" if j == 1 else "side view (x, z)", fontsize=9)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)" if j == 1 else "z (m)")


def _box_patch(rect: Any, b: Box, i: int, j: int) -> Any:
    lo = (b.x0, b.y0, b.z0)
    hi = (b.x1, b.y1, b.z1)
    top_view = j == 1
    alpha = 0.35 if top_view and b.z1 > 0.45 else 0.8
    return rect((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], color=_WALL, alpha=alpha, lw=0)


def _draw_zones(ax: Any, env: TabletopView, i: int, j: int, rect: Any) -> None:
    lay = env.layout
    states = (("lock", lay.lock_zone, not env.locked), ("switch", lay.switch_zone, env.light_on))
    for label, zone, done in states:
        if zone is None:
            continue
        c = (zone.x, zone.y, zone.z)
        color = "#2e7d32" if done else "#f9a825"
        ax.add_patch(rect((c[i] - zone.half, c[j] - zone.half), 2 * zone.half, 2 * zone.half,
                          color=color, alpha=0.5))  # fmt: skip
        ax.annotate(label, (c[i], c[j] + zone.half + 0.01), ha="center", fontsize=7)


def _draw_door(ax: Any, env: TabletopView, i: int, j: int) -> None:
    door = env.layout.door
    if door is None:
        return
    tx, ty = door.tip(env.door_angle)
    if j == 1:
        ax.plot([door.hinge_x, tx], [door.hinge_y, ty], "-", color=_DOOR, lw=3)
    else:  # the leaf seen from the side: from the hinge to its tip, full height
        ax.fill_between([door.hinge_x, tx], door.z0, door.z1, color=_DOOR, alpha=0.4)
    state = "locked" if env.locked else "unlocked"
    ax.annotate(f"door ({state})", (door.hinge_x, door.hinge_y if j == 1 else 0.45), fontsize=7)


def _draw_can(ax: Any, env: TabletopView, i: int, j: int, rect: Any, circle: Any) -> None:
    cfg = env.config
    c = env.can_position
    dark = not env.light_on
    style = {"color": _CAN, "alpha": 0.35 if dark else 0.9}
    if j == 1:
        ax.add_patch(circle((c[0], c[1]), cfg.can_radius, **style))
    else:
        h = cfg.can_height
        ax.add_patch(rect((c[0] - cfg.can_radius, c[2] - h / 2), 2 * cfg.can_radius, h, **style))
    if dark:
        ax.annotate("can (unseen: light off)", (c[i], c[j] + 0.05), ha="center", fontsize=7)
