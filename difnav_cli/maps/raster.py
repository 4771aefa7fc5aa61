"""Rasterising an ARIA map's geometry onto a boolean grid: thin walls, points and rotated rectangles.

The grid convention is sim/grid.py's: cell (ix, iy) covers [x0 + ix*res, x0 + (ix+1)*res) x
[y0 + iy*res, ...) and ``occ[iy, ix]`` is True where it is an obstacle. All functions edit ``occ`` in
place and clip to it.
"""

from __future__ import annotations

import math
from typing import Iterable, Sequence

import numpy as np

#: Tolerance (in cells) by which a line "touches" a cell: a line through a cell corner marks all four
#: cells around it, so a ray crossing the line exactly at that corner still meets an occupied cell.
_EPS = 1e-6


def mark_segments(occ: np.ndarray, origin: tuple[float, float], res: float, segments: Iterable[Sequence[float]]) -> None:
    """Mark every cell whose closed square the segment (x1, y1, x2, y2 m) touches: a wall one cell
    thick with no gap a ray could pass through at any angle (a conservative supercover)."""
    h, w = occ.shape
    ox, oy = origin
    for x1, y1, x2, y2 in segments:
        # in cell units
        a = ((x1 - ox) / res, (y1 - oy) / res)
        b = ((x2 - ox) / res, (y2 - oy) / res)
        if a[0] > b[0]:
            a, b = b, a
        c0 = max(math.floor(a[0] - _EPS), 0)
        c1 = min(math.floor(b[0] + _EPS), w - 1)
        dx = b[0] - a[0]
        slope = (b[1] - a[1]) / dx if dx > 0 else 0.0
        for c in range(c0, c1 + 1):
            xl = min(max(a[0], float(c)), b[0])
            xr = max(min(b[0], float(c + 1)), xl)
            if dx > 0:
                ya, yb = a[1] + (xl - a[0]) * slope, a[1] + (xr - a[0]) * slope
            else:
                ya, yb = a[1], b[1]
            r0 = max(math.floor(min(ya, yb) - _EPS), 0)
            r1 = min(math.floor(max(ya, yb) + _EPS), h - 1)
            if r1 >= r0:
                occ[r0:r1 + 1, c] = True


def mark_points(occ: np.ndarray, origin: tuple[float, float], res: float, points: np.ndarray) -> None:
    """Mark the cell holding each point (x, y m) of ``points`` (n, 2); points off the grid are skipped."""
    if len(points) == 0:
        return
    h, w = occ.shape
    ix = np.floor((points[:, 0] - origin[0]) / res).astype(np.int64)
    iy = np.floor((points[:, 1] - origin[1]) / res).astype(np.int64)
    ok = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    occ[iy[ok], ix[ok]] = True


def mark_polygon(occ: np.ndarray, origin: tuple[float, float], res: float,
                 corners: Sequence[tuple[float, float]]) -> None:
    """Mark the cells of a convex polygon (corners in m, in order): those whose centre is inside it, and
    those its edges touch (so a box thinner than a cell is not lost)."""
    h, w = occ.shape
    xs = [c[0] for c in corners]
    ys = [c[1] for c in corners]
    i0 = max(math.floor((min(xs) - origin[0]) / res), 0)
    i1 = min(math.ceil((max(xs) - origin[0]) / res), w)
    j0 = max(math.floor((min(ys) - origin[1]) / res), 0)
    j1 = min(math.ceil((max(ys) - origin[1]) / res), h)
    if i1 > i0 and j1 > j0:
        px = origin[0] + (np.arange(i0, i1) + 0.5) * res
        py = origin[1] + (np.arange(j0, j1) + 0.5) * res
        X, Y = np.meshgrid(px, py)
        n = len(corners)
        # The sign of the cross product of each edge with the point: all the same sign inside.
        crosses = [(corners[(k + 1) % n][0] - corners[k][0]) * (Y - corners[k][1])
                   - (corners[(k + 1) % n][1] - corners[k][1]) * (X - corners[k][0]) for k in range(n)]
        inside = np.logical_and.reduce([c >= 0 for c in crosses]) | np.logical_and.reduce([c <= 0 for c in crosses])
        occ[j0:j1, i0:i1] |= inside
    n = len(corners)
    mark_segments(occ, origin, res, [(*corners[k], *corners[(k + 1) % n]) for k in range(n)])
