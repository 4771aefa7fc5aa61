"""Ray table: ranges against closed-form distances to walls, and against an exact grid traversal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from difnav_cli.sim.grid import rasterise
from difnav_cli.sim.raycast import RayTable, cast_ray_exact


@pytest.fixture(scope="module")
def room():
    # free space x in [0, 4], y in [0, 3]; walls 0.1 m thick
    rects = [(-0.1, -0.1, 4.1, 0.0), (-0.1, 3.0, 4.1, 3.1), (-0.1, -0.1, 0.0, 3.1), (4.0, -0.1, 4.1, 3.1)]
    g = rasterise(0.05, (-0.5, -0.5, 4.5, 3.5), rects=rects)
    return g, RayTable(g, n_bins=360, max_range=5.0)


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
    far, every = [], []
    for _ in range(600):
        x, y = rng.uniform(0.3, 3.7), rng.uniform(0.3, 2.7)
        b = int(rng.integers(0, 360))
        phi = 2 * math.pi * b / 360
        want = closed_form_room(x, y, phi)
        if want > 5.0:
            continue
        got = tb.cast(np.array([x]), np.array([y]), np.array([b]))[0]
        hx, hy = x + want * math.cos(phi), y + want * math.sin(phi)
        near_corner = min(abs(hx), abs(hx - 4.0)) < 0.3 and min(abs(hy), abs(hy - 3.0)) < 0.3
        on_x_wall = min(abs(hx), abs(hx - 4.0)) < 1e-6
        cos_inc = abs(math.cos(phi)) if on_x_wall else abs(math.sin(phi))
        every.append(abs(got - want))
        if not near_corner and cos_inc >= 0.5:
            far.append(abs(got - want))
    # Flat walls met within 60 deg of the normal: exact up to the table's 2 mm range quantum. More
    # grazing rays and rays near a corner get a sub-cell correction bounded to a cell.
    assert max(far) < 0.003
    assert np.percentile(every, 95) < 0.01


def test_perpendicular_wall_from_anywhere_in_a_cell(room):
    _, tb = room
    # sub-cell origins: the range follows the origin continuously (no cell-size steps)
    for x in np.linspace(1.0, 1.05, 7):
        got = tb.cast(np.array([x]), np.array([1.5]), np.array([0]))[0]
        assert abs(got - (4.0 - x)) < 0.0015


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
    tb = RayTable(g, n_bins=360, max_range=5.0)
    every, clean = [], []
    while len(clean) < 500:
        x, y = rng.uniform(-3.5, 3.5, 2)
        if g.clearance(x, y) < 0.1:
            continue
        b = int(rng.integers(0, 360))
        phi = 2 * math.pi * b / 360
        c, s = math.cos(phi), math.sin(phi)
        ts = [ray_box(x, y, c, s, r) for r in rects]
        want = min(ts + [math.inf])
        if want > 5.0:
            continue
        err = abs(tb.cast(np.array([x]), np.array([y]), np.array([b]))[0] - want)
        every.append(err)
        # incidence on the face met (closed form), and whether the ray passes close to a corner
        r = rects[int(np.argmin(ts))]
        hx = x + want * c
        cos_inc = abs(c) if min(abs(hx - r[0]), abs(hx - r[2])) < 1e-6 else abs(s)
        if cos_inc > math.cos(math.radians(45)) and not _grazes_a_corner(x, y, c, s, want, rects, tol=0.05):
            clean.append(err)
    # A face met squarely is exact up to the 2 mm range quantum. A discrete line can be up to a cell
    # off the true ray sideways, so a ray passing within a cell of a corner may hit or miss it, and a
    # grazing ray may meet the face a few cells off: those are the outliers.
    assert np.mean(np.array(clean) < 0.003) > 0.98
    assert np.median(every) < 0.002


def test_discs_against_closed_form():
    rng, _, discs = _world(12)
    g = rasterise(0.05, (-4, -4, 4, 4), circles=discs)
    tb = RayTable(g, n_bins=360, max_range=5.0)
    errs = []
    while len(errs) < 400:
        x, y = rng.uniform(-3.5, 3.5, 2)
        if g.clearance(x, y) < 0.1:
            continue
        b = int(rng.integers(0, 360))
        phi = 2 * math.pi * b / 360
        want = min([ray_disc(x, y, math.cos(phi), math.sin(phi), d) for d in discs] + [math.inf])
        if want > 5.0:
            continue
        errs.append(abs(tb.cast(np.array([x]), np.array([y]), np.array([b]))[0] - want))
    # a disc on a 5 cm grid is a staircase: its boundary is within a cell of the true circle
    assert np.median(errs) < 0.03


def test_no_hit_is_infinite():
    g = rasterise(0.05, (0.0, 0.0, 12.0, 1.0), rects=[(11.5, 0.0, 12.0, 1.0)])
    tb = RayTable(g, n_bins=360, max_range=5.0)
    assert tb.cast(np.array([1.0]), np.array([0.5]), np.array([0]))[0] == math.inf
    assert abs(tb.cast(np.array([7.0]), np.array([0.5]), np.array([0]))[0] - 4.5) < 0.002
