"""The planning cost map: obstacles inflated by the body radius, a cost that rises near walls (issue 10).

Cells are those of difnav_cli/sim/grid.py: cell (ix, iy) covers [x0 + ix*res, x0 + (ix+1)*res) x
[y0 + iy*res, y0 + (iy+1)*res) (m), arrays are indexed [iy, ix]. Per cell:

    d        clearance (m): distance from the cell centre to the nearest obstacle surface, as
             OccupancyGrid.clearance_map (EDT * res - res/2), capped a little beyond where the cost
             stops changing; outside the grid counts as an obstacle (unknown is not free)
    lethal   d < r_lethal = robot radius + inflation (or the cell is an obstacle): no route enters it
    cost     per metre travelled: 1 + w * t^2 with t = clip((r_lethal + L - d) / L, 0, 1),
             w = wall_weight, L = wall_distance, plus unknown_cost in unknown cells; inf where lethal

The wall term decreases with clearance everywhere inside r_lethal + L, so in a corridor narrower than
2 (r_lethal + L) the cheapest line is the centre line (the corridor controller's line); in wider
spaces a route keeps at least L beyond the lethal band where it can.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from difnav_cli.config.fields import param
from difnav_cli.sim.grid import distance_transform

# Changes are applied tile by tile: a few learned cells scattered over a building cost a few small
# windows, not one window spanning all of them.
_TILE = 48


@dataclass(frozen=True)
class CostMapParams:
    """Cost-map settings (the navigator's ``costmap:`` block)."""

    inflation: float = param(0.05, unit="m", ge=0.0,
                             doc="margin beyond the robot radius: cells with less clearance than radius + "
                                 "inflation are lethal (no route enters them)")
    wall_weight: float = param(8.0, unit="1", ge=0.0,
                               doc="extra cost per metre at the edge of the lethal band (cost 1 + wall_weight "
                                   "there), falling quadratically to 0 at wall_distance beyond it")
    wall_distance: float = param(0.75, unit="m", gt=0.0,
                                 doc="clearance beyond the lethal band at which the wall cost has vanished; "
                                     "corridors narrower than 2 (radius + inflation + wall_distance) are "
                                     "followed along their centre line")
    unknown_cost: float = param(1.0, unit="1", ge=0.0,
                                doc="extra cost per metre in cells marked unknown (never seen)")


class CostMap:
    """Lethal cells and per-metre traversal cost of a grid; see the module docstring for the maths.

    Attributes (arrays [iy, ix], read-only): ``blocked`` (bool, obstacles), ``unknown`` (bool or None),
    ``clearance`` (m, capped at ``clearance_cap``), ``lethal`` (bool), ``cost`` (float64, 1/m, inf where
    lethal). ``version`` grows on every change (planners cache on it); ``min_cost`` is the least finite
    cost (the A* heuristic's scale). Build with ``CostMap.build`` or ``CostMap.from_grid``.
    """

    def __init__(self, resolution: float, origin: tuple[float, float], robot_radius: float,
                 params: CostMapParams, blocked: np.ndarray, unknown: np.ndarray | None):
        if blocked.ndim != 2 or blocked.size == 0:
            raise ValueError(f"blocked: expected a non-empty 2-D array [iy, ix], but got shape {blocked.shape}")
        if unknown is not None and unknown.shape != blocked.shape:
            raise ValueError(f"unknown: expected shape {blocked.shape}, but got {unknown.shape}")
        if not resolution > 0:
            raise ValueError(f"resolution: expected a value > 0, but got {resolution!r}")
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        self.robot_radius = float(robot_radius)
        self.params = params
        self.r_lethal = self.robot_radius + params.inflation
        self.clearance_cap = self.r_lethal + params.wall_distance + self.resolution
        # EDT cap in cells: beyond it neither lethal nor cost changes (the cost is 1 from r_lethal + L on)
        self._cap = int(math.ceil(self.clearance_cap / self.resolution)) + 1
        h, w = blocked.shape
        # one ring of obstacle around the grid: outside the map is no place for the robot
        self._padded = np.ones((h + 2, w + 2), dtype=bool)
        self._padded[1:-1, 1:-1] = blocked
        self._blocked = np.array(blocked, dtype=bool)  # contiguous, for the compiled line of sight
        self._blocked.flags.writeable = False
        self.unknown = None if unknown is None else np.array(unknown, dtype=bool)
        self.clearance = np.empty((h, w))
        self.lethal = np.empty((h, w), dtype=bool)
        self.cost = np.empty((h, w))
        self.version = 0
        self._refresh(0, h, 0, w)
        self.min_cost = self._min_cost()

    # -- construction ----------------------------------------------------------------------------
    @classmethod
    def build(cls, blocked: np.ndarray, resolution: float, origin: tuple[float, float], robot_radius: float,
              params: CostMapParams | None = None, unknown: np.ndarray | None = None) -> "CostMap":
        """Cost map of ``blocked`` (bool [iy, ix]) with cells of ``resolution`` m, lower-left corner at
        ``origin`` (m), for a disc robot of ``robot_radius`` m. ``unknown`` (bool [iy, ix]) marks unseen cells."""
        return cls(resolution, origin, robot_radius, params or CostMapParams(), np.asarray(blocked, dtype=bool),
                   unknown)

    @classmethod
    def from_grid(cls, grid, robot_radius: float, params: CostMapParams | None = None,
                  unknown: np.ndarray | None = None) -> "CostMap":
        """Cost map of an OccupancyGrid (difnav_cli/sim/grid.py)."""
        return cls.build(grid.occ, grid.resolution, grid.origin, robot_radius, params, unknown)

    # -- geometry --------------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, int]:
        """(rows, columns) = (ny, nx)."""
        return self.cost.shape  # type: ignore[return-value]

    @property
    def blocked(self) -> np.ndarray:
        """Obstacle cells, bool [iy, ix] (read-only, C-contiguous)."""
        return self._blocked

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """(ix, iy) of the cell containing (x, y) m (may lie outside the grid)."""
        return (math.floor((x - self.origin[0]) / self.resolution),
                math.floor((y - self.origin[1]) / self.resolution))

    def cell_centre(self, ix: int, iy: int) -> tuple[float, float]:
        """World (x, y) m of the centre of cell (ix, iy)."""
        r = self.resolution
        return (self.origin[0] + (ix + 0.5) * r, self.origin[1] + (iy + 0.5) * r)

    def contains(self, ix: int, iy: int) -> bool:
        h, w = self.cost.shape
        return 0 <= ix < w and 0 <= iy < h

    def lethal_at(self, x: float, y: float) -> bool:
        """True if (x, y) m lies in a lethal cell or outside the grid."""
        ix, iy = self.cell_of(x, y)
        return not self.contains(ix, iy) or bool(self.lethal[iy, ix])

    def clearance_at(self, x: float, y: float) -> float:
        """Clearance (m, capped) of the cell holding (x, y); 0 outside the grid."""
        ix, iy = self.cell_of(x, y)
        return float(self.clearance[iy, ix]) if self.contains(ix, iy) else 0.0

    # -- changes -----------------------------------------------------------------------------------
    def update_blocked(self, blocked: np.ndarray, unknown: np.ndarray | None = None) -> int:
        """Make ``blocked`` (bool [iy, ix], the whole new obstacle mask: map + learned cells) current.

        Only tiles with a changed cell are recomputed, each from the full mask over a window wide
        enough that the capped clearance is exact (a cell's value depends on obstacles within the cap
        only), so the result equals a full ``build`` of the same masks. ``unknown``: the new unknown
        mask, if it changed. Returns the number of cells whose obstacle or unknown flag changed.
        """
        blocked = np.asarray(blocked, dtype=bool)
        if blocked.shape != self.cost.shape:
            raise ValueError(f"blocked: expected shape {self.cost.shape}, but got {blocked.shape}")
        changed = blocked != self._padded[1:-1, 1:-1]
        n = int(np.count_nonzero(changed))
        if n:
            self._padded[1:-1, 1:-1] = blocked
            self._blocked = blocked.copy()
            self._blocked.flags.writeable = False
        touched = changed
        if unknown is not None:
            unknown = np.asarray(unknown, dtype=bool)
            if unknown.shape != self.cost.shape:
                raise ValueError(f"unknown: expected shape {self.cost.shape}, but got {unknown.shape}")
            du = unknown != self.unknown if self.unknown is not None else unknown
            n += int(np.count_nonzero(du & ~changed))
            self.unknown = unknown.copy()
            touched = changed | du
        if not touched.any():
            return 0
        h, w = self.cost.shape
        rows, cols = np.nonzero(touched)
        reach = self._cap + 1
        for ty, tx in set(zip((rows // _TILE).tolist(), (cols // _TILE).tolist())):
            y0, x0 = ty * _TILE, tx * _TILE
            self._refresh(max(0, y0 - reach), min(h, y0 + _TILE + reach),
                          max(0, x0 - reach), min(w, x0 + _TILE + reach))
        self.min_cost = self._min_cost()
        self.version += 1
        return n

    # -- internals ---------------------------------------------------------------------------------
    def _refresh(self, r0: int, r1: int, c0: int, c1: int) -> None:
        """Recompute clearance, lethal and cost of rows r0:r1, columns c0:c1 (grid indices)."""
        h, w = self.cost.shape
        m = self._cap + 1
        # the window in padded indices, grown by the cap so every obstacle that matters is inside
        pr0, pr1 = max(0, r0 + 1 - m), min(h + 2, r1 + 1 + m)
        pc0, pc1 = max(0, c0 + 1 - m), min(w + 2, c1 + 1 + m)
        # the exact transform (the C one where built) clipped at the cap equals the capped numpy one, and
        # costs a tenth as much: 37 tile refreshes took 146 ms of a 56 s office run with the numpy one
        edt = np.minimum(distance_transform(self._padded[pr0:pr1, pc0:pc1]), m)
        edt = edt[r0 + 1 - pr0:r1 + 1 - pr0, c0 + 1 - pc0:c1 + 1 - pc0]
        blk = self._padded[r0 + 1:r1 + 1, c0 + 1:c1 + 1]
        res = self.resolution
        d = np.where(blk, 0.0, np.maximum(edt * res - 0.5 * res, 0.0))
        d = np.minimum(d, self.clearance_cap)
        # the same tolerance as sim/paths.free_space (clearance >= radius - 1e-9 is free)
        lethal = blk | (d < self.r_lethal - 1e-9)
        p = self.params
        t = np.clip((self.r_lethal + p.wall_distance - d) / p.wall_distance, 0.0, 1.0)
        cost = 1.0 + p.wall_weight * (t * t)
        if self.unknown is not None and p.unknown_cost:
            cost = cost + np.where(self.unknown[r0:r1, c0:c1], p.unknown_cost, 0.0)
        self.clearance[r0:r1, c0:c1] = d
        self.lethal[r0:r1, c0:c1] = lethal
        self.cost[r0:r1, c0:c1] = np.where(lethal, np.inf, cost)

    @property
    def cost_range(self) -> tuple[float, float]:
        """(least finite cost, an upper bound of the costs: 1 + wall_weight + unknown_cost), per m."""
        p = self.params
        return self.min_cost, 1.0 + p.wall_weight + (p.unknown_cost if self.unknown is not None else 0.0)

    def _min_cost(self) -> float:
        finite = self.cost[~self.lethal]
        return float(finite.min()) if finite.size else 1.0
