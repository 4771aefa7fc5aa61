"""``python -m difnav_cli`` and the ``difnav`` console script.

Loading the CLI (typer, rich, numpy) takes a few hundred ms; a signal in that window used to print a
KeyboardInterrupt traceback from inside some import (or kill the process on SIGTERM). Until the CLI has
loaded, a signal ends the process quietly with 128 + its number; nothing has started, nothing is lost.
"""

import signal
import sys


def _quiet_exit(signum, frame):  # noqa: ARG001
    sys.exit(128 + signum)


def main() -> None:
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, _quiet_exit)
    from difnav_cli.cli.app import main as cli_main

    cli_main()


if __name__ == "__main__":
    main()
