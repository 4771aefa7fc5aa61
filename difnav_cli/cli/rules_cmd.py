"""``difnav rules``: check, show, eval and schema of rule bases (rule-base issue)."""

from __future__ import annotations

import typer


def register(app: typer.Typer) -> None:
    rules = typer.Typer(help="Lint, display and evaluate fuzzy rule bases (rules/*.yaml).", no_args_is_help=True)
    app.add_typer(rules, name="rules")
