"""ARIA maps as worlds: rasterisation without gaps, forbidden items, bounds and left_map, named goals."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from difnav_cli.config.diagnostics import ConfigError
from difnav_cli.errors import DifnavError
from difnav_cli.geometry import Pose
from difnav_cli.maps.aria import parse_aria_map
from difnav_cli.maps.raster import mark_segments
from difnav_cli.maps.world import map_world
from difnav_cli.sim.grid import OccupancyGrid
from difnav_cli.sim.raycast import cast_ray_exact
from difnav_cli.sim.world import load_world, load_world_text, navigable

DATA = Path(__file__).resolve().parent / "data" / "maps"


def _line_grid(x1, y1, x2, y2, res=0.05, size=4.0):
    occ = np.zeros((int(size / res), int(size / res)), dtype=bool)
    mark_segments(occ, (0.0, 0.0), res, [(x1, y1, x2, y2)])
    return OccupancyGrid(res, (0.0, 0.0), occ)


def _cross(p, u, a, b):
    """Distance along the ray p + t u to the segment a-b (inf if it misses): plain 2-D algebra."""
    d = (b[0] - a[0], b[1] - a[1])
    den = u[0] * (-d[1]) - u[1] * (-d[0])
    if abs(den) < 1e-12:
        return math.inf
    rx, ry = a[0] - p[0], a[1] - p[1]
    t = (rx * (-d[1]) - ry * (-d[0])) / den
    s = (u[0] * ry - u[1] * rx) / den
    return t if t >= 0 and 0.0 <= s <= 1.0 else math.inf


@pytest.mark.parametrize("angle_deg", [37.0, 45.0, 3.0, 90.0, 121.0])
def test_a_line_has_no_gap_any_ray_could_pass(angle_deg):
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    a = (2.013 - 1.5 * c, 1.987 - 1.5 * s)  # a 3 m line about (2.013, 1.987), off the cell lattice
    b = (2.013 + 1.5 * c, 1.987 + 1.5 * s)
    grid = _line_grid(*a, *b)
    rng = np.random.default_rng(1)
    n_cross = 0
    for _ in range(3000):
        p = (rng.uniform(0.05, 3.95), rng.uniform(0.05, 3.95))
        ang = rng.uniform(0, 2 * math.pi)
        u = (math.cos(ang), math.sin(ang))
        t = _cross(p, u, a, b)
        if not math.isfinite(t) or grid.occupied(*p):
            continue
        n_cross += 1
        # The crossing point lies in an occupied cell, so the ray meets one no later than there.
        assert cast_ray_exact(grid, p[0], p[1], ang) <= t + 1e-9
    assert n_cross > 500
    # ... and the wall is thin: every occupied cell touches the segment (centre within half a diagonal).
    iy, ix = np.nonzero(grid.occ)
    cx, cy = (ix + 0.5) * grid.resolution, (iy + 0.5) * grid.resolution
    d = np.array([b[0] - a[0], b[1] - a[1]])
    t = np.clip(((cx - a[0]) * d[0] + (cy - a[1]) * d[1]) / (d @ d), 0, 1)
    dist = np.hypot(cx - (a[0] + t * d[0]), cy - (a[1] + t * d[1]))
    assert dist.max() <= grid.resolution * math.sqrt(2) / 2 + 1e-9


def test_a_diagonal_through_cell_corners_stops_a_ray_through_the_same_corner():
    grid = _line_grid(0.5, 0.5, 2.5, 2.5)  # passes exactly through the corners of 0.05 m cells
    # A ray along the other diagonal crossing the line exactly at the corner (1.5, 1.5).
    ang = math.radians(135.0)
    p = (1.5 + 0.5, 1.5 - 0.5)
    assert cast_ray_exact(grid, p[0], p[1], ang) <= math.hypot(0.5, 0.5) + 1e-9


def test_small_map_world_grids_and_bounds():
    w = load_world(DATA / "small.map")
    assert w.goal is None and w.start == Pose(0.0, 0.0, math.pi / 2)
    assert w.bounds == (-1.0, -1.0, 5.0, 3.0)
    x0, x1, y0, y1 = w.grid.extent
    assert x0 < -1.0 and y0 < -1.0 and x1 > 5.0 and y1 > 3.0 and x0 > -1.5  # a margin of a few cells
    assert w.goals == {"Far Corner": (3.5, 1.5), "desk": (1.0, 2.0)}
    assert w.goal_named("far corner") == ("Far Corner", (3.5, 1.5)) and w.goal_named("nope") is None
    assert w.blocked is not w.grid
    # the forbidden line x = 2, y in [-1, 0.2] and the area [4, 4.8] x [-0.8, -0.2] are blocked, not seen
    for x, y in ((2.0, -0.5), (4.4, -0.5), (4.05, -0.75)):
        assert w.blocked.occupied(x, y) and not w.grid.occupied(x, y)
    assert w.grid.occupied(2.5, 2.5) and w.grid.occupied(0.65, 1.35)  # a DATA point and the box
    assert not w.grid.occupied(2.0, 0.6)  # the gap between the forbidden line and the wall x = 2
    # beyond the bounds is unknown: not navigable, though the grid's margin there is free
    assert navigable(w).occupied(5.1, 0.0) and not w.blocked.occupied(5.1, 0.0)


def test_nothing_forbidden_means_blocked_is_grid():
    w = map_world(parse_aria_map("2D-Map\nLINES\n0 0 3000 0\n0 2000 3000 2000\n", "t.map"))
    assert w.blocked is w.grid and w.start is None


def test_forbidden_line_blocks_the_body_but_not_the_sonar():
    from difnav_cli.config.rulebase import load_rulebase
    from difnav_cli.sim.runner import Simulation
    from difnav_cli.sim.sonar_model import SonarModel

    w = load_world(DATA / "small.map")
    rb = load_rulebase(Path(__file__).resolve().parents[1] / "rules" / "paper.yaml")
    # 0.15 m west of the forbidden line x = 2, facing it: the sonar sees the wall at x = 5 ...
    pose = Pose(1.85, -0.4, 0.0)
    seen = SonarModel(w.grid, w.sonar, np.random.default_rng(0), sonar=rb.sonar, ideal=True).read(pose)
    if_seen = SonarModel(w.blocked, w.sonar, np.random.default_rng(0), sonar=rb.sonar, ideal=True).read(pose)
    assert min(seen[3], seen[4]) > 1.0 and max(if_seen[3], if_seen[4]) < 0.3  # the two front sonars (+-10 deg)
    assert cast_ray_exact(w.grid, 1.85, -0.4, 0.0) == pytest.approx(5.0 - 1.85, abs=0.051)
    # ... while the body, 0.15 m from the line (radius 0.25 m), is in collision at once.
    sim = Simulation.create(replace(w, start=pose, goal=(3.5, 1.5)), rb, seed=0, ideal_sonar=True)
    sim.step()
    assert sim.outcome == "collision"


def test_leaving_the_map_is_its_own_outcome_not_a_collision():
    from difnav_cli.config.rulebase import load_rulebase
    from difnav_cli.sim.runner import EXIT_CODES, Simulation

    amap = parse_aria_map("2D-Map\nMinPos: 0 0\nMaxPos: 3000 2000\nLINES\n0 0 1000 0\n", "open.map")
    w = map_world(amap)
    rb = load_rulebase(Path(__file__).resolve().parents[1] / "rules" / "paper.yaml")
    # the goal lies beyond the map's east edge (runs refuse such a goal; the simulation itself does not)
    sim = Simulation.create(replace(w, start=Pose(2.5, 1.0, 0.0), goal=(4.5, 1.0)), rb, seed=0, ideal_sonar=True)
    while not sim.done:
        s = sim.step()
    assert sim.outcome == "left_map" and s.pose.x > 3.0
    assert EXIT_CODES["left_map"] == 7 and EXIT_CODES["stuck"] == 6


def test_yaml_goals_mapping():
    text = ("start: {x: 0, y: 0, heading_deg: 0}\ngoal: {x: 3, y: 0}\ngoals:\n  Kitchen: {x: 2, y: 1}\n"
            "  far: {x: 4, y: -1}\n")
    w = load_world_text(text, "g.yaml")
    assert w.goals == {"Kitchen": (2.0, 1.0), "far": (4.0, -1.0)} and w.goal == (3.0, 0.0)
    assert w.grid.extent[1] >= 4.5  # the bounds take the named goals in
    with pytest.raises(ConfigError) as exc:
        load_world_text(text + "  KITCHEN: {x: 1, y: 1}\n  bad: {x: 1}\n", "g.yaml")
    got = [(d.line, d.code) for d in exc.value.diagnostics]
    assert (6, "E201") in got and (7, "E005") in got


def test_goal_resolution_errors():
    from difnav_cli.sim.goals import apply_overrides

    w = load_world(DATA / "bad_goals.map")
    assert apply_overrides(w, "OK", None).goal == (3.5, 1.0)
    assert apply_overrides(w, "1.5,-0.5", None).goal == (1.5, -0.5)
    cases = {"in box": (1, "inside an obstacle"), "forbidden": (1, "forbidden area"),
             "near wall": (1, "closer than the robot radius 0.25 m"), "on wall": (1, "inside an obstacle"),
             "ok2": (2, "did you mean 'ok'?"), "9,9": (1, "beyond the map's bounds")}
    for goal, (code, text) in cases.items():
        with pytest.raises(DifnavError) as exc:
            apply_overrides(w, goal, None)
        assert exc.value.exit_code == code and text in str(exc.value), (goal, str(exc.value))
    with pytest.raises(DifnavError) as exc:
        apply_overrides(w, None, None)
    assert exc.value.exit_code == 2 and "'ok', 'in box'" in str(exc.value)
    with pytest.raises(DifnavError) as exc:
        apply_overrides(w, "ok", "1,2")
    assert "X,Y,DEG" in str(exc.value)


def test_compare_counts_runs_that_left_the_map():
    from difnav_cli.compare import RunResult, aggregate

    rows = aggregate([RunResult("m.map", "dif", s, o, {}) for s, o in enumerate(("goal", "left_map", "left_map", "collision"))])
    assert (rows[0]["success"], rows[0]["left_map"], rows[0]["collisions"], rows[0]["timeouts"]) == (1, 2, 1, 0)
