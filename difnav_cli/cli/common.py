"""What every command shares: turning library errors into printed lines and exit codes, default paths."""

from __future__ import annotations

import contextlib
import math
import signal
import sys
from pathlib import Path
from typing import Iterator

import typer
from rich.console import Console

from difnav_cli.config.diagnostics import ConfigError
from difnav_cli.errors import DifnavError
from difnav_cli.registry import UnknownName

err_console = Console(stderr=True, highlight=False, soft_wrap=True)

#: Exit codes shared by every command.
EXIT_OK, EXIT_INVALID, EXIT_USAGE = 0, 1, 2


@contextlib.contextmanager
def cli_errors() -> Iterator[None]:
    """Print ConfigError diagnostics (one per line) or a DifnavError line on stderr and exit non-zero."""
    try:
        yield
    except ConfigError as exc:
        for d in exc.diagnostics:
            err_console.print(d.format(), markup=False)
        raise typer.Exit(EXIT_INVALID if exc.errors else EXIT_OK)
    except DifnavError as exc:
        err_console.print(f"difnav: error: {exc}", markup=False)
        raise typer.Exit(exc.exit_code)
    except UnknownName as exc:  # e.g. --fusion diff: a usage error with a suggestion
        err_console.print(f"difnav: error: {exc}", markup=False)
        raise typer.Exit(EXIT_USAGE)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so shutdown paths run exactly as on Ctrl-C."""


class StopSignals:
    """Within the block the first SIGINT raises KeyboardInterrupt and the first SIGTERM ``Terminated``;
    every later one is ignored, so the shutdown they started (the robot's stop sequence, the summary,
    the log's last line) runs to its end. A second Ctrl-C a fraction of a millisecond after the first
    used to raise again while the first was being handled, skipping all of that.

    ``exit_code(default)`` is 143 (128 + 15) after a SIGTERM, else ``default``. Wrap the whole command,
    summary and log included.
    """

    def __init__(self) -> None:
        self.terminated = False
        self.stopping = False
        self._old: dict = {}

    def _handler(self, signum, frame):  # noqa: ARG002
        if self.stopping:
            return  # already stopping: the shutdown in progress must not be cut short
        self.stopping = True
        if signum == signal.SIGTERM:
            self.terminated = True
            raise Terminated()
        raise KeyboardInterrupt()

    def __enter__(self) -> "StopSignals":
        for s in (signal.SIGINT, signal.SIGTERM):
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
        return 143 if self.terminated else code


def default_rules_path() -> Path:
    """rules/paper.yaml in the working directory, else the one beside the package (a source checkout)."""
    here = Path("rules/paper.yaml")
    if here.exists():
        return here
    beside = Path(__file__).resolve().parents[2] / "rules" / "paper.yaml"
    return beside if beside.exists() else here


def stdout_is_terminal() -> bool:
    return sys.stdout.isatty()


def finite(value: float | None) -> float | None:
    """typer callback: refuse inf (and nan) where typer's min/max let them through (``--max-time inf``
    would never end a run that misses its goal; ``--range-sigma inf`` makes every reading garbage)."""
    if value is not None and not math.isfinite(value):
        raise typer.BadParameter(f"expected a finite number, but got {value}")
    return value


def refuse_to_overwrite(output: Path | None, option: str, *inputs: Path | None) -> None:
    """A usage error if ``output`` (written by the command) is one of its ``inputs`` (read by it)."""
    if output is None:
        return
    try:
        out = output.resolve()
    except OSError:
        return
    for path in inputs:
        if path is not None and path.exists() and out == path.resolve():
            raise DifnavError(f"{option} {output} is an input file of this command: refusing to overwrite it",
                              exit_code=EXIT_USAGE)
