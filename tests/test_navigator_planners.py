"""Route planners (astar, dijkstra) against closed forms and a brute-force Bellman-Ford on the same graph.

Each test runs on both planners and, where the C extension was built, on both search paths.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from difnav_cli.navigator import search
from difnav_cli.navigator.costmap import CostMap, CostMapParams
from difnav_cli.navigator.planners import PLANNERS, Route
from difnav_cli.registry import UnknownName
from difnav_cli.sim.world import load_world

WORLDS = Path(__file__).resolve().parents[1] / "worlds"
PATHS = [False] + ([True] if search.compiled_available() else [])
KINDS = [(name, c) for name in ("astar", "dijkstra") for c in PATHS]


def planner(kind):
    name, compiled = kind
    return PLANNERS.get(name)(compiled=compiled)


def octile(a, b):
    dx, dy = abs(a[0] - b[0]), abs(a[1] - b[1])
    return max(dx, dy) + (math.sqrt(2) - 1) * min(dx, dy)


def cells_of(cm: CostMap, route: Route) -> list[tuple[int, int]]:
    return [cm.cell_of(float(x), float(y)) for x, y in route.points]


def test_registry_names_and_unknown_name():
    assert {"astar", "dijkstra"} <= set(PLANNERS.names())
    with pytest.raises(UnknownName, match="did you mean 'astar'"):
        PLANNERS.get("astra")


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("a,b", [((2.05, 2.05), (6.95, 2.05)), ((2.05, 2.05), (6.95, 5.95)),
                                 ((3.15, 6.25), (5.45, 2.35)), ((4.05, 4.05), (4.05, 4.05))])
def test_empty_grid_route_is_the_octile_distance(kind, a, b):
    # 9 x 8 m, 0.1 m cells; the points are cell centres more than radius + inflation + wall_distance
    # from the border, so every cell on the way costs 1: cost = length = octile distance
    cm = CostMap.build(np.zeros((80, 90), dtype=bool), 0.1, (0.0, 0.0), 0.25, CostMapParams())
    r = planner(kind).plan(cm, a, b)
    assert r is not None
    assert r.length == pytest.approx(octile(a, b), abs=1e-9)
    assert r.cost == pytest.approx(octile(a, b), abs=1e-9)
    assert tuple(r.points[0]) == a and tuple(r.points[-1]) == b
    assert r.s[0] == 0.0 and r.s[-1] == r.length and (np.diff(r.s) >= 0).all()


def bellman_ford(cost: np.ndarray, res: float, src: tuple[int, int]) -> np.ndarray:
    """Least cost from src to every cell by relaxing every edge until nothing changes (the graph of
    search.py's docstring: 8 neighbours, trapezoid step cost, no diagonal past a lethal cell)."""
    h, w = cost.shape
    dist = np.full((h, w), math.inf)
    dist[src[1], src[0]] = 0.0
    edges = []
    for y in range(h):
        for x in range(w):
            if math.isinf(cost[y, x]):
                continue
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    nx, ny = x + dx, y + dy
                    if (dx, dy) == (0, 0) or not (0 <= nx < w and 0 <= ny < h) or math.isinf(cost[ny, nx]):
                        continue
                    if dx and dy and (math.isinf(cost[y, nx]) or math.isinf(cost[ny, x])):
                        continue
                    step = res * math.hypot(dx, dy)
                    edges.append(((y, x), (ny, nx), 0.5 * (cost[y, x] + cost[ny, nx]) * step))
    for _ in range(h * w):
        changed = False
        for a, b, c in edges:
            if dist[a] + c < dist[b] - 1e-15:
                dist[b] = dist[a] + c
                changed = True
        if not changed:
            break
    return dist


def step_cost(cm: CostMap, cells) -> float:
    total = 0.0
    if len(cells) == 2 and cells[0] == cells[1]:
        return 0.0  # start = goal: the route is that one point twice
    for (x0, y0), (x1, y1) in zip(cells, cells[1:]):
        assert max(abs(x1 - x0), abs(y1 - y0)) == 1  # neighbours
        total += 0.5 * (cm.cost[y0, x0] + cm.cost[y1, x1]) * cm.resolution * math.hypot(x1 - x0, y1 - y0)
    return total


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", range(6))
def test_small_random_grids_match_bellman_ford(kind, seed):
    rng = np.random.default_rng(seed)
    blocked = rng.random((11, 14)) < 0.12
    cm = CostMap.build(blocked, 0.1, (0.0, 0.0), 0.05, CostMapParams(inflation=0.0, wall_distance=0.2))
    free = np.argwhere(~cm.lethal)
    p = planner(kind)
    for _ in range(8):
        sy, sx = free[rng.integers(len(free))]
        gy, gx = free[rng.integers(len(free))]
        ref = bellman_ford(cm.cost, 0.1, (sx, sy))[gy, gx]
        r = p.plan(cm, cm.cell_centre(sx, sy), cm.cell_centre(gx, gy))
        if math.isinf(ref):
            assert r is None
            continue
        assert r is not None
        assert r.cost == pytest.approx(ref, rel=1e-12, abs=1e-12)
        cells = cells_of(cm, r)
        assert step_cost(cm, cells) == pytest.approx(ref, rel=1e-12, abs=1e-12)
        assert not any(cm.lethal[y, x] for x, y in cells)


@pytest.mark.parametrize("kind", KINDS)
def test_office_route_never_enters_a_lethal_cell(kind):
    world = load_world(WORLDS / "office.yaml")
    cm = CostMap.from_grid(world.grid, 0.25)
    r = planner(kind).plan(cm, (world.start.x, world.start.y), world.goal)
    assert r is not None
    for x, y in r.points:
        assert not cm.lethal_at(float(x), float(y))
    # and between the points: segments sampled every hundredth of a cell
    for a, b in zip(r.points, r.points[1:]):
        for t in np.linspace(0, 1, 101):
            assert not cm.lethal_at(*(a + t * (b - a)))
    # the walls' detour makes it longer than the straight line, but not absurdly so
    assert math.dist((world.start.x, world.start.y), world.goal) < r.length < 1.3 * 15.52


def corridor(width_cells=16, res=0.1):
    """A corridor 12 m long, ``width_cells`` cells wide (walls one row thick above and below)."""
    blocked = np.zeros((width_cells + 2, 120), dtype=bool)
    blocked[0, :] = blocked[-1, :] = True
    return CostMap.build(blocked, res, (0.0, 0.0), 0.25, CostMapParams()), res


@pytest.mark.parametrize("kind", KINDS)
def test_corridor_route_keeps_to_the_centre_line(kind):
    # 1.6 m wide: the wall cost reaches 0.25 + 0.05 + 0.75 = 1.05 m from a wall, past the centre (0.8 m),
    # so the cheapest lane is the centre line. Start and goal are off-centre, near opposite walls.
    cm, res = corridor(16)
    y_mid = 0.1 + 0.8  # free rows 1..16 span y 0.1 .. 1.7
    r = planner(kind).plan(cm, (0.85, 0.45), (11.15, 1.35))
    assert r is not None
    mid = r.points[(r.points[:, 0] > 2.5) & (r.points[:, 0] < 9.5)]
    to_walls = np.minimum(mid[:, 1] - 0.1, 1.7 - mid[:, 1])  # distance to the nearer wall face
    assert abs(to_walls.mean() - 0.8) <= 1.5 * res
    assert np.abs(mid[:, 1] - y_mid).max() <= 1.5 * res


@pytest.mark.parametrize("kind", KINDS)
def test_start_against_a_wall_escapes_on_its_own_side(kind):
    # a 1-cell wall at y = 2.0 .. 2.1 across the whole grid; the robot 0.1 m below it (inside the
    # lethal band of 0.3 m): the route must first leave the band downward, never through the wall
    blocked = np.zeros((60, 80), dtype=bool)
    blocked[20, :] = True
    cm = CostMap.build(blocked, 0.1, (0.0, 0.0), 0.25, CostMapParams())
    start = (4.05, 1.9)
    assert cm.lethal_at(*start)
    r = planner(kind).plan(cm, start, (6.05, 1.05))
    assert r is not None
    assert (r.points[:, 1] < 2.0).all()
    lethal = [cm.lethal_at(float(x), float(y)) for x, y in r.points]
    first_free = lethal.index(False)
    assert not any(lethal[first_free:])  # once out of the band it stays out
    assert r.s[first_free] <= 0.3 + 1e-9  # and it left by the short way (0.3 m band, 0.1 m cells)


@pytest.mark.parametrize("kind", KINDS)
def test_unreachable_goals_give_none(kind):
    blocked = np.zeros((50, 50), dtype=bool)
    blocked[20:31, 20] = blocked[20:31, 30] = blocked[20, 20:31] = blocked[30, 20:31] = True  # a closed room
    cm = CostMap.build(blocked, 0.1, (0.0, 0.0), 0.15, CostMapParams(inflation=0.0))
    p = planner(kind)
    assert p.plan(cm, (1.05, 1.05), (2.55, 2.55)) is None  # inside the room
    assert p.plan(cm, (1.05, 1.05), (2.05, 2.55)) is None  # in its wall
    assert p.plan(cm, (1.05, 1.05), (7.0, 1.0)) is None  # off the grid
    assert p.plan(cm, (-1.0, 1.0), (1.05, 4.05)) is None  # start off the grid
    assert p.plan(cm, (1.05, 1.05), (1.05, 4.05)) is not None


@pytest.mark.parametrize("compiled", PATHS)
def test_dijkstra_cost_to_go_is_the_route_cost_and_is_reused(compiled):
    world = load_world(WORLDS / "office.yaml")
    cm = CostMap.from_grid(world.grid, 0.25)
    p = PLANNERS.get("dijkstra")(compiled=compiled)
    start = (world.start.x, world.start.y)
    r = p.plan(cm, start, world.goal)
    a = PLANNERS.get("astar")(compiled=compiled).plan(cm, start, world.goal)
    assert r.cost_to_go is not None
    assert r.cost_to_go.at(*start) == pytest.approx(r.cost, rel=1e-12)
    assert r.cost == pytest.approx(a.cost, rel=1e-12)  # both optimal on the same graph
    assert r.cost_to_go.at(*world.goal) == 0.0
    along = [r.cost_to_go.at(float(x), float(y)) for x, y in r.points]
    assert all(b < c for c, b in zip(along, along[1:]))  # strictly downhill to the goal
    field = p._field
    r2 = p.plan(cm, (2.0, 0.5), world.goal)
    assert p._field is field and r2.cost == pytest.approx(r2.cost_to_go.at(2.0, 0.5))
    blocked = world.grid.occ.copy()
    blocked[0:5, 0:5] = True
    cm.update_blocked(blocked)
    p.plan(cm, (2.0, 0.5), world.goal)
    assert p._field is not field  # the cost map changed: a new field


@pytest.mark.parametrize("compiled", PATHS)
def test_cost_to_go_in_the_lethal_band_is_read_from_the_field_nearby(compiled):
    # open floor, the goal 3 m right of a 1-cell wall's face: a robot pressed against the wall (in the
    # lethal band, where the field itself is inf) reads about the cost from the band's edge plus the gap
    blocked = np.zeros((60, 80), dtype=bool)
    blocked[:, 10] = True  # wall face at x = 1.1
    cm = CostMap.build(blocked, 0.1, (0.0, 0.0), 0.25, CostMapParams(wall_weight=0.0))
    r = PLANNERS.get("dijkstra")(compiled=compiled).plan(cm, (5.05, 3.05), (5.05, 3.05))
    ctg = r.cost_to_go
    assert math.isinf(ctg.dist[30, 12]) and cm.lethal_at(1.25, 3.05)
    # the nearest free cells are at x = 1.45 (clearance 0.3 = radius + inflation); from there 3.6 m to go
    assert ctg.at(1.25, 3.05) == pytest.approx(3.6 + 0.2, abs=1e-9)
    assert ctg.at(1.45, 3.05) == pytest.approx(3.6, abs=1e-9)
    assert math.isinf(ctg.at(-1.0, 3.0))  # off the grid


@pytest.mark.parametrize("kind", KINDS)
def test_smoothing_takes_out_the_zigzag_without_moving_nearer_a_wall(kind):
    from difnav_cli.navigator.planners import PlannerParams, _cost_of

    name, compiled = kind
    # open floor: an 8-connected route at a shallow angle is the octile length; smoothed, it tends to
    # the straight line (never below it)
    cm = CostMap.build(np.zeros((80, 90), dtype=bool), 0.1, (0.0, 0.0), 0.25, CostMapParams())
    a, b = (2.05, 2.05), (6.95, 3.95)
    raw = PLANNERS.get(name)(compiled=compiled).plan(cm, a, b)
    smooth = PLANNERS.get(name)(PlannerParams(smooth_passes=50), compiled=compiled).plan(cm, a, b)
    assert raw.length == pytest.approx(octile(a, b), abs=1e-9)
    assert math.dist(a, b) - 1e-9 <= smooth.length < raw.length - 0.25
    assert tuple(smooth.points[0]) == a and tuple(smooth.points[-1]) == b
    # in the office: no point moves to a dearer cell, and nothing of it is lethal
    world = load_world(WORLDS / "office.yaml")
    cm = CostMap.from_grid(world.grid, 0.25)
    start = (world.start.x, world.start.y)
    raw = PLANNERS.get(name)(compiled=compiled).plan(cm, start, world.goal)
    smooth = PLANNERS.get(name)(PlannerParams(smooth_passes=50), compiled=compiled).plan(cm, start, world.goal)
    assert len(smooth.points) == len(raw.points) and smooth.length < raw.length
    assert (_cost_of(cm, smooth.points) <= _cost_of(cm, raw.points)).all()
    for p, q in zip(smooth.points, smooth.points[1:]):
        for t in np.linspace(0, 1, 51):
            assert not cm.lethal_at(*(p + t * (q - p)))
