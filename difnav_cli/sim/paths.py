"""Shortest collision-free path length for a disc robot on the occupancy grid (worlds check, DESIGN §9).

The free space is the set of cells whose centre is at least ``radius`` from every obstacle (the grid
dilated by the radius through its distance transform). A* over the 8-connected cell graph (steps of
res and sqrt(2) res, octile heuristic: admissible, so the Dijkstra optimum) finds the route; its
corners are then cut by string pulling (a waypoint is dropped while the straight segment that skips
it stays in free space), which removes the 8-connected zigzag (up to 8% too long) and gives the
any-angle length DESIGN §9 quotes (about 15.5 m for the office).
"""

from __future__ import annotations

import heapq
import math

import numpy as np

_SQRT2 = math.sqrt(2.0)


def free_space(grid, radius: float) -> np.ndarray:
    """Bool [iy, ix]: cells whose centre has clearance >= radius (m)."""
    return grid.clearance_map >= radius - 1e-9


def shortest_path(grid, start, goal, radius: float) -> tuple[float, list[tuple[int, int]]] | None:
    """(length m, cells [(ix, iy), ...] from start to goal) or None if no collision-free path exists.

    start, goal: (x, y) in m (a Pose works too). The start and goal cells count as free even if their
    centres are slightly too close to an obstacle; check the points themselves with ``grid.clearance``.
    """
    sx, sy = (start.x, start.y) if hasattr(start, "x") else (float(start[0]), float(start[1]))
    gx, gy = (goal.x, goal.y) if hasattr(goal, "x") else (float(goal[0]), float(goal[1]))
    h, w = grid.occ.shape
    si, sj = grid.cell_of(sx, sy)
    gi, gj = grid.cell_of(gx, gy)
    if not (0 <= si < w and 0 <= sj < h and 0 <= gi < w and 0 <= gj < h):
        return None
    free = free_space(grid, radius).ravel().tolist()
    s, g = sj * w + si, gj * w + gi
    free[s] = free[g] = True
    steps = [(1, 1.0), (-1, 1.0), (w, 1.0), (-w, 1.0),
             (w + 1, _SQRT2), (w - 1, _SQRT2), (-w + 1, _SQRT2), (-w - 1, _SQRT2)]
    dist = {s: 0.0}
    came: dict[int, int] = {}
    done = set()

    def heuristic(c: int) -> float:
        dx, dy = abs(c % w - gi), abs(c // w - gj)
        return max(dx, dy) + (_SQRT2 - 1.0) * min(dx, dy)

    heap = [(heuristic(s), 0.0, s)]
    while heap:
        _, d, c = heapq.heappop(heap)
        if c in done:
            continue
        if c == g:
            break
        done.add(c)
        cx = c % w
        for off, cost in steps:
            n = c + off
            nx = cx + (1 if off in (1, w + 1, -w + 1) else -1 if off in (-1, w - 1, -w - 1) else 0)
            if n < 0 or n >= h * w or nx < 0 or nx >= w or not free[n]:
                continue
            nd = d + cost
            if nd < dist.get(n, math.inf):
                dist[n] = nd
                came[n] = c
                heapq.heappush(heap, (nd + heuristic(n), nd, n))
    if g not in dist:
        return None
    cells = [g]
    while cells[-1] != s:
        cells.append(came[cells[-1]])
    cells.reverse()
    free_arr = np.asarray(free, dtype=bool).reshape(h, w)
    pts = [(sx, sy)] + [grid.cell_centre(c % w, c // w) for c in cells[1:-1]] + [(gx, gy)]
    pts = _string_pull(grid, free_arr, pts)
    length = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts, pts[1:]))
    return length, [(c % w, c // w) for c in cells]


def _visible(grid, free: np.ndarray, a, b) -> bool:
    """True if the segment a-b (m) stays in free cells (sampled every quarter cell)."""
    res = grid.resolution
    n = max(2, int(math.ceil(math.hypot(b[0] - a[0], b[1] - a[1]) / (0.25 * res))) + 1)
    t = np.linspace(0.0, 1.0, n)
    ix = np.floor((a[0] + t * (b[0] - a[0]) - grid.origin[0]) / res).astype(np.intp)
    iy = np.floor((a[1] + t * (b[1] - a[1]) - grid.origin[1]) / res).astype(np.intp)
    h, w = free.shape
    if ix.min() < 0 or iy.min() < 0 or ix.max() >= w or iy.max() >= h:
        return False
    return bool(free[iy, ix].all())


def _string_pull(grid, free: np.ndarray, pts: list) -> list:
    """Greedy any-angle shortcut of a polyline through free space: from each kept point jump to the
    farthest later point still in sight before the first one out of sight."""
    out = [pts[0]]
    i = 0
    n = len(pts)
    while i < n - 1:
        j = i + 1
        while j + 1 < n and _visible(grid, free, pts[i], pts[j + 1]):
            j += 1
        out.append(pts[j])
        i = j
    return out


def shortest_path_length(grid, start, goal, radius: float) -> float | None:
    """Length (m) of the shortest collision-free 8-connected grid path, or None if there is none."""
    found = shortest_path(grid, start, goal, radius)
    return None if found is None else found[0]
