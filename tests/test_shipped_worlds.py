"""Every shipped world (YAML and ARIA .map) passes `difnav worlds check`: start, goal and every named goal."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from difnav_cli.cli.app import app
from difnav_cli.sim.world import load_world

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "worlds").glob("*.yaml")) + sorted((ROOT / "worlds").glob("*.map"))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_shipped_world_passes_worlds_check(path):
    res = CliRunner().invoke(app, ["worlds", "check", str(path)])
    assert res.exit_code == 0, res.output
    world = load_world(path)
    n_ok = sum(": ok" in ln for ln in res.output.splitlines())
    assert n_ok == 1 + len(world.goals)  # the world line and one line per named goal


def test_the_building_set_is_shipped_with_named_goals():
    names = {p.name for p in SHIPPED}
    building = {"door_room.yaml", "rooms.yaml", "dead_end.yaml", "t_junctions.yaml", "maze.yaml",
                "cluttered_hall.yaml", "floor.map", "warehouse.map"}
    assert building <= names
    for p in SHIPPED:
        if p.name in building:
            assert len(load_world(p).goals) >= 3, p.name
