"""``difnav report``: recompute the paper's indexes from any run log (simulated or live)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer
from rich.console import Console

from difnav_cli.cli.common import cli_errors
from difnav_cli.cli.live import summary_table


def register(app: typer.Typer) -> None:
    app.command("report", no_args_is_help=True)(report)


def report(
    log: Path = typer.Argument(..., help="A run log written by `difnav sim --log` or `difnav run --log`."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Save a PNG of the path and covariances."),
    world: Optional[Path] = typer.Option(None, "--world", help="World to draw under the path (default: the log's)."),
) -> None:
    """Recompute and print the indexes of Table 3 (safety, average velocity, smoothness, distance, time)."""
    from difnav_cli.runlog import read_log
    from difnav_cli.sim.indexes import compute_indexes

    console = Console(highlight=False)
    with cli_errors():
        rl = read_log(log)
        samples = []
        for s in rl.steps:
            x, y, th = s["pose"]
            samples.append((s["t"], x, y, th, s.get("sonar"), s.get("clearance")))
        ind = compute_indexes(samples)
        outcome = (rl.summary or {}).get("outcome", "incomplete (no summary record)")
        if rl.truncated:
            outcome += ", last line truncated"
        title = f"{log.name}" + (f" — {rl.header.get('mode', '')} {rl.header.get('world') or rl.header.get('port', '')}"
                                 if rl.header else "")
        console.print(summary_table(ind, outcome, title=title))
        if plot is not None:
            from difnav_cli.plot import plot_log

            w = None
            wpath = world or (Path(rl.header["world"]) if rl.header and rl.header.get("world") else None)
            if wpath is not None and wpath.exists():
                from difnav_cli.sim.world import load_world

                w = load_world(wpath)
            plot_log(plot, rl, w)
            console.print(f"plot: {plot}")
