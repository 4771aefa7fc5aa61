"""Live status views shared by ``difnav sim`` and ``difnav run`` (terminal I/O only; no maths here).

On a terminal a rich table refreshed a few times a second: features, each controller's proposal,
covariances and share, the fused and commanded velocities, pose and distance to goal. When stdout is
not a terminal (a pipe, CI, a log file) one plain line per simulated second instead.
"""

from __future__ import annotations

import math
import time
from typing import Any

from rich.console import Console, Group
from rich.live import Live
from rich.table import Table
from rich.text import Text

from difnav_cli.sim.indexes import PAPER_TABLE3, Indexes


def nav_text(nav: Any) -> str:
    """The navigator's line: its state, the sub-goal (m) and the route length left (m)."""
    left = f"{nav.remaining:5.2f} m" if math.isfinite(nav.remaining) else "-"
    return f"nav {nav.state} sub-goal ({nav.target[0]:.2f}, {nav.target[1]:.2f}) route left {left}"


def step_table(rec: Any, t: float, pose: tuple[float, float, float], status: str = "", nav: Any = None) -> Group:
    """Rich renderable of one control cycle: ``rec`` is a StepRecord, t in s, pose (m, m, rad); ``nav``
    the navigator's NavStep, if any."""
    f = rec.features
    head = Text.assemble(
        ("t ", "dim"), f"{t:6.1f} s  ",
        ("pose ", "dim"), f"({pose[0]:6.2f}, {pose[1]:6.2f}) m {math.degrees(pose[2]):7.1f} deg  ",
        ("to goal ", "dim"), f"{rec.distance_to_goal:5.2f} m  ",
        ("d_min ", "dim"), f"{f.d_min:4.2f}  ", ("d_l ", "dim"), f"{f.d_l:4.2f}  ",
        ("d_r ", "dim"), f"{f.d_r:4.2f} m  ", (status, "bold"),
    )
    table = Table(box=None, pad_edge=False, header_style="bold")
    for col in ("controller", "v m/s", "w rad/s", "R", "R_v", "R_w", "share v", "share w"):
        table.add_column(col, justify="left" if col == "controller" else "right")
    lead = max(range(len(rec.names)), key=lambda i: rec.share_w[i]) if rec.names else -1
    for i, name in enumerate(rec.names):
        v, w = rec.proposals[i]
        style = "bold green" if i == lead else None
        table.add_row(name, f"{v:+.3f}", f"{w:+.3f}", f"{rec.R[i]:.3g}", f"{rec.R_v[i]:.3g}", f"{rec.R_w[i]:.3g}",
                      f"{rec.share_v[i]:.2f}", f"{rec.share_w[i]:.2f}", style=style)
    table.add_row("(prior)", "", "", "", "", "", f"{rec.prior_share_v:.2f}", f"{rec.prior_share_w:.2f}", style="dim")
    table.add_row("fused", f"{rec.fused[0]:+.3f}", f"{rec.fused[1]:+.3f}", "", "", "", "", "", style="bold")
    table.add_row("command", f"{rec.command[0]:+.3f}", f"{rec.command[1]:+.3f}", "", "", "", "", "", style="bold cyan")
    if nav is not None:
        return Group(head, Text(nav_text(nav), style="bold magenta"), table)
    return Group(head, table)


def plain_line(rec: Any, t: float, pose: tuple[float, float, float], nav: Any = None) -> str:
    """One line per report for non-terminal output."""
    lead = max(range(len(rec.names)), key=lambda i: rec.share_w[i]) if rec.names else -1
    return ((nav_text(nav) + " " if nav is not None else "") +f"t={t:6.1f}s x={pose[0]:6.2f} y={pose[1]:6.2f} th={math.degrees(pose[2]):7.1f}deg "
            f"goal={rec.distance_to_goal:5.2f}m v={rec.command[0]:+.3f} w={rec.command[1]:+.3f} "
            f"lead={rec.names[lead] if lead >= 0 else '-'} "
            + " ".join(f"R[{n}]={r:.3g}" for n, r in zip(rec.names, rec.R)))


class LiveView:
    """Shows cycles live. ``update`` is cheap when called every cycle: it redraws at most ``fps`` times a
    second (terminal) or prints one plain line per ``plain_every`` seconds of run time (pipe)."""

    def __init__(self, console: Console, enabled: bool = True, fps: float = 4.0, plain_every: float = 1.0):
        self.console = console
        self.enabled = enabled
        self.tty = console.is_terminal
        self.period = 1.0 / fps
        self.plain_every = plain_every
        self._live: Live | None = None
        self._last_draw = 0.0
        self._last_plain = -math.inf

    def __enter__(self) -> "LiveView":
        if self.enabled and self.tty:
            self._live = Live(console=self.console, auto_refresh=False, transient=False)
            self._live.__enter__()
        return self

    def update(self, rec: Any, t: float, pose: tuple[float, float, float], status: str = "",
               force: bool = False, nav: Any = None) -> None:
        if not self.enabled:
            return
        if self._live is not None:
            now = time.monotonic()
            if force or now - self._last_draw >= self.period:
                self._live.update(step_table(rec, t, pose, status, nav), refresh=True)
                self._last_draw = now
        elif force or t - self._last_plain >= self.plain_every - 1e-9:
            # markup=False: "R[corridor]=..." is text, not a rich style tag (which would be swallowed)
            self.console.print(plain_line(rec, t, pose, nav), highlight=False, soft_wrap=True, markup=False)
            self._last_plain = t

    def __exit__(self, *exc: object) -> None:
        if self._live is not None:
            self._live.__exit__(None, None, None)
            self._live = None


def summary_table(ind: Indexes, outcome: str, title: str = "Performance indexes (paper's Table 3)") -> Table:
    """This run's indexes beside the paper's obtained and ideal values."""
    # The paper measured one world, its office (worlds/office.yaml): its columns are that run's figures
    # whatever the world of this one; the caption says so (a wider header would wrap the title).
    table = Table(title=f"{title} — outcome: {outcome}", header_style="bold",
                  caption="paper, ideal: the paper's office experiment (Table 3)")
    for col in ("index", "this run", "paper", "ideal"):
        table.add_column(col, justify="left" if col == "index" else "right")
    rows = [
        ("Safety (least sonar)", ind.safety_mm, "mm", "safety_mm"),
        ("Average velocity", ind.average_velocity_mm_s, "mm/s", "average_velocity_mm_s"),
        ("Smoothness", ind.smoothness_deg, "deg", "smoothness_deg"),
        ("Travelled distance", ind.distance_m, "m", "distance_m"),
        ("Elapsed time", ind.time_s, "s", "time_s"),
    ]
    for label, value, unit, key in rows:
        paper, ideal = PAPER_TABLE3[key]
        fmt = "{:.2f}" if unit in ("m", "deg", "s") else "{:.0f}"
        mine = f"{fmt.format(value)} {unit}" if math.isfinite(value) else "-"  # e.g. no sonar reading yet
        table.add_row(label, mine, f"{fmt.format(paper)} {unit}", f"{fmt.format(ideal)} {unit}")
    if ind.clearance_mm is not None:
        table.add_row("True clearance (body)", f"{ind.clearance_mm:.0f} mm", "-", "-")
    return table
