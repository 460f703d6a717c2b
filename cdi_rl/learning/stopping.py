"""Stop a learning run on Ctrl-C or ``SIGTERM`` at a consistent step, after a checkpoint.

:func:`stop_on_signals` makes the first SIGINT or SIGTERM a request that :class:`StopCallback`
(an SB3 callback) serves: at the next rollout start (after the step's gradient updates, where
:class:`~cdi_rl.learning.callbacks.CheckpointCallback` takes its checkpoints) it writes a
checkpoint, and the step after it ends learning. A second signal acts at once, as its earlier
handler would.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator
from types import FrameType
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from cdi_rl.learning.callbacks import CheckpointCallback

__all__ = ["StopCallback", "stop_on_signals"]


class StopCallback(BaseCallback):
    """Stop learning once :attr:`signal` is set, after a checkpoint of a consistent state.

    The checkpoint is taken at the next rollout start (after the step's gradient updates, as
    :class:`CheckpointCallback` takes its own), and the step after it ends learning.

    :param save: writes a checkpoint of the model it is given.
    :param checkpoints: the run's periodic checkpoints (none is written twice at one step).
    :ivar signal: the signal that asked to stop, or ``None``.
    :ivar saved_at: the step of the checkpoint written on the request, or ``None``.
    """

    def __init__(self, save: Callable[[Any], None], checkpoints: CheckpointCallback) -> None:
        super().__init__()
        self.save, self.checkpoints = save, checkpoints
        self.signal: int | None = None
        self.saved_at: int | None = None

    def _on_rollout_start(self) -> None:
        if self.signal is None or self.saved_at is not None:
            return
        if self.checkpoints.last != self.num_timesteps:
            self.save(self.model)
        self.saved_at = self.num_timesteps

    def _on_step(self) -> bool:
        return self.saved_at is None


_SIGNALS = (signal.SIGINT, signal.SIGTERM)
Deliver = Callable[[Callable[[], BaseException] | None], None]
"""``deliver(error)``: act on the signal received (see :func:`stop_on_signals`)."""


@contextlib.contextmanager
def stop_on_signals(stop: StopCallback) -> Iterator[Deliver]:
    """Make SIGINT and SIGTERM ask ``stop`` to stop; a second signal acts as before at once.

    Yields ``deliver(error)``, which acts on the signal received, as its earlier handler
    would (for SIGINT under Python's default: raise ``error()``); at the end of the block a
    signal received and not delivered yet is delivered. Outside the main thread, signals are
    left alone.
    """
    previous: dict[int, Any] = {}

    def handler(signum: int, frame: FrameType | None) -> None:
        if stop.signal is not None:
            _act(signum, previous[signum], frame)
        stop.signal = signum

    def deliver(error: Callable[[], BaseException] | None = None) -> None:
        signum, stop.signal = stop.signal, None
        _restore(previous)
        if signum is None:
            return
        if error is not None and previous[signum] is signal.default_int_handler:
            raise error()
        _act(signum, previous[signum], None)

    if threading.current_thread() is threading.main_thread():
        for signum in _SIGNALS:
            current = signal.getsignal(signum)
            if current not in (signal.SIG_IGN, None):
                previous[signum] = signal.signal(signum, handler)
    try:
        yield deliver
    finally:
        _restore(previous)
    deliver()


def _restore(previous: dict[int, Any]) -> None:
    for signum, old in previous.items():
        signal.signal(signum, old)


def _act(signum: int, old: Any, frame: FrameType | None) -> None:
    """Do what the handler ``old`` of ``signum`` does (the default: end the process)."""
    if callable(old):
        old(signum, frame)
        return
    signal.signal(signum, signal.SIG_DFL)
    signal.raise_signal(signum)
