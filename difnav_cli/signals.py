"""Holding Ctrl-C and SIGTERM back while something must finish whole (the robot's stop sequence, a log's
last lines), then delivering them.

A second Ctrl-C is a common reflex: pressed while `difnav run` writes STOP, VEL 0, RVEL 0, ENABLE 0,
CLOSE, it raised KeyboardInterrupt between two packets and cut the sequence short, leaving the robot
to its 2 s watchdog. Within ``deferred_interrupts()`` the signals are only recorded; at the end the
first one goes to the handler that was in place (KeyboardInterrupt for SIGINT, difnav's SIGTERM
handler, ...), so nothing is lost, only delayed by the few milliseconds the block takes.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from typing import Iterator

_SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def deferred_interrupts() -> Iterator[None]:
    """Defer SIGINT and SIGTERM until the block ends (main thread only; elsewhere a no-op, since only
    the main thread can install handlers and only it receives Python-level signals)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    pending: list[int] = []

    def hold(signum, frame):  # noqa: ARG001
        pending.append(signum)

    old = {s: signal.signal(s, hold) for s in _SIGNALS}
    try:
        yield
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)
        if pending:
            _deliver(pending[0], old[pending[0]])


def _deliver(signum: int, handler) -> None:
    if callable(handler):
        handler(signum, None)  # signal.default_int_handler raises KeyboardInterrupt; ours raise too
    elif handler == signal.SIG_DFL:
        if signum == signal.SIGINT:
            raise KeyboardInterrupt
        os.kill(os.getpid(), signum)  # the default action (SIGTERM: end the process), now
    # SIG_IGN: nothing to deliver
