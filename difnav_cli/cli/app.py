"""The ``difnav`` command: a thin typer layer over library functions.

Each sub-command module exposes ``register(app)``; only this layer turns library errors into
printed messages and exit codes.
"""

from __future__ import annotations

import signal
import sys

import typer

from difnav_cli import __version__

app = typer.Typer(
    name="difnav",
    help="Navigate a Pioneer 2-DX by fusing four controllers' outputs with a decentralised information "
    "filter whose covariances come from a fuzzy rule base (IFAC 2002).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"difnav {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True, help="Print the version and exit."),
) -> None:
    """difnav: control-output fusion for mobile robots."""


def _register_all() -> None:
    from difnav_cli.cli import compare_cmd, emulate_cmd, report_cmd, rules_cmd, run_cmd, sim_cmd, worlds_cmd

    for module in (rules_cmd, worlds_cmd, sim_cmd, report_cmd, run_cmd, emulate_cmd, compare_cmd):
        module.register(app)


_register_all()


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    except KeyboardInterrupt:  # a last resort: commands handle Ctrl-C themselves and keep their logs
        typer.echo("interrupted", err=True)
        sys.exit(130)
    finally:
        # The command has finished (its logs closed, the robot stopped): a Ctrl-C now, typically the
        # second of an impatient pair, would land in interpreter shutdown and kill the process by
        # SIGINT, replacing the command's exit status (130, 0, ...). Ignore it for the last milliseconds.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
