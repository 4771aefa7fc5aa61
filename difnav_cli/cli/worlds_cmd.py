"""``difnav worlds``: check, show and schema of simulation worlds (worlds/*.yaml).

Thin typer commands over library functions (sim.world.load_world / check_world, world_schema).
Exit codes: 0 clean, 1 invalid world (errors), 2 usage or I/O error.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import List

import typer

from difnav_cli.config.diagnostics import ConfigError, Diagnostic
from difnav_cli.errors import DifnavError

ROBOT_RADIUS = 0.25  # m, SPEC §2 (RobotParams.radius default)


def check(files: List[Path], radius: float = ROBOT_RADIUS) -> int:
    """Validate ``files``; print diagnostics and each world's shortest path; return 0 / 1 / 2."""
    from difnav_cli.sim.world import check_world, load_world

    io_error = False
    n_err = 0
    for path in files:
        try:
            world = load_world(path)
        except DifnavError as exc:
            io_error = True
            msg = str(exc).removeprefix(f"{path}: ")
            typer.echo(Diagnostic(str(path), 0, 0, "error", "E000", msg).format())
            continue
        except ConfigError as exc:
            for d in exc.diagnostics:
                typer.echo(d.format())
            n_err += len(exc.errors)
            continue
        diags, length = check_world(world, radius)
        for d in world.warnings:
            typer.echo(d.format())
        for d in diags:
            typer.echo(d.format())
        n_err += sum(d.severity == "error" for d in diags)
        if not diags:
            h, w = world.grid.shape
            typer.echo(f"{path}: ok: '{world.name}', {w} x {h} cells of {world.grid.resolution:g} m; "
                       f"shortest path {length:.2f} m for a {radius:g} m radius")
    if n_err:
        typer.echo(f"{n_err} error{'s' * (n_err != 1)} in {len(files)} file{'s' * (len(files) != 1)}", err=True)
    if io_error:
        return 2
    return 1 if n_err else 0


def world_schema() -> dict:
    """JSON Schema (draft-07) of the world format; parameter blocks come from their param fields."""
    from difnav_cli.config.schema import params_schema
    from difnav_cli.sim.kinematics import OdometryNoise
    from difnav_cli.sim.sonar_model import SonarNoise

    num = {"type": "number"}

    def arr(n: int, what: str) -> dict:
        return {"type": "array", "items": num, "minItems": n, "maxItems": n, "description": what}

    point = {"x": {"type": "number", "description": "m"}, "y": {"type": "number", "description": "m"}}
    shape = {
        "rect": {"required": ["rect"], "properties": {"rect": arr(4, "axis-aligned rectangle [x0, y0, x1, y1] (m)")}},
        "segment": {"required": ["segment"],
                    "properties": {"segment": arr(4, "wall from [x0, y0] to [x1, y1] (m)"),
                                   "thickness": {"type": "number", "exclusiveMinimum": 0, "default": 0.1,
                                                 "description": "wall thickness (m)"}}},
        "circle": {"required": ["circle"], "properties": {"circle": arr(3, "disc [x, y, r] (m)")}},
    }
    obstacle = {"type": "object", "oneOf": [
        {**v, "additionalProperties": False, "properties": {**v["properties"]}} for v in shape.values()]}
    return {
        "$schema": "http://json-schema.org/draft-07/schema#",
        "$id": "https://difnav.invalid/world.schema.json",
        "title": "difnav simulation world",
        "type": "object",
        "additionalProperties": False,
        "required": ["start", "goal"],
        "properties": {
            "name": {"type": "string", "description": "shown in views and logs (default: file name)"},
            "description": {"type": "string"},
            "resolution": {"type": "number", "minimum": 0.005, "maximum": 1.0, "default": 0.05,
                           "description": "grid cell size (m)"},
            "time_limit": {"type": "number", "exclusiveMinimum": 0, "default": 300.0,
                           "description": "run ends as a timeout after this (s)"},
            "bounds": arr(4, "grid extent [x0, y0, x1, y1] (m); default: everything + 0.5 m"),
            "start": {"type": "object", "additionalProperties": False, "required": ["x", "y", "heading_deg"],
                      "properties": {**point, "heading_deg": {"type": "number",
                                                              "description": "deg, CCW from +x"}}},
            "goal": {"type": "object", "additionalProperties": False, "required": ["x", "y"],
                     "properties": point},
            "obstacles": {"type": "array", "items": obstacle},
            "map": {"type": "object", "additionalProperties": False, "required": ["origin", "cell", "rows"],
                    "properties": {
                        "origin": arr(2, "lower-left corner of the last row (m)"),
                        "cell": {"type": "number", "exclusiveMinimum": 0, "description": "m per character"},
                        "rows": {"type": "string", "description": "'#' obstacle, '.' or ' ' free"}}},
            "sonar": params_schema(SonarNoise),
            "odometry": params_schema(OdometryNoise),
        },
    }


def register(app: typer.Typer) -> None:
    """Add ``difnav worlds check|schema`` to the root app."""
    worlds = typer.Typer(help="Check simulation worlds (worlds/*.yaml) and print their JSON Schema.",
                         no_args_is_help=True)

    @worlds.command("check")
    def _check(
        files: List[Path] = typer.Argument(..., metavar="FILE", help="World files to check.", show_default=False),
        radius: float = typer.Option(ROBOT_RADIUS, "--radius", min=0.0, help="Robot radius (m) for clearance and paths."),
    ) -> None:
        """Validate worlds: schema (file:line:col), start/goal clearance, a collision-free path; print its length."""
        raise typer.Exit(check(files, radius))

    @worlds.command("schema")
    def _schema() -> None:
        """Print the JSON Schema of the world format (worlds/world.schema.json)."""
        typer.echo(json.dumps(world_schema(), indent=2))

    app.add_typer(worlds, name="worlds")
