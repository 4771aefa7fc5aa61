"""Fast ray casting on an occupancy grid: a per-cell, per-angle table of first hits (CDDT idea).

Built once per grid (and cached): for every cell and each of ``n_bins`` ray directions, the range
from the cell's corner to the face of the first occupied cell, which face (x or y) it enters, and
that cell's smoothed surface orientation. A query is a table look-up plus a linear sub-cell
correction that is exact for a flat face, so ranges do not jump by a cell as the robot moves.

How the table is built in O(cells) per angle: for a direction within 45 deg of +x, every cell lies on
exactly one discrete line {(c, L + round(m c))} (m = slope); along each line the next occupied cell is
a reversed running minimum (and, for the opposite direction, the previous one a running maximum).
Other directions reuse this by flipping / transposing the grid. A discrete line is up to half a cell
off the true ray, so a ray grazing an obstacle's edge may hit or miss it; flat faces are exact.
"""

from __future__ import annotations

import hashlib
import math
from collections import OrderedDict

import numpy as np

#: Sentinel offset meaning "no obstacle within the table's reach".
NO_HIT = -(1 << 20)


def _line_offsets(occ: np.ndarray, phi: float, cap: int):
    """(dx, dy) in cells from each cell to the first occupied cell along ``phi`` and along ``phi + pi``.

    Both directions walk the same discrete lines, one with a reversed running minimum of the next
    occupied column, the other with a running maximum of the previous one. Returns
    ((dx, dy) forward, (dx, dy) backward), each an int array shaped like ``occ``, NO_HIT where nothing
    is hit within ``cap`` cells.
    """
    c, s = math.cos(phi), math.sin(phi)
    transposed = abs(c) < abs(s)
    A = occ.T if transposed else occ
    along, across = (s, c) if transposed else (c, s)
    flip = along < 0
    if flip:
        A = A[:, ::-1]
    m = across / abs(along)  # rows gained per column, |m| <= 1
    h, w = A.shape
    cols = np.arange(w, dtype=np.int32)
    R = np.floor(m * cols + 0.5).astype(np.int32)
    rmin, rmax = int(R.min()), int(R.max())
    rows = np.arange(-rmax, h - rmin, dtype=np.int32)[:, None] + R[None, :]  # row of line L at column c
    rows = np.where((rows >= 0) & (rows < h), rows, h)  # off-grid -> an always-free padding row
    A_pad = np.vstack([A, np.zeros((1, w), dtype=bool)]).ravel()
    S = A_pad[rows * w + cols[None, :]]
    big = w + cap + 10
    nxt = np.where(S, cols[None, :], big).astype(np.int32)
    nxt = np.minimum.accumulate(nxt[:, ::-1], axis=1)[:, ::-1].ravel()
    prv = np.where(S, cols[None, :], -big).astype(np.int32)
    prv = np.maximum.accumulate(prv, axis=1).ravel()
    # Each cell (r, c) of A sits on line L = r - R[c], i.e. row r - R[c] + rmax of the line arrays.
    at = (np.arange(h, dtype=np.int32)[:, None] - R[None, :] + rmax) * w + cols[None, :]
    out = []
    for arr, sign in ((nxt, 1), (prv, -1)):
        hc = arr[at]
        d_along = hc - cols[None, :]
        nohit = np.abs(d_along) > cap
        hc = np.where(nohit, 0, hc)
        d_across = R[hc] - R[None, :]
        if flip:
            d_along = -d_along
        dx, dy = (d_across, d_along) if transposed else (d_along, d_across)
        dx = np.where(nohit, NO_HIT, dx)
        dy = np.where(nohit, NO_HIT, dy)
        if flip:
            dx, dy = dx[:, ::-1], dy[:, ::-1]
        if transposed:
            dx, dy = dx.T, dy.T
        out.append((dx, dy))
    return out[0], out[1]


#: Low bits of a table code: bit 4 = "near a face end" (the sub-cell correction is bounded there),
#: bit 3 = the face entered (0: a face normal to x, 1: normal to y), bits 0-2 = the smoothed surface
#: orientation for specular reflection (normal angle ks pi / N_SMOOTH, modulo pi).
N_SMOOTH = 8
N_NORMALS = 4 * N_SMOOTH  # distinct low-bit values (the gains table's second index)
LOW_BITS = 5
#: Bias (m) that keeps stored ranges non-negative; the range quantum is set per table from max_range.
RANGE_BIAS = 0.5
#: Largest stored range code (11 bits); this code also means "no hit".
CODE_MAX = 2047
#: Floors on |n.u| in the sub-cell correction. On a face away from its ends the correction is exact
#: for |n.u| >= NU_FLOOR (incidence up to 84 deg). Near a face's end the face the ray enters changes
#: with the origin, and extrapolating along the wrong face would throw the range far off, so there
#: the correction is bounded to about a cell (NU_FLOOR_END).
NU_FLOOR = 0.1
NU_FLOOR_END = 0.5


class RayTable:
    """First-hit table of a grid for ``n_bins`` equally spaced directions (bin b = angle 2 pi b / n_bins).

    ``codes[b * n_cells + cell]`` is a uint16. Its top 11 bits hold the range (m) from the cell's
    centre along direction b to the face of the hit cell the ray enters, as
    (t + RANGE_BIAS) / range_q (CODE_MAX: no hit). Bit 4 flags a hit near the face's end, bit 3 says
    which face (x or y) was entered; bits 0-2 hold the smoothed surface orientation of the hit cell
    (``grid.normals``), used for specular reflection only, so a diagonal wall drawn as a staircase
    still reflects like a diagonal wall.

    From another origin p in the cell, t(p) = t(centre) + g . (p - centre) / res with
    g = -res n / (n . u), n the entered face's normal (|n . u| floored at NU_FLOOR, NU_FLOOR_END near
    a face's end): exact for a flat face, so readings follow the robot continuously instead of
    jumping by cells. ``decode_t`` / ``decode_k`` turn a code into the
    biased float range (m) and its low 4 bits with one gather each.
    """

    def __init__(self, grid, n_bins: int = 360, max_range: float = 5.0, codes: np.ndarray | None = None):
        """Build the table of ``grid``; with ``codes`` (a table built before for the same grid and
        settings, e.g. from the disk cache) take those instead of building them."""
        occ = grid.occ
        h, w = occ.shape
        res = grid.resolution
        if n_bins % 2:
            raise ValueError(f"n_bins must be even, but got {n_bins}")
        self.origin = grid.origin
        self.n_bins = int(n_bins)
        self.width = w
        self.height = h
        self.n_cells = h * w
        self.resolution = res
        self.max_range = float(max_range)
        cap = int(math.ceil(max_range / res)) + 3
        self.cap = cap
        # Range quantum (m): 11 bits cover max range plus margins (2.8 mm for 5 m).
        self.range_q = (max_range + 4 * res + RANGE_BIAS + 0.05) / (CODE_MAX - 1)
        ang = np.arange(N_SMOOTH) * (math.pi / N_SMOOTH)
        self.smooth_normals = np.stack([np.cos(ang), np.sin(ang)], axis=1)  # (N_SMOOTH, 2)
        angles = 2.0 * math.pi * np.arange(self.n_bins) / self.n_bins
        self.dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        if codes is None:
            codes = self._build(grid, angles)
        elif codes.dtype != np.uint16 or codes.shape != (self.n_bins * self.n_cells,):
            raise ValueError(f"codes: expected {self.n_bins * self.n_cells} uint16, got {codes.shape} {codes.dtype}")
        self.codes = codes
        code = np.arange(1 << 16)
        tq = code >> LOW_BITS
        self.decode_t = np.where(tq >= CODE_MAX, np.inf, tq * self.range_q)  # biased range (m)
        self.decode_k = (code & (N_NORMALS - 1)).astype(np.int64)

    def _build(self, grid, angles) -> np.ndarray:
        """The codes of every direction bin and cell (seconds for an office-sized grid)."""
        occ = grid.occ
        h, w = occ.shape
        cap = self.cap
        nx, ny = grid.normals
        psi = np.mod(np.arctan2(ny, nx), math.pi)
        kcell = (np.rint(psi / (math.pi / N_SMOOTH)).astype(np.int32) % N_SMOOTH).ravel()
        # Which faces of each cell have a free neighbour (off-grid counts as free): west, east, south, north.
        pad = np.pad(occ, 1)
        self._open_w = ~pad[1:-1, :-2].ravel()
        self._open_e = ~pad[1:-1, 2:].ravel()
        self._open_s = ~pad[:-2, 1:-1].ravel()
        self._open_n = ~pad[2:, 1:-1].ravel()
        # Distance (cells) from each face cell to its face's end: along y for faces normal to x,
        # along x for faces normal to y (a run of occupied cells whose face is open on that side).
        from difnav_cli.sim.grid import _row_distance_1d

        def along_y(open_side):
            return _row_distance_1d(~(occ & open_side.reshape(h, w)), 30).astype(np.float32).ravel()

        def along_x(open_side):
            return _row_distance_1d(~(occ & open_side.reshape(h, w)).T, 30).T.astype(np.float32).ravel()

        self._end_w, self._end_e = along_y(self._open_w), along_y(self._open_e)
        self._end_s, self._end_n = along_x(self._open_s), along_x(self._open_n)
        codes = np.empty((self.n_bins, self.n_cells), dtype=np.uint16)
        half = self.n_bins // 2
        flat = np.arange(self.n_cells, dtype=np.int32)
        for b in range(half):
            fwd, back = _line_offsets(occ, angles[b], cap)
            for bb, (dx, dy) in ((b, fwd), (b + half, back)):
                codes[bb] = self._encode(dx.ravel(), dy.ravel(), flat, kcell, bb)
        del self._open_w, self._open_e, self._open_s, self._open_n
        del self._end_w, self._end_e, self._end_s, self._end_n
        return codes.ravel()

    def _encode(self, dx, dy, flat, kcell, b) -> np.ndarray:
        """Codes of one direction bin b from the hit offsets (dx, dy) of every cell."""
        nohit = dx == NO_HIT
        dxs = np.where(nohit, 0, dx).astype(np.int32)
        dys = np.where(nohit, 0, dy).astype(np.int32)
        hit = flat + dxs
        hit += dys * self.width
        np.clip(hit, 0, self.n_cells - 1, out=hit)
        ks = kcell[hit]
        ux, uy = (float(v) for v in self.dirs[b])
        fdx = dxs.astype(np.float32)
        fdy = dys.astype(np.float32)
        # Slab entry of the ray from the origin cell's centre into the hit cell, which spans
        # [dx - 1/2, dx + 1/2] x [dy - 1/2, dy + 1/2] (cells): the later of the two near-face crossings.
        big = np.float32(1e9)
        if abs(ux) > 1e-12:
            tx = (fdx + (-0.5 if ux > 0 else 0.5)) * np.float32(1.0 / ux)
        else:
            tx = np.full(fdx.shape, -big, dtype=np.float32)
        if abs(uy) > 1e-12:
            ty = (fdy + (-0.5 if uy > 0 else 0.5)) * np.float32(1.0 / uy)
        else:
            ty = np.full(fdy.shape, -big, dtype=np.float32)
        # Only a face with a free cell in front of it can be entered: a discrete line that lands one
        # cell off inside a wall must not report the wall's internal face.
        ex_x = self._open_w if ux > 0 else self._open_e
        ex_y = self._open_s if uy > 0 else self._open_n
        ox_, oy_ = ex_x[hit], ex_y[hit]
        face_y = np.where(ox_ == oy_, ty > tx, oy_)
        t = np.where(face_y, ty, tx)
        # The discrete line may have found a cell of the same face a few cells from where this ray
        # meets the face (more so at grazing incidence): allow 1 + 1.5 / |n.u| cells (at most 8)
        # around the hit cell's centre, and no more.
        lim_x = min(1.0 + 1.5 / max(abs(ux), 1e-3), 8.0)
        lim_y = min(1.0 + 1.5 / max(abs(uy), 1e-3), 8.0)
        lim = np.where(face_y, np.float32(lim_y), np.float32(lim_x))
        t_centre = np.float32(ux) * fdx + np.float32(uy) * fdy
        np.clip(t, t_centre - lim, t_centre + lim, out=t)
        # Near the entered face's end? Origins across the cell meet the face's plane up to about
        # 0.71 (1 + tan(incidence)) cells apart along it; closer to the end than that (plus a cell),
        # the correction is bounded.
        end_x = (self._end_w if ux > 0 else self._end_e)[hit]
        end_y = (self._end_s if uy > 0 else self._end_n)[hit]
        reach = []
        for c in (ux, uy):
            a = max(abs(c), 1e-3)
            reach.append(0.71 * (1.0 + math.sqrt(max(1.0 - a * a, 0.0)) / a) + 1.0)
        near_end = np.where(face_y, end_y < reach[1], end_x < reach[0])
        q = self.range_q
        t *= np.float32(self.resolution / q)
        t += np.float32(RANGE_BIAS / q)
        np.clip(t, 0, CODE_MAX - 1, out=t)
        tq = np.rint(t).astype(np.uint16)
        tq[nohit] = CODE_MAX
        tq <<= LOW_BITS
        tq |= ks.astype(np.uint16)
        tq |= face_y.astype(np.uint16) << 3
        tq |= near_end.astype(np.uint16) << 4
        return tq

    @property
    def nbytes(self) -> int:
        return int(self.codes.nbytes + self.decode_t.nbytes + self.decode_k.nbytes)

    def gains(self, cos_specular: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per (bin, low bits) correction gains, flat index b * N_NORMALS + k: (g_x, g_y, extra).

        g = -res n / (n . u) for the entered face's normal n, |n . u| floored at NU_FLOOR;
        extra = -RANGE_BIAS, or +inf where the smoothed surface orientation meets the ray beyond the
        specular limit (|n_s . u| < cos_specular): that ray gets no echo.
        """
        ux, uy = self.dirs[:, 0:1], self.dirs[:, 1:2]  # (n_bins, 1)
        k = np.arange(N_NORMALS)[None, :]
        face_y = ((k >> 3) & 1) == 1
        floor = np.where((k >> 4) == 1, NU_FLOOR_END, NU_FLOOR)
        nu = np.where(face_y, uy, ux)  # n = (1, 0) or (0, 1)
        a = np.sign(nu) * np.maximum(np.abs(nu), floor)
        a = np.where(a == 0, floor, a)
        gx = np.where(face_y, 0.0, -self.resolution / a)
        gy = np.where(face_y, -self.resolution / a, 0.0)
        # stored ranges are from the cell centre: t(p) = t_c + g . (f - 1/2), f = fractional cell position
        extra = -RANGE_BIAS - 0.5 * (gx + gy)
        if cos_specular is not None:
            sn = self.smooth_normals[k & (N_SMOOTH - 1)]  # (1, 16, 2)
            cos_inc = np.abs(sn[..., 0] * ux + sn[..., 1] * uy)
            extra = np.where(cos_inc < cos_specular, np.inf, extra)
        return gx.ravel(), gy.ravel(), extra.ravel()

    def cast(self, ox, oy, bins, cos_specular: float | None = None) -> np.ndarray:
        """Ranges (m, inf = no hit or specular loss) of rays from (ox, oy) in direction ``bins``.

        ox, oy: float arrays (m) of origins inside the grid; bins: int array in [0, n_bins).
        """
        gxs, gys, extra = self.gains(cos_specular)
        fx = (np.asarray(ox, dtype=float) - self.origin[0]) / self.resolution
        fy = (np.asarray(oy, dtype=float) - self.origin[1]) / self.resolution
        ix = fx.astype(np.int64)
        iy = fy.astype(np.int64)
        bins = np.asarray(bins, dtype=np.int64)
        code = self.codes[bins * self.n_cells + iy * self.width + ix]
        gi = bins * N_NORMALS + self.decode_k[code]
        t = self.decode_t[code] + gxs[gi] * (fx - ix) + gys[gi] * (fy - iy) + extra[gi]
        return np.maximum(t, 0.0)

    def incidence_cos(self, bins, code) -> np.ndarray:
        """|n_s . u| of the hit surface's smoothed orientation for table codes ``code`` in ``bins``."""
        n = self.smooth_normals[self.decode_k[code] & (N_SMOOTH - 1)]
        u = self.dirs[bins]
        return np.abs((n * u).sum(axis=-1))


#: Tables kept across grids with identical occupancy (a world loaded again reuses its table).
_TABLES: "OrderedDict[tuple, RayTable]" = OrderedDict()
#: Bytes of tables kept in _TABLES besides the newest one (peak memory <= 200 MB overall).
CACHE_BYTES = 40_000_000


def ray_table(grid, n_bins: int = 360, max_range: float = 5.0, max_bytes: int = 150_000_000) -> RayTable:
    """A (cached) RayTable of ``grid``; halves ``n_bins`` (down to 90) if it would exceed ``max_bytes``.

    Kept in this process (``_TABLES``) and on disk (``table_cache``: built once per machine).
    """
    h, w = grid.occ.shape
    while n_bins > 90 and n_bins * h * w * 2 > max_bytes:
        n_bins //= 2
    digest = hashlib.sha1(np.packbits(grid.occ).tobytes()).hexdigest()
    key = (digest, grid.occ.shape, grid.resolution, grid.origin, int(n_bins), float(max_range))
    table = _TABLES.get(key)
    if table is None:
        from difnav_cli.sim import table_cache

        disk_key = table_cache.table_key(grid, n_bins, max_range)
        codes = table_cache.load(disk_key, int(n_bins) * h * w)
        table = RayTable(grid, n_bins, max_range, codes=codes)
        if codes is None:
            table_cache.store(disk_key, table.codes)
    else:
        _TABLES.move_to_end(key)
    _TABLES[key] = table
    total = sum(t.nbytes for t in _TABLES.values()) - table.nbytes
    while total > CACHE_BYTES and len(_TABLES) > 1:
        _, old = _TABLES.popitem(last=False)
        total -= old.nbytes
    return table


def cast_ray_exact(grid, x: float, y: float, angle: float, max_range: float = 50.0) -> float:
    """Reference ray cast (slow, exact on the grid): distance (m) from (x, y) along ``angle`` to the
    first occupied cell's boundary (Amanatides-Woo traversal); inf if none within ``max_range``."""
    res = grid.resolution
    h, w = grid.occ.shape
    fx = (x - grid.origin[0]) / res
    fy = (y - grid.origin[1]) / res
    ix, iy = math.floor(fx), math.floor(fy)
    ux, uy = math.cos(angle), math.sin(angle)
    step_x = 1 if ux > 0 else -1
    step_y = 1 if uy > 0 else -1
    t_dx = abs(1.0 / ux) if ux != 0 else math.inf
    t_dy = abs(1.0 / uy) if uy != 0 else math.inf
    t_x = ((ix + 1 - fx) if ux > 0 else (fx - ix)) * t_dx if ux != 0 else math.inf
    t_y = ((iy + 1 - fy) if uy > 0 else (fy - iy)) * t_dy if uy != 0 else math.inf
    t = 0.0
    limit = max_range / res
    while t <= limit:
        if not (0 <= ix < w and 0 <= iy < h):
            return math.inf
        if grid.occ[iy, ix]:
            return t * res
        if t_x < t_y:
            t, ix, t_x = t_x, ix + step_x, t_x + t_dx
        else:
            t, iy, t_y = t_y, iy + step_y, t_y + t_dy
    return math.inf
