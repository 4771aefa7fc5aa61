"""Ray march: ranges against closed-form distances to walls and discs, and against an exact grid traversal.

The march (raycast.march, and _ring.c's copy of it) must be the exact grid ray cast at any heading:
the range to the face of the first occupied cell, as Amanatides-Woo traversal finds it.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from difnav_cli.sim.grid import OccupancyGrid, rasterise, surface_normals
from difnav_cli.sim.raycast import (NO_NORMAL, OCCUPIED, boundary_normals, cast_ray_exact, march, normal_codes,
                                    step_map)


class Caster:
    """The numpy march on a grid, in metres and radians (what the tests compare with closed forms)."""

    def __init__(self, grid, reach=5.25):
        self.g = grid
        self.reach = reach

    def cast(self, x, y, phi):
        g = self.g
        x, y, phi = (np.atleast_1d(np.asarray(a, dtype=float)) for a in (x, y, phi))
        res = g.resolution
        t, _ = march(g.step_map.ravel(), g.shape[1], g.shape[0], self.reach / res,
                     (x - g.origin[0]) / res, (y - g.origin[1]) / res, np.cos(phi), np.sin(phi))
        return t * res


@pytest.fixture(scope="module")
def room():
    # free space x in [0, 4], y in [0, 3]; walls 0.1 m thick
    rects = [(-0.1, -0.1, 4.1, 0.0), (-0.1, 3.0, 4.1, 3.1), (-0.1, -0.1, 0.0, 3.1), (4.0, -0.1, 4.1, 3.1)]
    g = rasterise(0.05, (-0.5, -0.5, 4.5, 3.5), rects=rects)
    return g, Caster(g)


def closed_form_room(x, y, phi):
    """Distance from (x, y) along phi to the walls of the 4 m x 3 m room (inner faces)."""
    c, s = math.cos(phi), math.sin(phi)
    ts = []
    if c > 1e-12:
        ts.append((4.0 - x) / c)
    if c < -1e-12:
        ts.append((0.0 - x) / c)
    if s > 1e-12:
        ts.append((3.0 - y) / s)
    if s < -1e-12:
        ts.append((0.0 - y) / s)
    return min(ts)


def test_ranges_match_closed_form(room):
    g, tb = room
    rng = np.random.default_rng(3)
    errs = []
    for _ in range(2000):
        x, y = rng.uniform(0.05, 3.95), rng.uniform(0.05, 2.95)
        phi = rng.uniform(-math.pi, math.pi)  # any heading: there are no direction bins
        want = closed_form_room(x, y, phi)
        if want > 5.0:
            continue
        errs.append(abs(tb.cast(x, y, phi)[0] - want))
    # the walls lie on cell faces, so the grid holds the room exactly: only rounding is left,
    # at grazing incidence and in the corners alike
    assert len(errs) > 1500 and max(errs) < 1e-9


def test_perpendicular_wall_from_anywhere_in_a_cell(room):
    _, tb = room
    # sub-cell origins: the range follows the origin continuously (no cell-size steps)
    for x in np.linspace(1.0, 1.05, 7):
        assert tb.cast(x, 1.5, 0.0)[0] == pytest.approx(4.0 - x, abs=1e-12)


def test_exact_traversal_matches_closed_form(room):
    g, _ = room
    for (x, y, deg) in [(1.0, 1.0, 0), (1.0, 1.0, 90), (2.0, 1.5, 37), (3.3, 0.4, 200), (0.7, 2.2, 301)]:
        phi = math.radians(deg)
        assert math.isclose(cast_ray_exact(g, x, y, phi), closed_form_room(x, y, phi), abs_tol=1e-9)


def ray_box(x, y, c, s, r):
    """Closed-form distance along (c, s) from (x, y) to an axis-aligned box r (slab method)."""
    t0, t1 = -math.inf, math.inf
    for o, d, lo, hi in ((x, c, r[0], r[2]), (y, s, r[1], r[3])):
        if abs(d) < 1e-12:
            if not lo <= o <= hi:
                return math.inf
            continue
        a, b = (lo - o) / d, (hi - o) / d
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    return t0 if t1 >= max(t0, 0.0) and t0 >= 0 else math.inf


def ray_disc(x, y, c, s, d):
    """Closed-form distance along (c, s) from (x, y) to the disc d = (cx, cy, r)."""
    px, py = x - d[0], y - d[1]
    b = px * c + py * s
    disc = b * b - (px * px + py * py - d[2] ** 2)
    if disc < 0:
        return math.inf
    t = -b - math.sqrt(disc)
    return t if t >= 0 else math.inf


def _grazes_a_corner(x, y, c, s, t_max, rects, tol):
    """True if the ray segment passes within ``tol`` (m) of any rectangle corner."""
    for r in rects:
        for cx, cy in ((r[0], r[1]), (r[0], r[3]), (r[2], r[1]), (r[2], r[3])):
            along = (cx - x) * c + (cy - y) * s
            if -tol <= along <= t_max + tol and abs(-(cx - x) * s + (cy - y) * c) < tol:
                return True
    return False


def _world(seed, res=0.05):
    rng = np.random.default_rng(seed)
    rects = []
    for _ in range(20):
        x, y = np.round(rng.uniform(-3, 3, 2) / res) * res
        w, h = np.round(rng.uniform(0.1, 0.8, 2) / res) * res
        rects.append((x, y, x + w, y + h))
    discs = [(rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(0.2, 0.5)) for _ in range(6)]
    return rng, rects, discs


def test_boxes_against_closed_form():
    rng, rects, _ = _world(11)
    g = rasterise(0.05, (-4, -4, 4, 4), rects=rects)  # on the cell lattice: the grid holds them exactly
    tb = Caster(g)
    errs = []
    while len(errs) < 1000:
        x, y = rng.uniform(-3.9, 3.9, 2)
        if g.occupied(x, y):
            continue
        phi = rng.uniform(-math.pi, math.pi)
        want = min([ray_box(x, y, math.cos(phi), math.sin(phi), r) for r in rects] + [math.inf])
        if want > 5.0:
            continue
        errs.append(abs(tb.cast(x, y, phi)[0] - want))
    # corners, grazing rays and all: the first box met, to rounding
    assert max(errs) < 1e-9


def test_discs_against_closed_form():
    rng, _, discs = _world(12)
    g = rasterise(0.05, (-4, -4, 4, 4), circles=discs)
    tb = Caster(g)
    errs, grid_errs = [], []
    while len(errs) < 400:
        x, y = rng.uniform(-3.5, 3.5, 2)
        if g.clearance(x, y) < 0.1:
            continue
        phi = rng.uniform(-math.pi, math.pi)
        want = min([ray_disc(x, y, math.cos(phi), math.sin(phi), d) for d in discs] + [math.inf])
        if want > 5.0:
            continue
        got = tb.cast(x, y, phi)[0]
        errs.append(abs(got - want))
        grid_errs.append(abs(got - cast_ray_exact(g, x, y, phi)))
    # a disc on a 5 cm grid is a staircase within a cell of the true circle (a ray grazing one may
    # meet the staircase and miss the circle); against the grid itself the march is exact
    assert np.median(errs) < 0.03 and max(grid_errs) < 1e-9


def _random_grid(seed, shape=(60, 80), p=0.03):
    rng = np.random.default_rng(seed)
    occ = rng.random(shape) < p
    occ[rng.integers(0, shape[0], 8), :] |= rng.random((8, shape[1])) < 0.6  # broken walls too
    return rng, OccupancyGrid(0.05, (-1.0, -2.0), occ)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_march_is_the_exact_traversal_on_random_grids(seed):
    # scattered cells and gappy walls: many corners and rays through one-cell gaps
    rng, g = _random_grid(seed)
    tb = Caster(g, reach=50.0)
    x0, x1, y0, y1 = g.extent
    n = 1500
    xs, ys = rng.uniform(x0 - 0.2, x1 + 0.2, n), rng.uniform(y0 - 0.2, y1 + 0.2, n)
    phis = rng.uniform(-math.pi, math.pi, n)
    phis[:40] = rng.choice([0.0, math.pi / 2, math.pi, -math.pi / 2, math.pi / 4], 40)  # along the axes, diagonals
    got = tb.cast(xs, ys, phis)
    for x, y, phi, t in zip(xs, ys, phis, got):
        want = cast_ray_exact(g, x, y, phi, max_range=50.0)
        assert (t == want) if math.isinf(want) else (t == pytest.approx(want, abs=1e-9)), (x, y, phi)


def test_reach_and_the_origin_cases():
    g = rasterise(0.05, (0.0, 0.0, 12.0, 1.0), rects=[(11.5, 0.0, 12.0, 1.0)])
    tb = Caster(g, reach=5.25)
    assert tb.cast(1.0, 0.5, 0.0)[0] == math.inf  # the wall is 10.5 m off: beyond reach
    assert tb.cast(7.0, 0.5, 0.0)[0] == pytest.approx(4.5, abs=1e-12)
    assert tb.cast(6.3, 0.5, 0.0)[0] == pytest.approx(5.2, abs=1e-12)  # within the reach margin
    assert tb.cast(11.7, 0.5, 1.0)[0] == 0.0  # the origin is in the wall
    assert tb.cast(-0.3, 0.5, 0.0)[0] == math.inf  # the origin is off the grid: no echo
    assert tb.cast(7.0, 0.5, math.pi)[0] == math.inf  # leaves the grid before meeting anything


def test_boundary_normals_are_surface_normals_where_computed():
    rng, g = _random_grid(4)
    occ = rasterise(0.05, (-2, -2, 2, 2), rects=[(-1, -1, 0.5, 0.2)], circles=[(1.2, 1.0, 0.4)],
                    segments=[(-1.5, 1.5, 0.0, 0.8, 0.1)]).occ
    for grid_occ in (g.occ, occ):
        nx, ny = surface_normals(grid_occ)
        cells = np.flatnonzero(grid_occ)
        bx, by = boundary_normals(grid_occ, cells)
        assert np.allclose(bx, nx.ravel()[cells], atol=1e-12) and np.allclose(by, ny.ravel()[cells], atol=1e-12)


def test_normal_codes_of_walls_and_interior():
    g = rasterise(0.05, (-1, -1, 1, 1), rects=[(-0.5, -0.5, 0.5, 0.5)])
    codes = normal_codes(g.occ)
    h, w = g.shape
    iy, ix = g.cell_of(0.0, 0.0)[::-1]
    assert codes[iy, ix] == NO_NORMAL  # inside the block: no ray enters there first
    assert codes[iy, g.cell_of(0.49, 0.0)[0]] == 0  # the east face: normal along x
    assert codes[g.cell_of(0.0, 0.49)[1], ix] == 90  # the north face: along y
    assert codes[g.cell_of(0.49, 0.49)[1], g.cell_of(0.49, 0.49)[0]] == 45  # the corner: diagonal
    assert (codes[~g.occ] == NO_NORMAL).all()


def test_step_map_never_reaches_an_obstacle():
    # every cell's step, from anywhere in the cell, stops short of every occupied cell's square
    # (brute force over all pairs on a small random grid), and is the largest whole step that does
    # by the D - sqrt(2) bound
    rng, g = _random_grid(6, shape=(30, 40), p=0.02)
    q = step_map(g.clearance_map, g.resolution)
    assert (q[g.occ] == OCCUPIED).all() and (q[~g.occ] < OCCUPIED).all()
    oy, ox = np.nonzero(g.occ)
    for iy, ix in zip(*np.nonzero(~g.occ)):
        # nearest point of any occupied square to the farthest corner-reach of this cell
        dx = np.maximum(np.abs(ox - ix) - 1.0, 0.0)  # gaps between the two squares along x, y
        dy = np.maximum(np.abs(oy - iy) - 1.0, 0.0)
        gap = np.sqrt(dx * dx + dy * dy).min()  # least distance from the cell's square to an obstacle's
        d = np.sqrt((ox - ix) ** 2 + (oy - iy) ** 2).min()
        assert q[iy, ix] <= gap + 1e-9 or q[iy, ix] == 0
        assert q[iy, ix] == max(0, min(254, math.floor(d - math.sqrt(2) - 1e-4)))
