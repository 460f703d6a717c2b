"""Learning curves as PNG files (matplotlib with the Agg canvas).

:func:`plot_curve` draws one run's evaluation success rate (and its training success);
:func:`pyplot` and :func:`style_steps` are what every curve here shares: the plotting module,
with a clear error without matplotlib, and a step axis in thousands. Needs matplotlib (``rl``
extra).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from types import ModuleType
from typing import Any

__all__ = ["plot_curve", "pyplot", "style_steps", "thousands"]


def pyplot() -> ModuleType:
    """Return ``matplotlib.pyplot`` on the Agg backend.

    :raises ImportError: matplotlib is missing (the message says what to install).
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as err:
        raise ImportError("drawing curves needs matplotlib: pip install 'cdi[rl]'") from err
    return plt


def thousands(x: float, _pos: object = None) -> str:
    """Format a step count as ``20k`` (``0`` and steps under 1,000 as they are)."""
    return f"{x / 1000:g}k" if abs(x) >= 1000 else f"{x:g}"


def style_steps(ax: Any, threshold: float | None = None) -> None:
    """Give ``ax`` a success-rate axis and a step axis in thousands (and the ``threshold``)."""
    from matplotlib.ticker import FuncFormatter, MaxNLocator

    ax.set_ylim(-0.05, 1.05)
    if threshold is not None:
        ax.axhline(threshold, color="grey", lw=0.5, ls=":")
    ax.set_xlabel("steps", fontsize=8)
    ax.xaxis.set_major_locator(MaxNLocator(5))
    ax.xaxis.set_major_formatter(FuncFormatter(thousands))
    ax.tick_params(labelsize=7)


def plot_curve(rows: Sequence[Mapping[str, float | str]], path: Path, title: str) -> None:
    """Draw the evaluation success rate (and training success) against env steps as a PNG."""
    plt = pyplot()
    steps = [int(r["step"]) for r in rows]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(steps, [float(r["success_rate"]) for r in rows], marker="o", label="evaluation")
    ax.plot(steps, [float(r["train_success"]) for r in rows], ls="--", label="training (last 100)")
    style_steps(ax)
    ax.set_ylabel("success rate")
    ax.set_title(title[:80], fontsize=8)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
