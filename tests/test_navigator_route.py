"""Route following: projection and length left in closed form, line of sight, the carrot never behind a wall."""

from __future__ import annotations

import math

import numpy as np
import pytest

from difnav_cli.navigator.costmap import CostMap, CostMapParams
from difnav_cli.navigator.planners import PLANNERS, Route
from difnav_cli.navigator.route import blocked_ahead, carrot, line_of_sight, point_at, project, remaining

# An L: (0, 0) -> (4, 0) -> (4, 3); length 7
L_ROUTE = Route.from_points([(0.0, 0.0), (2.0, 0.0), (4.0, 0.0), (4.0, 3.0)], cost=7.0)


def test_route_arc_length():
    assert L_ROUTE.length == 7.0 and list(L_ROUTE.s) == [0.0, 2.0, 4.0, 7.0]


@pytest.mark.parametrize("xy,s,d", [((1.0, 0.5), 1.0, 0.5), ((3.0, -2.0), 3.0, 2.0), ((5.0, 1.0), 5.0, 1.0),
                                    ((-3.0, 4.0), 0.0, 5.0), ((4.0, 7.0), 7.0, 4.0), ((4.0, 0.0), 4.0, 0.0)])
def test_project_closed_forms(xy, s, d):
    got_s, got_d = project(L_ROUTE, xy)
    assert got_s == pytest.approx(s, abs=1e-12) and got_d == pytest.approx(d, abs=1e-12)
    assert remaining(L_ROUTE, got_s) == pytest.approx(7.0 - s, abs=1e-12)


def test_project_window_keeps_to_the_stretch_asked_for():
    # a U: out along y = 0 and back along y = 1; a point at (1, 0.4) is nearer the outgoing leg, but a
    # navigator already on the way back (window s >= 4) must get the return leg
    u = Route.from_points([(0.0, 0.0), (3.0, 0.0), (3.0, 1.0), (0.0, 1.0)], cost=7.0)
    assert project(u, (1.0, 0.4)) == pytest.approx((1.0, 0.4))
    s, d = project(u, (1.0, 0.4), s_min=4.0)
    assert s == pytest.approx(6.0) and d == pytest.approx(0.6)
    s, d = project(u, (1.0, 0.4), s_max=0.5)
    assert s == pytest.approx(0.5) and d == pytest.approx(math.hypot(0.5, 0.4))


def test_point_at_and_remaining_clamp():
    assert point_at(L_ROUTE, 5.5) == pytest.approx((4.0, 1.5))
    assert point_at(L_ROUTE, -1.0) == (0.0, 0.0) and point_at(L_ROUTE, 99.0) == (4.0, 3.0)
    assert remaining(L_ROUTE, 99.0) == 0.0 and remaining(L_ROUTE, -1.0) == 7.0


def wall_map():
    """10 x 6 m, 0.1 m cells; a wall x 4.0 .. 4.2 from y = 0 up to y = 4 (passable above it)."""
    blocked = np.zeros((60, 100), dtype=bool)
    blocked[0:40, 40:42] = True
    return CostMap.build(blocked, 0.1, (0.0, 0.0), 0.25, CostMapParams())


def dense_clear(cm: CostMap, a, b) -> bool:
    """Independent sight check: 2,000 samples along a-b, each in a non-lethal cell of the grid."""
    for t in np.linspace(0.0, 1.0, 2000):
        x, y = a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])
        ix, iy = math.floor(x / cm.resolution), math.floor(y / cm.resolution)
        if not (0 <= ix < cm.shape[1] and 0 <= iy < cm.shape[0]) or cm.lethal[iy, ix]:
            return False
    return True


def test_line_of_sight():
    cm = wall_map()
    assert line_of_sight(cm, (1.0, 1.0), (3.0, 3.0))
    assert not line_of_sight(cm, (2.0, 1.0), (6.0, 1.0))  # through the wall
    assert not line_of_sight(cm, (2.0, 1.0), (12.0, 1.0))  # off the grid
    assert line_of_sight(cm, (2.0, 5.0), (6.0, 5.0))  # above the wall's end
    # from inside the lethal band (0.1 m from the wall face): leaving it is fine, crossing back is not
    assert not line_of_sight(cm, (3.9, 1.0), (2.0, 1.0))
    assert line_of_sight(cm, (3.9, 1.0), (2.0, 1.0), leaving=True)
    assert not line_of_sight(cm, (3.95, 1.0), (4.5, 1.0), leaving=True)  # into the wall itself
    assert not line_of_sight(cm, (3.9, 1.0), (3.9, 5.5), leaving=True)  # stays in the band all along


@pytest.mark.parametrize("planner", ["astar", "dijkstra"])
def test_carrot_is_never_behind_the_wall(planner):
    # from (2, 1) to (6, 1): the route climbs over the wall's end at y = 4; with a long lookahead the
    # route point 3 m ahead may be hidden by the wall, the carrot must not be
    cm = wall_map()
    r = PLANNERS.get(planner)().plan(cm, (2.0, 1.0), (6.0, 1.0))
    assert r is not None and r.length > 7.0
    for s in np.arange(0.0, r.length, 0.25):
        robot = point_at(r, s)
        c = carrot(r, s, 3.0, cm, robot)
        assert dense_clear(cm, robot, c), (s, robot, c)
        cs, cd = project(r, c, s_min=s)
        assert cd == pytest.approx(0.0, abs=1e-9) and s - 1e-9 <= cs <= s + 3.0 + 1e-9  # on the route, ahead
    hidden = [s for s in np.arange(0.0, r.length - 3.0, 0.25)
              if not dense_clear(cm, point_at(r, s), point_at(r, s + 3.0))]
    assert hidden, "the test must include stretches where the lookahead point is out of sight"


def test_carrot_is_the_lookahead_point_in_the_open_and_the_goal_near_the_end():
    cm = CostMap.build(np.zeros((60, 100), dtype=bool), 0.1, (0.0, 0.0), 0.25, CostMapParams())
    r = Route.from_points([(1.5, 3.0), (8.5, 3.0)], cost=7.0)
    assert carrot(r, 1.0, 2.0, cm, (2.5, 3.2)) == pytest.approx((4.5, 3.0))
    assert carrot(r, 6.0, 2.0, cm, (7.5, 3.0)) == (8.5, 3.0)  # within lookahead of the end: the goal


def test_carrot_off_route_falls_back_to_the_projection():
    # the robot is on the wrong side of the wall; nothing of the route ahead is in sight
    cm = wall_map()
    r = Route.from_points([(3.5, 1.0), (3.5, 3.0)], cost=2.0)
    assert carrot(r, 0.0, 1.5, cm, (5.0, 1.0)) == (3.5, 1.0)


def test_blocked_ahead_sees_a_learned_obstacle_on_the_route_only_ahead():
    world = np.zeros((60, 100), dtype=bool)
    cm = CostMap.build(world, 0.1, (0.0, 0.0), 0.25, CostMapParams())
    r = PLANNERS.get("astar")().plan(cm, (1.05, 3.05), (8.95, 3.05))
    assert not blocked_ahead(r, cm)
    learned = world.copy()
    learned[29:32, 50:52] = True  # a box on the line at x = 5
    cm.update_blocked(learned)
    assert blocked_ahead(r, cm, 0.0)
    assert not blocked_ahead(r, cm, 5.0)  # already past it


# -- the compiled line of sight and projection (_search.c) against the numpy reference: the same answers ----

from difnav_cli.navigator import route as route_mod  # noqa: E402

needs_ext = pytest.mark.skipif(route_mod._c is None, reason="C extension not built (no compiler)")


@needs_ext
@pytest.mark.parametrize("seed", range(4))
def test_compiled_line_of_sight_equals_numpy(seed):
    rng = np.random.default_rng(seed)
    blocked = rng.random((40, 55)) < 0.03
    cm = CostMap.build(blocked, 0.1, (-1.3, 0.7), 0.12, CostMapParams(inflation=0.02))
    x0, y0 = cm.origin
    pts = []
    for _ in range(600):
        a = (x0 + rng.uniform(-0.05, 5.55), y0 + rng.uniform(-0.05, 4.05))
        kind = rng.integers(4)
        if kind == 0:  # axis-aligned, often exactly on a grid line
            b = (a[0], y0 + rng.integers(0, 40) * 0.1) if rng.random() < 0.5 else (x0 + rng.integers(0, 55) * 0.1, a[1])
        elif kind == 1:  # short
            b = (a[0] + rng.normal(0, 0.15), a[1] + rng.normal(0, 0.15))
        elif kind == 2:  # zero length
            b = a
        else:
            b = (x0 + rng.uniform(-0.05, 5.55), y0 + rng.uniform(-0.05, 4.05))
        pts.append((a, b))
    r = cm.resolution
    h, w = cm.shape
    limit = 1.5 * cm.r_lethal + r
    verdicts = set()
    for a, b in pts:
        for lim in (-1.0, limit):
            c = route_mod._c.line_of_sight(cm.lethal, cm.blocked, w, h, x0, y0, r, *a, *b, lim)
            n = route_mod._line_of_sight_np(cm, *a, *b, lim)
            assert c == n, (a, b, lim)
            verdicts.add(c)
    assert verdicts == {True, False}


@needs_ext
def test_compiled_projection_equals_numpy():
    rng = np.random.default_rng(11)
    for _ in range(200):
        n = int(rng.integers(2, 30))
        pts = np.cumsum(rng.normal(0, 1, (n, 2)), axis=0)
        if rng.random() < 0.3:
            pts[rng.integers(n)] = pts[max(0, rng.integers(n) - 1)]  # a repeated point: a zero-length segment
        r = Route.from_points(pts, cost=0.0)
        for _ in range(10):
            xy = rng.normal(0, 3, 2)
            lo = float(rng.uniform(-1, r.length))
            hi = float(lo + rng.uniform(0, 5)) if rng.random() < 0.7 else math.inf
            lo_c, hi_c = max(0.0, lo), min(r.length, hi)
            if lo_c > hi_c:  # as project() does: an empty window is the point nearest to it
                lo_c = hi_c = min(max(lo, 0.0), r.length)
            c = route_mod._c.project(r.points, r.s, float(xy[0]), float(xy[1]), lo_c, hi_c)
            p = route_mod._project_np(r.points, r.s, float(xy[0]), float(xy[1]), lo_c, hi_c)
            assert c == p


@needs_ext
def test_route_functions_on_the_numpy_path_give_the_same_results(monkeypatch):
    cm = wall_map()
    r = PLANNERS.get("astar")().plan(cm, (2.0, 1.0), (6.0, 1.0))
    probes = [(float(x), float(y)) for x, y in np.random.default_rng(3).uniform((0, 0), (10, 6), (60, 2))]

    def run():
        out = []
        for xy in probes:
            s, d = project(r, xy)
            out.append((s, d, carrot(r, s, 2.0, cm, xy), line_of_sight(cm, xy, (6.0, 1.0)),
                        line_of_sight(cm, xy, (6.0, 1.0), leaving=True)))
        return out

    fast = run()
    monkeypatch.setattr(route_mod, "_c", None)
    assert run() == fast


def test_line_of_sight_with_an_end_far_off_the_grid_is_false():
    cm = wall_map()
    assert not line_of_sight(cm, (1.0, 1.0), (1e9, 1.0))
    assert not line_of_sight(cm, (-0.2, 1.0), (1.0, 1.0), leaving=True)
