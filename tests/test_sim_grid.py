"""Occupancy grid: rasterising, exact EDT against brute force, clearance against hand geometry."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings, strategies as st

from difnav_cli.sim.grid import OccupancyGrid, distance_transform, rasterise, surface_normals


def brute_edt(occ: np.ndarray) -> np.ndarray:
    ys, xs = np.nonzero(occ)
    h, w = occ.shape
    out = np.full(occ.shape, np.inf)
    for iy in range(h):
        for ix in range(w):
            if len(xs):
                out[iy, ix] = np.sqrt(((xs - ix) ** 2 + (ys - iy) ** 2).min())
    return out


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.floats(0.02, 0.4))
def test_edt_equals_brute_force(seed, p):
    rng = np.random.default_rng(seed)
    occ = rng.random((13, 17)) < p
    occ[rng.integers(0, 13), rng.integers(0, 17)] = True
    want = brute_edt(occ)
    assert np.allclose(distance_transform(occ), want)  # the C transform, where built
    assert np.allclose(distance_transform(occ, compiled=False), want)


def test_rect_on_cell_boundaries_is_exact():
    g = rasterise(0.05, (0.0, 0.0, 2.0, 2.0), rects=[(0.5, 0.5, 1.0, 0.6)])
    # 0.5 m x 0.1 m = 10 x 2 cells, no more, no fewer
    assert g.occ.sum() == 20
    assert g.occupied(0.51, 0.51) and g.occupied(0.99, 0.59)
    assert not g.occupied(0.49, 0.55) and not g.occupied(0.75, 0.61)


def test_clearance_in_front_of_a_wall():
    # wall x in [1.0, 1.1]: clearance of (x, 0) for x < 1 is 1 - x (bilinear is exact in front of it)
    g = rasterise(0.05, (-1.0, -1.0, 2.0, 1.0), rects=[(1.0, -1.0, 1.1, 1.0)])
    for x in (0.0, 0.5, 0.73, 0.9, 0.962):
        assert math.isclose(g.clearance(x, 0.013), 1.0 - x, abs_tol=1e-9)
    assert g.clearance(1.05, 0.0) == 0.0  # inside the wall
    assert g.clearance(5.0, 0.0) == 0.0  # off the grid: no place for the robot


def test_clearance_to_a_disc():
    g = rasterise(0.02, (-2.0, -2.0, 2.0, 2.0), circles=[(0.0, 0.0, 0.5)])
    for ang in np.linspace(0.0, 2 * math.pi, 13):
        for d in (0.7, 1.0, 1.3):
            c = g.clearance(d * math.cos(ang), d * math.sin(ang))
            assert abs(c - (d - 0.5)) <= 0.02  # one cell


def test_segment_and_normals():
    g = rasterise(0.05, (-1.0, -1.0, 1.0, 1.0), segments=[(-0.8, -0.8, 0.8, 0.8, 0.1)])
    assert g.occupied(0.0, 0.0) and g.occupied(0.5, 0.5) and not g.occupied(0.5, -0.5)
    nx, ny = surface_normals(g.occ)
    ix, iy = g.cell_of(0.0, 0.0)
    # the normal of a 45 deg wall is (1, -1)/sqrt 2 up to sign
    assert abs(abs(nx[iy, ix] * ny[iy, ix]) - 0.5) < 0.05


def test_thin_wall_normal_from_its_direction():
    occ = np.zeros((9, 9), dtype=bool)
    occ[4, 1:8] = True  # a horizontal wall one cell thick: the gradient vanishes, the scatter does not
    nx, ny = surface_normals(occ)
    assert abs(nx[4, 4]) < 1e-9 and abs(abs(ny[4, 4]) - 1.0) < 1e-9


def test_grid_basics():
    g = OccupancyGrid(0.1, (1.0, 2.0), np.zeros((5, 10), dtype=bool))
    assert g.extent == (1.0, 2.0, 2.0, 2.5)
    assert g.cell_of(1.05, 2.15) == (0, 1)
    assert g.cell_centre(0, 1) == (1.05, 2.15)
    assert not g.inside(0.99, 2.1)
