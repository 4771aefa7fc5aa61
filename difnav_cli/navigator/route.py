"""Following a route: projection, length left, the carrot (moving sub-goal) and line of sight (issue 10).

Pure functions of a Route (planners.py: points (n, 2) m, cumulative arc length s) and a CostMap.
``s`` is arc length along the route (m) from its start.
"""

from __future__ import annotations

import math

import numpy as np

from difnav_cli.navigator.costmap import CostMap
from difnav_cli.navigator.planners import Route


def project(route: Route, xy, s_min: float = 0.0, s_max: float = math.inf) -> tuple[float, float]:
    """(s, d): the arc length (m) of the route point nearest to ``xy`` and its distance (m).

    Only the part of the route with s in [s_min, s_max] is searched: a navigator that passes a window
    around its last s (say [s - 1, s + 3]) cannot jump to a later stretch of a route that doubles back
    past the robot. Ties go to the smaller s.
    """
    p = route.points
    s = route.s
    x, y = float(xy[0]), float(xy[1])
    a = p[:-1]
    ab = p[1:] - a
    L2 = np.einsum("ij,ij->i", ab, ab)
    t = np.where(L2 > 0, ((x - a[:, 0]) * ab[:, 0] + (y - a[:, 1]) * ab[:, 1]) / np.where(L2 > 0, L2, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    sp = s[:-1] + t * (s[1:] - s[:-1])
    lo, hi = max(0.0, s_min), min(route.length, s_max)
    if lo > hi:
        lo = hi = min(max(s_min, 0.0), route.length)
    # clamp each segment's foot point into the window, then take the nearest
    sp = np.clip(sp, np.maximum(s[:-1], lo), np.minimum(s[1:], hi))
    ok = (s[1:] >= lo) & (s[:-1] <= hi)
    seg_len = s[1:] - s[:-1]
    tt = np.where(seg_len > 0, (sp - s[:-1]) / np.where(seg_len > 0, seg_len, 1.0), 0.0)
    fx = a[:, 0] + tt * ab[:, 0]
    fy = a[:, 1] + tt * ab[:, 1]
    d2 = np.where(ok, (fx - x) ** 2 + (fy - y) ** 2, np.inf)
    i = int(np.argmin(d2))
    return float(sp[i]), math.sqrt(float(d2[i]))


def point_at(route: Route, s: float) -> tuple[float, float]:
    """The route point at arc length ``s`` (m), clamped to the route's ends."""
    s = min(max(float(s), 0.0), route.length)
    i = int(np.searchsorted(route.s, s, side="right")) - 1
    i = min(max(i, 0), len(route.s) - 2)
    s0, s1 = route.s[i], route.s[i + 1]
    t = (s - s0) / (s1 - s0) if s1 > s0 else 0.0
    a, b = route.points[i], route.points[i + 1]
    return (float(a[0] + t * (b[0] - a[0])), float(a[1] + t * (b[1] - a[1])))


def remaining(route: Route, s: float) -> float:
    """Route length left (m) from arc length ``s`` to the goal."""
    return route.length - min(max(float(s), 0.0), route.length)


def _cells_on(costmap: CostMap, a, b) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(ix, iy, inside, t) of every cell the segment a-b (m) passes through, in order from a; t is the
    parameter (0 at a, 1 at b) where the segment enters the cell. Exact: the segment is cut at every
    grid line it crosses and each piece's midpoint names its cell."""
    r = costmap.resolution
    ox, oy = costmap.origin
    ax, ay, bx, by = float(a[0]), float(a[1]), float(b[0]), float(b[1])
    cuts = [np.zeros(1), np.ones(1)]
    for p0, p1, o in ((ax, bx, ox), (ay, by, oy)):
        if p1 != p0:
            k0, k1 = sorted(((p0 - o) / r, (p1 - o) / r))
            lines = o + r * np.arange(math.floor(k0) + 1, math.ceil(k1))
            cuts.append((lines - p0) / (p1 - p0))
    t = np.sort(np.concatenate(cuts))  # a repeated cut gives a zero-length piece: its cell is touched
    mid = 0.5 * (t[:-1] + t[1:]) if len(t) > 1 else t
    ix = np.floor((ax + mid * (bx - ax) - ox) / r).astype(np.intp)
    iy = np.floor((ay + mid * (by - ay) - oy) / r).astype(np.intp)
    h, w = costmap.shape
    inside = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    return np.clip(ix, 0, w - 1), np.clip(iy, 0, h - 1), inside, t[:len(mid)]


def line_of_sight(costmap: CostMap, a, b, *, leaving: bool = False) -> bool:
    """True if the segment a-b (m) passes through no lethal cell (every cell it touches, exactly;
    outside the grid is lethal).

    leaving=True: a may lie in the lethal band (the robot close to a wall); the segment may run through
    lethal cells from a until it first reaches a free cell, within 1.5 (radius + inflation) + one cell
    of a (the way out, not a slide along the wall), never through an obstacle cell, and never into the
    lethal band again after that.
    """
    ix, iy, inside, t = _cells_on(costmap, a, b)
    bad = costmap.lethal[iy, ix] | ~inside
    if not leaving:
        return not bool(bad.any())
    if (costmap.blocked[iy, ix] & inside).any() or not inside.all():
        return False
    free = np.flatnonzero(~bad)
    if free.size == 0:
        return False
    # the way out of the band must be short (about its width): not a slide along the wall inside it
    length = math.hypot(float(b[0]) - float(a[0]), float(b[1]) - float(a[1]))
    if t[free[0]] * length > 1.5 * costmap.r_lethal + costmap.resolution:
        return False
    return not bool(bad[free[0]:].any())


def carrot(route: Route, s: float, lookahead: float, costmap: CostMap, xy) -> tuple[float, float]:
    """The sub-goal (m): the route point ``lookahead`` m beyond arc length ``s`` (the robot's
    projection), pulled back toward s until the robot at ``xy`` sees it on the lethal grid (never
    behind a wall or across the inflation band: ``line_of_sight(..., leaving=True)``); the goal itself
    once it is within ``lookahead``. If the route point at s is out of sight too, that point.

    The pull-back is a bisection to half a cell between the last point seen and the first not seen
    (sight along a route is lost once, at a corner, in all but contrived cases); whatever it returns
    other than the fallback has been checked in sight.
    """
    half = 0.5 * costmap.resolution
    s = min(max(float(s), 0.0), route.length)
    far = min(s + max(float(lookahead), 0.0), route.length)
    p = (float(route.points[-1][0]), float(route.points[-1][1])) if far >= route.length else point_at(route, far)
    if line_of_sight(costmap, xy, p, leaving=True):
        return p
    lo, hi = s, far
    best = point_at(route, s)
    if not line_of_sight(costmap, xy, best, leaving=True):
        return best
    while hi - lo > half:
        mid = 0.5 * (lo + hi)
        q = point_at(route, mid)
        if line_of_sight(costmap, xy, q, leaving=True):
            lo, best = mid, q
        else:
            hi = mid
    return best


def blocked_ahead(route: Route, costmap: CostMap, s: float = 0.0) -> bool:
    """True if a lethal cell now cuts the route beyond arc length ``s`` (m): a learned obstacle (or a
    changed map) blocks it and the navigator should replan. Sampled every quarter cell along the
    route; a route that starts in the lethal band (an escape) is not blocked by that first stretch."""
    r = costmap.resolution
    s = min(max(float(s), 0.0), route.length)
    ss = np.append(np.arange(s, route.length, 0.25 * r), route.length)
    x = np.interp(ss, route.s, route.points[:, 0])
    y = np.interp(ss, route.s, route.points[:, 1])
    ix = np.floor((x - costmap.origin[0]) / r).astype(np.intp)
    iy = np.floor((y - costmap.origin[1]) / r).astype(np.intp)
    h, w = costmap.shape
    inside = (ix >= 0) & (ix < w) & (iy >= 0) & (iy < h)
    bad = ~inside
    bad[inside] = costmap.lethal[iy[inside], ix[inside]]
    free = np.flatnonzero(~bad)
    if free.size == 0:
        return True
    return bool(bad[free[0]:].any())
