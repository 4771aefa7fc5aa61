"""Obstacles the map lacks, learned from the sonar ring: a log-odds occupancy grid with decay.

The grid lies in the map frame. Cell (ix, iy) covers [x0 + ix*c, x0 + (ix+1)*c) x [y0 + iy*c, y0 + (iy+1)*c)
(m), arrays are indexed [iy, ix], as in difnav_cli/sim/grid.py; c is the learned cell size, an integer
multiple k of the map's resolution (k = 1 by default ... see ``OccupancyParams.cell_size``).

Sensor model, per sonar reading r (m) of a 30 deg cone (its axis from difnav_cli/sensing/sonar.py):
  * r >= the sonar's max range (no echo): nothing. A lost echo is mostly specular reflection (a wall met
    more than ~70 deg from its normal sends the sound away, however near it is) or a dropout, so it says
    nothing about the cone: clearing even a short way would erase a learned wall that a glancing sonar
    skims past.
  * r <= ``max_range``: the arc r - c/2 <= d < r + c within the cone (d: a cell centre's distance from the
    transducer) gains ``hit``; the cone d < r - c/2 loses ``miss`` (the echo is the nearest reflector).
  * r > ``max_range``: the cone d < max_range loses ``miss``, nothing is marked (a far arc is 2 m wide
    and far obstacles do not decide the next second's route).
A cell both cleared by one sonar and marked by another in the same ring follows ``overlap``. Log-odds are
clamped to [-clamp, clamp]; cells under the robot's body (``footprint``) are set to at most 0 (free or
unknown: nothing else is where the robot is).

Decay: every learned log-odds decays toward the prior 0 as l(t) = l(t0) * 0.5 ** ((t - t0) / half_life),
exactly, for the whole grid at no cost per cell: the stored value is l / S(t) with S(t) = 0.5 ** ((t -
t_ref) / half_life), so increments are scaled by 1 / S(t) instead of every cell by S(t).

Map walls (``prior_blocked``) are never learned: their cells hold NaN, which no increment, clamp or
comparison changes, so sonar can neither clear nor re-mark them; ``blocked()`` excludes them and
``occupied()`` is the union of both.

Speed: a cone's cells depend only on the transducer's world heading (quantised to 1 deg bins) and its
position inside its cell (2 x 2 sub-cell bins): every cone is tabulated once, sorted by distance, so the
cleared part of a cone is a prefix of its table and the marked arc the slice after it; one update is
~25 numpy calls on the few thousand cells the ring covers (benchmarks/bench_occupancy.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Sequence

import numpy as np

from difnav_cli.config.fields import param
from difnav_cli.errors import DifnavError
from difnav_cli.geometry import Pose
from difnav_cli.params import SonarParams
from difnav_cli.sensing.sonar import N_SONARS, SONAR_POSES

_TAU = 2.0 * math.pi
_N_BINS = 360  # heading bins of the cone tables (1 deg: at 3 m an arc moves by at most 2.6 cm)
_SUB = 2       # sub-cell bins per axis of the transducer's position (a cone moves by at most c/4)
_DQ = 8        # distance steps per cell in the tables' prefix counts
_RENORM = 256.0  # half-lives after which the stored values are rescaled (2^256 is far from overflow)
_SWEEP = 1.0  # s of run time between the checks for obstacles that were cleared or decayed away


@dataclass(frozen=True)
class OccupancyParams:
    """The learned obstacle grid (difnav_cli/navigator/occupancy.py): sonar model, decay, threshold."""

    hit: float = param(0.85, unit="log-odds", gt=0.0,
                       doc="added to each cell of a reading's arc (0.85: p = 0.7 from one echo)")
    miss: float = param(0.4, unit="log-odds", gt=0.0,
                        doc="subtracted from each cell of the cone short of the reading")
    clamp: float = param(3.5, unit="log-odds", gt=0.0,
                         doc="log-odds are kept within [-clamp, clamp] (bounds how long evidence lasts)")
    threshold: float = param(1.2, unit="log-odds", gt=0.0,
                             doc="a cell is a learned obstacle when its log-odds exceed this (1.2: two echoes; "
                                 "must be below clamp)")
    half_life: float = param(30.0, unit="s", ge=0.0,
                             doc="log-odds decay toward the prior 0 with this half-life; 0 = no decay")
    max_range: float = param(3.0, unit="m", gt=0.0,
                             doc="readings beyond this clear the cone up to it and mark nothing")
    cell_size: float = param(0.1, unit="m", ge=0.0,
                             doc="learned cell size, rounded to a multiple of the map's resolution (at least "
                                 "one cell); 0 = the map's resolution")
    cone_deg: float = param(30.0, unit="deg", gt=0.0, le=90.0, doc="full width of each sonar's beam")
    overlap: str = param("clear", choices=("clear", "hit"),
                         doc="a cell cleared by one sonar and marked by another in the same ring: 'clear' "
                             "(the sonar that saw past it wins: keeps doorways open) or 'hit'")
    footprint: float = param(0.2, unit="m", ge=0.0,
                             doc="cells whose centre lies this close to the robot's centre are never obstacles")
    period: float = param(0.0, unit="s", ge=0.0,
                          doc="updates closer than this to the last one are skipped (0.2 = every other cycle)")


@lru_cache(maxsize=8)
def _cone_tables(cell: float, reach_m: float, half_cone: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Cells of every tabulated cone, nearest first.

    Cone (b, sx, sy) has its axis at heading b * 2pi / N_BINS and its apex at ((sx + 0.5) / SUB,
    (sy + 0.5) / SUB) of a cell. Returns (dix, diy, starts, counts): the cell offsets from the apex's
    cell of all cones back to back (int32), each cone's start in them, and counts[cone, q] = the number
    of its cells whose centre is nearer than q * cell / DQ to the apex. A cell belongs to the cone when
    its centre lies within the half-angle of the axis (and within reach_m).
    """
    reach = int(math.ceil(reach_m / cell)) + 2
    span = np.arange(-reach, reach + 1)
    gx, gy = np.meshgrid(span, span)  # [diy, dix] order: gx varies along the row
    gx = gx.ravel()
    gy = gy.ravel()
    n_q = int(math.ceil(reach_m / cell * _DQ)) + 2
    q_edges = np.arange(n_q) * (cell / _DQ)
    per_sub = []
    for sy in range(_SUB):
        for sx in range(_SUB):
            # the patch's cells nearest first, once per apex position: a cone keeps this order
            px = (gx + 0.5 - (sx + 0.5) / _SUB) * cell
            py = (gy + 0.5 - (sy + 0.5) / _SUB) * cell
            d = np.hypot(px, py)
            near = d < reach_m
            order = np.argsort(d[near], kind="stable")
            per_sub.append((gx[near][order], gy[near][order], d[near][order], np.arctan2(py, px)[near][order]))
    dix_all, diy_all, starts, counts = [], [], [], []
    start = 0
    for b in range(_N_BINS):
        axis = _TAU * b / _N_BINS
        for sdx, sdy, sd, sang in per_sub:  # sub-cell bins in (sy, sx) order
            keep = np.abs(np.remainder(sang - axis + math.pi, _TAU) - math.pi) <= half_cone
            dk = sd[keep]
            dix_all.append(sdx[keep])
            diy_all.append(sdy[keep])
            starts.append(start)
            start += len(dk)
            counts.append(np.searchsorted(dk, q_edges, side="left"))
    return (np.concatenate(dix_all).astype(np.int32), np.concatenate(diy_all).astype(np.int32),
            np.array(starts, dtype=np.int64), np.array(counts, dtype=np.int64))


class LearnedGrid:
    """A log-odds occupancy grid of the obstacles the sonar has seen, in the map frame.

    shape (ny, nx), resolution (m) and origin (x0, y0, m): the map's grid; prior_blocked: the map's
    walls, bool [iy, ix] of that shape, or None (no map: the grid is all the robot knows). params:
    OccupancyParams; sonar: SonarParams (the range that means "no echo").

    Outputs are on the map's grid (``shape``), whatever the learned cell size.
    """

    def __init__(self, shape: tuple[int, int], resolution: float, origin: tuple[float, float],
                 params: OccupancyParams | None = None, prior_blocked: np.ndarray | None = None,
                 sonar: SonarParams | None = None):
        p = params if params is not None else OccupancyParams()
        if not p.threshold < p.clamp:
            raise DifnavError(f"occupancy: expected threshold < clamp, but got threshold {p.threshold:g}, "
                              f"clamp {p.clamp:g}", exit_code=1)
        self.params = p
        self.shape = (int(shape[0]), int(shape[1]))
        self.resolution = float(resolution)
        self.origin = (float(origin[0]), float(origin[1]))
        self._no_echo = float((sonar if sonar is not None else SonarParams()).max_range)
        k = max(1, int(round(p.cell_size / self.resolution))) if p.cell_size > 0 else 1
        self.k = k
        #: learned cell size (m)
        self.cell = c = k * self.resolution
        ny, nx = self.shape
        self._ny, self._nx = cny, cnx = -(-ny // k), -(-nx // k)
        reach_m = p.max_range + c + 1e-9
        reach = int(math.ceil(reach_m / c)) + 2
        mount = max(math.hypot(x, y) for x, y, _ in SONAR_POSES)
        # a margin of cells round the grid so that every cone of a robot inside it indexes the array
        self._pad = pad = reach + int(math.ceil(mount / c)) + 4
        self._wp = wp = cnx + 2 * pad
        self._hp = hp = cny + 2 * pad
        if prior_blocked is not None:
            prior = np.asarray(prior_blocked, dtype=bool)
            if prior.shape != self.shape:
                raise ValueError(f"expected prior_blocked of shape {self.shape}, but got {prior.shape}")
            # a learned cell holding any map wall is not learned (NaN): obstacles within a cell of a wall
            # are the wall's, as far as the planner is concerned
            coarse = np.zeros((cny * k, cnx * k), dtype=bool)
            coarse[:ny, :nx] = prior
            coarse = coarse.reshape(cny, k, cnx, k).any(axis=(1, 3))
            # and so is every learned cell touching one: an echo a little short of a wall (range noise)
            # lands in the cell in front of it; learning it only thickens the wall by a cell, and each
            # such cell changed the cost map (26 times in one office run, each a full replan)
            grown = coarse.copy()
            grown[1:, :] |= coarse[:-1, :]
            grown[:-1, :] |= coarse[1:, :]
            grown[:, 1:] |= grown[:, :-1].copy()
            grown[:, :-1] |= grown[:, 1:].copy()
            coarse = grown
            self.prior = prior.copy()
        else:
            coarse = np.zeros((cny, cnx), dtype=bool)
            self.prior = None
        self._prior_coarse = np.zeros((hp, wp), dtype=bool)
        self._prior_coarse[pad:pad + cny, pad:pad + cnx] = coarse
        dix, diy, starts, counts = _cone_tables(c, reach_m, math.radians(p.cone_deg) / 2.0)
        self._flat = (diy.astype(np.int64) * wp + dix).astype(np.int64)
        self._starts = starts
        self._counts = counts
        self._nq = counts.shape[1] - 1
        # per heading bin: each transducer's mount offset (m, world axes) and its axis's bin
        hb = np.arange(_N_BINS)[:, None]
        th = _TAU * hb / _N_BINS
        mx = np.array([s[0] for s in SONAR_POSES])
        my = np.array([s[1] for s in SONAR_POSES])
        self._mdx = (np.cos(th) * mx - np.sin(th) * my).tolist()
        self._mdy = (np.sin(th) * mx + np.cos(th) * my).tolist()
        rel = np.array([int(round(s[2] * _N_BINS / _TAU)) for s in SONAR_POSES])
        self._axis = ((hb + rel[None, :]) % _N_BINS).tolist()
        # footprint: cells whose centre is within `footprint` of the robot's centre, per sub-cell bin
        self._foot = self._footprint_tables(p.footprint)
        self.reset()

    def _footprint_tables(self, radius: float) -> list[np.ndarray]:
        c, wp = self.cell, self._wp
        r = int(math.ceil(radius / c)) + 1
        span = np.arange(-r, r + 1)
        gx, gy = np.meshgrid(span, span)
        out = []
        for sy in range(_SUB):
            for sx in range(_SUB):
                px = (gx + 0.5 - (sx + 0.5) / _SUB) * c
                py = (gy + 0.5 - (sy + 0.5) / _SUB) * c
                keep = np.hypot(px, py) <= radius
                out.append((gy[keep] * wp + gx[keep]).astype(np.int64))
        return out

    def reset(self) -> None:
        """Forget everything learned (start of a run): every cell back to the prior, time 0."""
        self._m = np.where(self._prior_coarse, np.nan, 0.0).ravel()
        self._t = 0.0
        self._t_ref = 0.0
        self._t_upd: float | None = None
        self._inv = 1.0  # 1 / S(t): stored value = log-odds * inv
        self._new: list[np.ndarray] = []
        self._t_sweep = 0.0
        self._swept = np.zeros(self._m.shape, dtype=bool)  # the obstacles at the last sweep
        #: incremented by each update or mark that made cells learned obstacles (at once), and when
        #: cells stopped being obstacles (cleared or decayed; seen by a sweep once a second of run time)
        self.version = 0

    def forget(self) -> None:
        """Forget the learned obstacles and free space (every cell back to the prior), keeping the clock:
        for when learned cells close the only way (a person who stood in a door)."""
        self._m = np.where(self._prior_coarse, np.nan, 0.0).ravel()
        self._new = []
        self._swept[:] = False
        self.version += 1

    # -- time ------------------------------------------------------------------------------------
    def _advance(self, t: float) -> None:
        """Move the grid's clock to t (s; never backwards) and the decay scale with it."""
        if t > self._t:
            self._t = t
        h = self.params.half_life
        if h <= 0.0:
            return
        n = (self._t - self._t_ref) / h
        if n > _RENORM:
            self._m *= 0.5 ** n
            self._t_ref = self._t
            n = 0.0
        self._inv = 2.0 ** n

    # -- sensing ---------------------------------------------------------------------------------
    def update(self, pose: Pose, ranges: Sequence[float], t: float) -> bool:
        """Take one ring of 16 readings (m) at ``pose`` (map frame) and time t (s).

        Returns False when the update was skipped (``period`` not elapsed, or the robot is too far
        outside the grid for its cones to be indexed), True otherwise.
        """
        t = float(t)
        p = self.params
        if self._t_upd is not None and t - self._t_upd < p.period - 1e-9:
            return False
        self._t_upd = t
        self._advance(t)
        inv = self._inv
        c = self.cell
        gx0 = (pose.x - self.origin[0]) / c
        gy0 = (pose.y - self.origin[1]) / c
        pad = self._pad
        if not (-2.0 < gx0 < self._nx + 2.0 and -2.0 < gy0 < self._ny + 2.0):  # NaN: False
            return False
        hb = int(round(pose.theta * (_N_BINS / _TAU))) % _N_BINS
        mdx, mdy, axis = self._mdx[hb], self._mdy[hb], self._axis[hb]
        wp = self._wp
        no_echo = self._no_echo
        rmax = p.max_range
        half = 0.5 * c
        per_q = _DQ / c
        nq = self._nq
        starts, counts, flat = self._starts, self._counts, self._flat
        x0, y0 = self.origin
        clears: list[np.ndarray] = []
        hits: list[np.ndarray] = []
        m = self._m
        explained = self.prior is not None
        for i in range(N_SONARS):
            r = ranges[i]
            if not r < no_echo:  # no echo (or NaN): nothing
                continue
            fx = (pose.x + mdx[i] - x0) / c
            fy = (pose.y + mdy[i] - y0) / c
            ix = math.floor(fx)
            iy = math.floor(fy)
            cone = (axis[i] * _SUB + int((fy - iy) * _SUB)) * _SUB + int((fx - ix) * _SUB)
            base = (iy + pad) * wp + ix + pad
            s = starts[cone]
            cnt = counts[cone]
            near = r - half
            q1 = int((near if near < rmax else rmax) * per_q)
            n1 = cnt[q1 if q1 > 0 else 0] if q1 < nq else cnt[nq]
            if n1:
                clears.append(flat[s:s + n1] + base)
            if r <= rmax:
                q0 = int(near * per_q)
                q2 = int((r + c) * per_q)
                n0 = cnt[q0 if q0 > 0 else 0]
                n2 = cnt[q2 if q2 < nq else nq]
                if n2 > n0:
                    hits.append(flat[s + n0:s + n2] + base)
        m = self._m
        lim = p.clamp * inv
        new = None
        clear = np.concatenate(clears) if clears else None
        if clear is not None:
            cv = m[clear]
            cv -= p.miss * inv
            np.maximum(cv, -lim, out=cv)
        if hits and explained:
            # an echo whose arc holds a map wall is the wall's: marking the rest of the arc would put
            # phantom obstacles inside every corridor seen at a slant (the corridor world's route was
            # cut 2.5 m ahead). One gather for every arc: per-arc calls cost 16 numpy calls a ring.
            sizes = [len(a) for a in hits]
            walls = np.add.reduceat(np.isnan(m[np.concatenate(hits)]), np.cumsum([0] + sizes[:-1]))
            hits = [a for a, w in zip(hits, walls) if not w]
        if hits:
            hit = np.concatenate(hits)
            old = m[hit]
            hv = old + p.hit * inv
            np.minimum(hv, lim, out=hv)
            thr = p.threshold * inv
            crossed = (hv > thr) & ~(old > thr)  # NaN (a map wall) never crosses
            if clear is not None and p.overlap == "hit":
                m[clear] = cv
                m[hit] = hv
            else:
                m[hit] = hv
                if clear is not None:
                    m[clear] = cv
            if crossed.any():
                new = hit[crossed]
        elif clear is not None:
            m[clear] = cv
        # the robot's own cells: nothing else is there
        fx = gx0 - math.floor(gx0)
        fy = gy0 - math.floor(gy0)
        foot = self._foot[int(fy * _SUB) * _SUB + int(fx * _SUB)] + ((math.floor(gy0) + pad) * wp + math.floor(gx0) + pad)
        fv = m[foot]
        np.minimum(fv, 0.0, out=fv)
        m[foot] = fv
        if new is not None:
            self._note_new(new)
        if self._t - self._t_sweep >= _SWEEP:
            self._sweep()
        return True

    def _sweep(self) -> None:
        """Count a change when some cell that was an obstacle at the last sweep is one no longer."""
        self._t_sweep = self._t
        now = self._m > self.params.threshold * self._inv
        if (self._swept & ~now).any():
            self.version += 1
        self._swept = now

    def _note_new(self, cells: np.ndarray) -> None:
        """Record padded flat indices that crossed the threshold, if they still do after this update."""
        cells = cells[self._m[cells] > self.params.threshold * self._inv]
        if cells.size:
            self._new.append(np.unique(cells))
            self.version += 1

    def mark(self, x: float, y: float, r: float, t: float | None = None) -> None:
        """Make the learned cells whose centre lies within r (m) of (x, y) obstacles (log-odds = clamp),
        and always the cell holding (x, y). Map walls stay map walls. t (s): the time, if it moved on."""
        if t is not None:
            self._advance(float(t))
        c = self.cell
        gx = (x - self.origin[0]) / c
        gy = (y - self.origin[1]) / c
        n = int(math.ceil(r / c)) + 1
        ix0, iy0 = math.floor(gx), math.floor(gy)
        span = np.arange(-n, n + 1)
        cx, cy = np.meshgrid(ix0 + span, iy0 + span)
        keep = np.hypot((cx + 0.5 - gx) * c, (cy + 0.5 - gy) * c) <= r
        keep |= (cx == ix0) & (cy == iy0)
        pad = self._pad
        cx, cy = cx[keep] + pad, cy[keep] + pad
        inside = (cx >= 0) & (cx < self._wp) & (cy >= 0) & (cy < self._hp)
        self._set_blocked((cy[inside] * self._wp + cx[inside]).astype(np.int64))

    def mark_points(self, xy: np.ndarray, t: float | None = None) -> None:
        """``mark`` the learned cells holding each point of xy ((n, 2), m)."""
        if t is not None:
            self._advance(float(t))
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        pad, c = self._pad, self.cell
        cx = np.floor((xy[:, 0] - self.origin[0]) / c).astype(np.int64) + pad
        cy = np.floor((xy[:, 1] - self.origin[1]) / c).astype(np.int64) + pad
        inside = (cx >= 0) & (cx < self._wp) & (cy >= 0) & (cy < self._hp)
        self._set_blocked(cy[inside] * self._wp + cx[inside])

    def _set_blocked(self, idx: np.ndarray) -> None:
        m = self._m
        old = m[idx]
        crossed = ~(old > self.params.threshold * self._inv) & ~np.isnan(old)
        m[idx] = np.maximum(old, self.params.clamp * self._inv)  # NaN (a map wall) stays NaN
        if crossed.any():
            self._note_new(idx[crossed])

    # -- reading ---------------------------------------------------------------------------------
    def _coarse(self) -> np.ndarray:
        """The stored values of the learned cells (without the margin), [iy, ix] at the learned size."""
        pad = self._pad
        return self._m.reshape(self._hp, self._wp)[pad:pad + self._ny, pad:pad + self._nx]

    def _to_map(self, a: np.ndarray) -> np.ndarray:
        k = self.k
        if k > 1:
            a = np.repeat(np.repeat(a, k, axis=0), k, axis=1)
        ny, nx = self.shape
        return a[:ny, :nx]

    def log_odds(self) -> np.ndarray:
        """Log-odds of each learned cell at the grid's time, [iy, ix] at the learned cell size (``cell``);
        NaN where a map wall is (not learned)."""
        return self._coarse() / self._inv

    def blocked(self) -> np.ndarray:
        """Learned obstacles on the map's grid, bool [iy, ix]: cells above the threshold. Map walls are
        excluded (they are the map's; see ``occupied``)."""
        learned = self._to_map(self._coarse() > self.params.threshold * self._inv)
        if self.prior is not None:
            learned = learned & ~self.prior
        return learned

    def occupied(self) -> np.ndarray:
        """Everything known blocked on the map's grid: map walls and learned obstacles, bool [iy, ix]."""
        out = self.blocked()
        if self.prior is not None:
            out |= self.prior
        return out

    def take_new_blocked(self) -> np.ndarray:
        """World centres (x, y) in m, shape (n, 2), of the learned cells (size ``cell``) that became
        obstacles since the last call (from echoes or ``mark``), each once; empties the list."""
        if not self._new:
            return np.zeros((0, 2))
        cells = np.unique(np.concatenate(self._new))
        self._new = []
        cells = cells[self._m[cells] > self.params.threshold * self._inv]
        iy, ix = np.divmod(cells, self._wp)
        c = self.cell
        return np.stack([self.origin[0] + (ix - self._pad + 0.5) * c,
                         self.origin[1] + (iy - self._pad + 0.5) * c], axis=1)

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """(ix, iy) of the learned cell holding (x, y) (m); may lie outside the grid."""
        return (math.floor((x - self.origin[0]) / self.cell), math.floor((y - self.origin[1]) / self.cell))
