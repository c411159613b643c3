"""Ctrl-C held back while it would do harm, and taken as soon as that is over."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType


@contextlib.contextmanager
def sigint_deferred() -> Iterator[None]:
    """Hold a Ctrl-C back for the block and raise it as KeyboardInterrupt at its end.

    For the two places a KeyboardInterrupt does harm: an import (measured on cffdi's: one
    raised while the libraries load breaks them half-loaded or is swallowed, so Ctrl-C is
    lost), and starting a process (the child inherits SIGINT blocked, until it chooses what to
    do with it). Blocking alone is not enough: the libraries' own threads would take the
    signal, and Python runs its handler whichever thread received it; so the handler records
    it instead. Outside the main thread, where no handler can be set, nothing is held back.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held: list[int] = []

    def hold(signum: int, frame: FrameType | None) -> None:
        held.append(signum)

    previous = signal.signal(signal.SIGINT, hold)
    blocks = hasattr(signal, "pthread_sigmask")
    mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}) if blocks else set()
    try:
        yield
    finally:
        if blocks:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)  # runs `hold` for a pending one
        signal.signal(signal.SIGINT, previous)
    if held:
        raise KeyboardInterrupt
