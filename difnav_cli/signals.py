"""Ctrl-C and SIGTERM while something must finish whole (the robot's stop sequence, a log's last lines).

``StopSignals`` (a whole command): the first signal stops, later ones are ignored. ``deferred_interrupts``
(a critical section, e.g. the stop sequence itself): signals are held and delivered at its end.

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

#: What stops a command: Ctrl-C, SIGTERM (timeout, CI, containers), SIGHUP (the terminal closed).
_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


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


class Terminated(KeyboardInterrupt):
    """SIGTERM (or SIGHUP), raised in the main thread so shutdown paths run exactly as on Ctrl-C."""

    def __init__(self, signum: int = signal.SIGTERM) -> None:
        super().__init__()
        self.signum = signum


class StopSignals:
    """Within the block the first SIGINT raises KeyboardInterrupt and the first SIGTERM ``Terminated``;
    every later one is ignored, so the shutdown they started (the robot's stop sequence, the summary,
    the log's last line) runs to its end. A second Ctrl-C a fraction of a millisecond after the first
    used to raise again while the first was being handled, skipping all of that.

    SIGHUP (the terminal was closed) is handled as SIGTERM: the default action would kill the process
    with the run's end unwritten.

    ``exit_code(default)`` is 128 + the signal's number after a SIGTERM (143) or SIGHUP (129), else
    ``default``. Wrap the whole command, summary and log included.
    """

    def __init__(self) -> None:
        self.terminated = False
        self.signum: int | None = None
        self.stopping = False
        self._old: dict = {}

    def _handler(self, signum, frame):  # noqa: ARG002
        if self.stopping:
            return  # already stopping: the shutdown in progress must not be cut short
        self.stopping = True
        self.signum = signum
        if signum != signal.SIGINT:
            self.terminated = True
            raise Terminated(signum)
        raise KeyboardInterrupt()

    def __enter__(self) -> "StopSignals":
        for s in _SIGNALS:
            self._old[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc: object) -> None:
        for s, handler in self._old.items():
            signal.signal(s, handler)
        self._old = {}

    def finishing(self) -> None:
        """From now on ignore both signals: the command is only writing out what it has."""
        self.stopping = True

    def exit_code(self, code: int) -> int:
        return 128 + int(self.signum) if self.terminated and self.signum else code
