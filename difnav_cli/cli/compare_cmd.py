"""difnav compare: fusion strategies side by side (comparison issue)."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    """Add this module's command(s) to the root app."""
