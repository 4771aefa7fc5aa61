"""Shortest collision-free path: straight lines in empty space, blocked gaps, the office replica."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from difnav_cli.sim.grid import rasterise
from difnav_cli.sim.paths import shortest_path, shortest_path_length
from difnav_cli.sim.world import load_world

WORLDS = Path(__file__).resolve().parents[1] / "worlds"


def box(res=0.05):
    return rasterise(res, (-0.1, -0.1, 6.1, 4.1),
                     rects=[(-0.1, -0.1, 6.1, 0.0), (-0.1, 4.0, 6.1, 4.1), (-0.1, -0.1, 0.0, 4.1), (6.0, -0.1, 6.1, 4.1)])


@pytest.mark.parametrize("start,goal", [((1.0, 1.0), (5.0, 1.0)), ((1.0, 1.0), (5.0, 3.0)),
                                        ((0.6, 3.3), (5.2, 0.8)), ((2.02, 2.03), (2.51, 2.77))])
def test_empty_box_is_the_straight_distance(start, goal):
    d = shortest_path_length(box(), start, goal, 0.25)
    assert d == pytest.approx(math.dist(start, goal), abs=0.05)


def test_gap_narrower_than_the_body_blocks():
    # a wall across the box at x = 3 with a gap in y: 0.45 m wide is too narrow for a 0.25 m radius
    walls = [(-0.1, -0.1, 6.1, 0.0), (-0.1, 4.0, 6.1, 4.1), (-0.1, -0.1, 0.0, 4.1), (6.0, -0.1, 6.1, 4.1)]
    narrow = rasterise(0.05, (-0.1, -0.1, 6.1, 4.1), rects=walls + [(3.0, 0.0, 3.1, 1.8), (3.0, 2.25, 3.1, 4.0)])
    assert shortest_path_length(narrow, (1.0, 2.0), (5.0, 2.0), 0.25) is None
    wide = rasterise(0.05, (-0.1, -0.1, 6.1, 4.1), rects=walls + [(3.0, 0.0, 3.1, 1.6), (3.0, 2.4, 3.1, 4.0)])
    d = shortest_path_length(wide, (1.0, 1.0), (5.0, 1.0), 0.25)
    # through the gap (y 1.6..2.4, centre 2.0, passing 0.25 m clear of the gap's lower corners)
    assert d is not None and d > math.dist((1.0, 1.0), (5.0, 1.0)) + 0.3
    assert d < 2 * math.hypot(2.0, 1.0) + 0.2


def test_path_cells_stay_in_free_space():
    found = shortest_path(box(), (1.0, 1.0), (5.0, 3.0), 0.25)
    assert found is not None
    g = box()
    for ix, iy in found[1]:
        assert g.clearance_map[iy, ix] >= 0.25 - 1e-9 or (ix, iy) in (found[1][0], found[1][-1])


def test_office_shortest_path_is_plausible():
    w = load_world(WORLDS / "office.yaml")
    d = shortest_path_length(w.grid, (w.start.x, w.start.y), w.goal, 0.25)
    # DESIGN §9: about 15.5 m on a 0.05 m grid with corners cut; the centre line is 17.0 m and the
    # straight line 13.0 m
    assert 15.0 < d < 16.0
