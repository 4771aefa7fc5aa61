"""World files: every shipped world loads, checks clean and runs; the format's errors carry positions."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from difnav_cli.config.diagnostics import ConfigError
from difnav_cli.sim.world import check_world, load_world, load_world_text

ROOT = Path(__file__).resolve().parents[1]
WORLDS = sorted((ROOT / "worlds").glob("*.yaml"))


def test_at_least_the_issue_worlds_ship():
    names = {p.stem for p in WORLDS}
    assert {"office", "corridor", "l_corridor", "open_room", "u_trap", "short"} <= names


@pytest.mark.parametrize("path", WORLDS, ids=lambda p: p.stem)
def test_shipped_world_loads_and_checks_clean(path):
    w = load_world(path)
    diags, length = check_world(w, 0.25)
    assert diags == []
    # no path can be shorter than the straight line from start to goal
    assert length >= math.dist((w.start.x, w.start.y), w.goal) - 0.05


@pytest.mark.parametrize("path", WORLDS, ids=lambda p: p.stem)
def test_shipped_world_runs(path):
    from difnav_cli.config.rulebase import load_rulebase
    from difnav_cli.sim.runner import run_episode

    w = load_world(path)
    rb = load_rulebase(ROOT / "rules" / "paper.yaml")
    res = run_episode(w, rb, seed=1, max_time=4.0)
    assert res.outcome in ("timeout", "goal")  # four seconds in, nothing has hit a wall


def test_short_world_reaches_its_goal():
    from difnav_cli.config.rulebase import load_rulebase
    from difnav_cli.sim.runner import run_episode

    res = run_episode(load_world(ROOT / "worlds" / "short.yaml"), load_rulebase(ROOT / "rules" / "paper.yaml"))
    assert res.outcome == "goal"


def test_office_is_the_spec_layout():
    w = load_world(ROOT / "worlds" / "office.yaml")
    assert (w.start.x, w.start.y, w.start.theta) == (0.0, 0.0, 0.0)
    assert w.goal == (12.0, 5.0)
    rects = {o.values for o in w.obstacles if o.kind == "rect"}
    spec = {(-1.1, -1.1, -1.0, 1.1), (-1.1, 1.0, 11.0, 1.1), (-1.1, -1.1, 4.0, -1.0), (7.0, -1.1, 13.1, -1.0),
            (13.0, -1.1, 13.1, 3.0), (3.9, -5.1, 4.0, -1.0), (7.0, -5.1, 7.1, -1.0), (3.9, -5.1, 7.1, -5.0),
            (8.0, -1.0, 8.6, -0.2), (10.9, 1.0, 11.0, 3.0), (8.9, 2.9, 11.0, 3.0), (13.0, 2.9, 15.1, 3.0),
            (8.9, 2.9, 9.0, 8.1), (15.0, 2.9, 15.1, 8.1), (8.9, 8.0, 15.1, 8.1)}
    assert spec <= rects
    g = w.grid
    # corridor 1 is 2 m wide: clearance 1 m on its centre line away from the ends and the box
    assert g.clearance(2.0, 0.0) == pytest.approx(1.0, abs=0.03)
    assert g.occupied(8.3, -0.6) and not g.occupied(8.3, 0.4)  # the box, and the 1.2 m gap above it


def test_ascii_map_cells():
    w = load_world_text("""
start: {x: 1.0, y: 0.5, heading_deg: 90}
goal: {x: 1.0, y: 1.5}
map:
  origin: [0.0, 0.0]
  cell: 0.5
  rows: |
    ####
    #..#
    #..#
    ####
""", "m.yaml")
    g = w.grid
    assert w.start.theta == pytest.approx(math.pi / 2)
    assert g.occupied(0.25, 0.25) and g.occupied(1.75, 1.9) and not g.occupied(1.0, 1.0)
    assert g.clearance(0.8, 1.0) == pytest.approx(0.3, abs=1e-6)  # 0.3 m from the west wall's face


def test_broken_world_reports_every_error_with_positions():
    text = """name: bad
start: {x: 0, y: 0, heading: 0}
goal: {x: 12}
obstacles:
  - rect: [1, 1, 0, 2]
  - circle: [1, 2]
sonar: {dropout: 2, rayz: 3}
map:
  origin: [0, 0]
  cell: 0.5
  rows: |
    #x#
"""
    with pytest.raises(ConfigError) as exc:
        load_world_text(text, "bad.yaml")
    got = {(d.line, d.column, d.code) for d in exc.value.diagnostics}
    assert (2, 21, "E003") in got  # heading -> did you mean heading_deg
    assert (2, 8, "E005") in got  # heading_deg missing
    assert (3, 7, "E005") in got  # goal.y missing
    assert (5, 11, "E201") in got  # x0 > x1
    assert (6, 13, "E004") in got  # circle needs 3 numbers
    assert (7, 18, "E006") in got  # dropout > 1
    assert (7, 21, "E003") in got  # unknown sonar key
    assert (12, 6, "E201") in got  # bad map character
    assert "did you mean 'heading_deg'?" in str(exc.value)


def test_check_world_start_too_close_and_no_path():
    close = load_world_text("""start: {x: 0.1, y: 0, heading_deg: 0}
goal: {x: 3, y: 0}
obstacles:
  - rect: [-0.1, -1, 0.0, 1]
""", "c.yaml")
    diags, _ = check_world(close)
    assert [(d.line, d.code) for d in diags] == [(1, "E202")]
    assert "closer than the robot radius" in diags[0].message
    walled = load_world_text("""start: {x: 0, y: 0, heading_deg: 0}
goal: {x: 3, y: 0}
obstacles:
  - rect: [1.5, -5, 1.6, 5]
bounds: [-1, -4, 4, 4]
""", "w.yaml")
    diags, length = check_world(walled)
    assert length is None and [(d.line, d.code) for d in diags] == [(2, "E203")]


def test_schema_file_is_in_sync():
    from difnav_cli.cli.worlds_cmd import world_schema

    shipped = json.loads((ROOT / "worlds" / "world.schema.json").read_text())
    assert shipped == json.loads(json.dumps(world_schema()))


def test_shipped_worlds_satisfy_the_schema_keys():
    # every top-level key of every shipped world is a schema property (the schema stays complete)
    import yaml

    from difnav_cli.cli.worlds_cmd import world_schema

    props = set(world_schema()["properties"])
    for p in WORLDS:
        assert set(yaml.safe_load(p.read_text())) <= props, p
