"""Grid search on a cost map: A* between two cells and Dijkstra's cost-to-go field from one cell.

The graph: cells of a cost array c (float64 [iy, ix], per metre, inf = lethal), 8-connected. A step
from cell a to its neighbour b costs (c[a] + c[b]) * L / 2 with L = res (straight) or res * sqrt(2)
(diagonal): the trapezoid rule for the cost integral along the step, the same both ways, so a
cost-to-go field from the goal equals the A* cost from the start. A diagonal step is allowed only
if both cells it cuts past are non-lethal (no squeezing between two lethal corners).

A* uses the octile distance times the least cell cost, h = c_min * res * (max(dx, dy) + (sqrt(2) - 1)
min(dx, dy)): admissible and consistent, so its route is a Dijkstra optimum.

Determinism: the open set is ordered by (key, cell index), a total order, so any correct priority
queue pops the cells in the same order; a cell's parent changes only on a strict improvement and
neighbours are visited in one fixed order. The C functions of ``_search.c`` run this same algorithm
with the same float operations (built with -ffp-contract=off) and must give the same bits;
tests/test_navigator_search.py holds them to it. The pure-Python functions are the reference and the
fallback where the extension was not built.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

try:  # the compiled search (setup.py builds it when a C compiler is there; same results, ~100x faster)
    from difnav_cli.navigator import _search as _c
except ImportError:  # pragma: no cover - only without a compiler
    _c = None

SQRT2 = math.sqrt(2.0)


def compiled_available() -> bool:
    """True if the C extension ``_search`` was built."""
    return _c is not None


def _use_c(compiled: bool | None) -> bool:
    if compiled and _c is None:
        raise RuntimeError("the compiled search (difnav_cli/navigator/_search.c) was not built")
    return _c is not None if compiled is None else bool(compiled)


def _steps(res: float) -> tuple[float, float]:
    """Half step lengths (m): straight and diagonal."""
    return 0.5 * res, 0.5 * res * SQRT2


def _flat_cost(cost: np.ndarray) -> np.ndarray:
    c = np.ascontiguousarray(cost, dtype=np.float64)
    if c.ndim != 2:
        raise ValueError(f"cost: expected a 2-D array [iy, ix], but got shape {c.shape}")
    return c


def astar(cost: np.ndarray, res: float, start: tuple[int, int], goal: tuple[int, int], c_min: float,
          *, compiled: bool | None = None) -> tuple[list[int], float] | None:
    """Least-cost 8-connected path from cell ``start`` to ``goal`` ((ix, iy) each, both non-lethal).

    cost: float64 [iy, ix] per metre (inf = lethal); res: cell size (m); c_min: a lower bound of the
    finite costs (the heuristic's scale). Returns (flat cell indices iy * w + ix from start to goal,
    total cost in cost * m) or None if the goal cannot be reached. compiled: None = C where built.
    """
    c = _flat_cost(cost)
    h, w = c.shape
    s = start[1] * w + start[0]
    g = goal[1] * w + goal[0]
    hs, hd = _steps(res)
    hw = float(c_min) * res
    if _use_c(compiled):
        return _c.astar(c, w, h, s, g, hs, hd, hw, SQRT2 - 1.0)
    return _astar_py(c.ravel().tolist(), w, h, s, g, hs, hd, hw, SQRT2 - 1.0)


def dijkstra(cost: np.ndarray, res: float, goal: tuple[int, int], *, compiled: bool | None = None,
             cost_range: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Cost-to-go from every cell to cell ``goal`` (ix, iy): (dist float64 [iy, ix] in cost * m, inf
    where unreachable; nxt int64 [iy, ix], the flat index of the next cell toward the goal, -1 at the
    goal and where unreachable). Following ``nxt`` from any reachable cell is a least-cost path.

    The open set is a bucket queue (``bucket_plan``) where the cost range allows it, else the heap.
    cost_range: (a lower bound of the finite costs > 0, an upper bound), if the caller knows them
    (CostMap.cost_range): saves the pass over the grid that finds them.
    """
    c = _flat_cost(cost)
    h, w = c.shape
    g = goal[1] * w + goal[0]
    hs, hd = _steps(res)
    delta, nb = bucket_plan(c, hs, hd, cost_range)
    dist = np.empty(h * w)
    nxt = np.empty(h * w, dtype=np.int64)
    if _use_c(compiled):
        _c.dijkstra(c, w, h, g, hs, hd, delta, nb, dist, nxt)
    else:
        flat = c.ravel().tolist()
        d, n = _dijkstra_buckets_py(flat, w, h, g, hs, hd, delta, nb) if nb else _dijkstra_py(flat, w, h, g, hs, hd)
        dist[:] = d
        nxt[:] = n
    return dist.reshape(h, w), nxt.reshape(h, w)


#: Most buckets of a bucket queue; a cost range that needs more (a huge max/min cost ratio) uses the heap.
MAX_BUCKETS = 4096


def bucket_plan(cost: np.ndarray, hs: float, hd: float,
                cost_range: tuple[float, float] | None = None) -> tuple[float, int]:
    """(delta, nb) of Dijkstra's bucket queue (Dial's algorithm), or (0.0, 0) for the heap.

    Every step costs at least 2 c_min hs; buckets of width delta = c_min hs (half that) mean a step
    always lands at least two buckets on, so a bucket's cells are final when it is emptied, whatever
    the float rounding of cost * (1 / delta); a ring of (largest step) / delta + 3 buckets suffices,
    rounded up to a power of two.
    Dial's queue pops in O(1) where the heap's sift-down costs ~12 mispredicted comparisons a pop:
    on the 512,000-cell building of bench_planner.py the field takes a fraction of the heap's time.
    """
    if cost_range is None:
        finite = cost[np.isfinite(cost)]
        if finite.size == 0:
            return 0.0, 0
        c_min, c_max = float(finite.min()), float(finite.max())
    else:
        c_min, c_max = float(cost_range[0]), float(cost_range[1])
    if not (c_min > 0.0 and math.isfinite(c_max)):
        return 0.0, 0
    delta = c_min * hs
    need = int(2.0 * c_max * hd / delta) + 3
    nb = 1 << (need - 1).bit_length()  # a power of two: the C ring indexes with a mask
    return (delta, nb) if nb <= MAX_BUCKETS else (0.0, 0)


def descend(dist: np.ndarray, nxt: np.ndarray, start: tuple[int, int]) -> list[int] | None:
    """Flat cell indices from ``start`` (ix, iy) to the field's goal by following ``nxt`` (from
    ``dijkstra``); None if the start is unreachable (infinite cost-to-go)."""
    h, w = nxt.shape
    c = start[1] * w + start[0]
    if not math.isfinite(float(dist.ravel()[c])):
        return None
    item = nxt.ravel().item
    path = [c]
    for _ in range(h * w):
        c = item(c)
        if c < 0:
            return path
        path.append(c)
    raise RuntimeError("cycle in the cost-to-go field")  # pragma: no cover - a search bug


# -- the pure-Python reference ------------------------------------------------------------------

def _neighbours(w: int, h: int):
    """(dx, dy, flat offset, diagonal) in the fixed visiting order shared with _search.c."""
    return ((1, 0, 1, False), (-1, 0, -1, False), (0, 1, w, False), (0, -1, -w, False),
            (1, 1, w + 1, True), (-1, 1, w - 1, True), (1, -1, -w + 1, True), (-1, -1, -w - 1, True))


def _astar_py(c: list, w: int, h: int, s: int, g: int, hs: float, hd: float, hw: float, k: float):
    INF = math.inf
    n_cells = w * h
    dist = [INF] * n_cells
    parent = [-1] * n_cells
    closed = bytearray(n_cells)
    gx, gy = g % w, g // w
    nbrs = _neighbours(w, h)

    def heur(n: int) -> float:
        dx = abs(n % w - gx)
        dy = abs(n // w - gy)
        mx, mn = (dx, dy) if dx >= dy else (dy, dx)
        return hw * (mx + k * mn)

    dist[s] = 0.0
    heap = [(heur(s), s)]
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        _, cur = pop(heap)
        if closed[cur]:
            continue
        closed[cur] = 1
        if cur == g:
            break
        d = dist[cur]
        cc = c[cur]
        x, y = cur % w, cur // w
        for dx, dy, off, diag in nbrs:
            nx, ny = x + dx, y + dy
            if nx < 0 or nx >= w or ny < 0 or ny >= h:
                continue
            n = cur + off
            cn = c[n]
            if cn == INF or closed[n]:
                continue
            if diag:
                if c[cur + dx] == INF or c[cur + dy * w] == INF:
                    continue
                nd = d + (cc + cn) * hd
            else:
                nd = d + (cc + cn) * hs
            if nd < dist[n]:
                dist[n] = nd
                parent[n] = cur
                push(heap, (nd + heur(n), n))
    if not closed[g]:
        return None
    path = [g]
    while path[-1] != s:
        path.append(parent[path[-1]])
    path.reverse()
    return path, dist[g]


def _dijkstra_py(c: list, w: int, h: int, g: int, hs: float, hd: float):
    INF = math.inf
    n_cells = w * h
    dist = [INF] * n_cells
    nxt = [-1] * n_cells
    closed = bytearray(n_cells)
    nbrs = _neighbours(w, h)
    dist[g] = 0.0
    heap = [(0.0, g)]
    pop, push = heapq.heappop, heapq.heappush
    while heap:
        d, cur = pop(heap)
        if closed[cur]:
            continue
        closed[cur] = 1
        cc = c[cur]
        x, y = cur % w, cur // w
        for dx, dy, off, diag in nbrs:
            nx, ny = x + dx, y + dy
            if nx < 0 or nx >= w or ny < 0 or ny >= h:
                continue
            n = cur + off
            cn = c[n]
            if cn == INF or closed[n]:
                continue
            if diag:
                if c[cur + dx] == INF or c[cur + dy * w] == INF:
                    continue
                nd = d + (cc + cn) * hd
            else:
                nd = d + (cc + cn) * hs
            if nd < dist[n]:
                dist[n] = nd
                nxt[n] = cur
                push(heap, (nd, n))
    return dist, nxt


def _dijkstra_buckets_py(c: list, w: int, h: int, g: int, hs: float, hd: float, delta: float, nb: int):
    """The bucket-queue Dijkstra of ``bucket_plan`` (the reference for _search.c's run_buckets)."""
    INF = math.inf
    n_cells = w * h
    dist = [INF] * n_cells
    nxt = [-1] * n_cells
    closed = bytearray(n_cells)
    nbrs = _neighbours(w, h)
    inv = 1.0 / delta
    dist[g] = 0.0
    buckets: list[list[int]] = [[] for _ in range(nb)]
    buckets[0].append(g)
    pending = 1
    k = 0
    while pending:
        items = buckets[k % nb]
        buckets[k % nb] = []
        pending -= len(items)
        k += 1
        for cur in items:
            if closed[cur]:
                continue
            closed[cur] = 1
            d = dist[cur]
            cc = c[cur]
            x, y = cur % w, cur // w
            for dx, dy, off, diag in nbrs:
                nx, ny = x + dx, y + dy
                if nx < 0 or nx >= w or ny < 0 or ny >= h:
                    continue
                n = cur + off
                cn = c[n]
                if cn == INF or closed[n]:
                    continue
                if diag:
                    if c[cur + dx] == INF or c[cur + dy * w] == INF:
                        continue
                    nd = d + (cc + cn) * hd
                else:
                    nd = d + (cc + cn) * hs
                if nd < dist[n]:
                    dist[n] = nd
                    nxt[n] = cur
                    buckets[int(nd * inv) % nb].append(n)
                    pending += 1
    return dist, nxt
