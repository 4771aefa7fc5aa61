"""Fast ray casting on an occupancy grid: a per-cell, per-angle table of first hits (CDDT idea).

Built once per grid (and cached on it): for every cell and each of ``n_bins`` ray directions, the
offset (dx, dy) in cells to the first occupied cell along the ray. A query is then a table look-up
plus an exact plane intersection: the hit cell's surface normal n (from ``grid.normals``) defines the
obstacle face, and the ray p + t u meets it at

    t = (-sign(n.u) (n . (p - c)) - s) / |n.u|,   s = (|n_x| + |n_y|) res / 2,

with c the hit cell's centre. For a flat wall this is exact from any origin p in the cell, so the
readings do not jump by a cell as the robot moves. |n.u| is also the cosine of the incidence angle
used for specular reflection.

How the table is built in O(cells) per angle: for a direction within 45 deg of +x, every cell lies on
exactly one discrete line {(c, L + round(m c))} (m = slope); along each line the next occupied cell is
a reversed running minimum. Other directions reuse this by flipping / transposing the grid.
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


#: Surface orientations the table distinguishes (normal angle modulo pi, in steps of pi / N_NORMALS).
N_NORMALS = 16
#: Range quantum of the table (m) and the bias that keeps stored corner distances non-negative (m).
RANGE_Q = 0.002
RANGE_BIAS = 0.5
#: Largest stored range code (12 bits); this code also means "no hit".
CODE_MAX = 4095
#: Floor on |n.u| in the sub-cell correction, so a grazing ray cannot throw the range far off.
NU_FLOOR = 0.25


class RayTable:
    """First-hit table of a grid for ``n_bins`` equally spaced directions (bin b = angle 2 pi b / n_bins).

    ``codes[b * n_cells + cell]`` is a uint16: the top 12 bits hold the range (m) from the cell's
    lower-left corner along direction b to the hit surface, as (t + RANGE_BIAS) / RANGE_Q, CODE_MAX
    for no hit; the low 4 bits hold the hit surface's orientation k (normal angle k pi / N_NORMALS).
    From another origin p in the cell, t(p) = t(corner) + g . (p - corner) / res with
    g = -res n / (n . u) (exact for a flat surface). ``decode_t`` and ``decode_k`` turn a code into
    float range (m, bias included) and k with one gather each.
    """

    def __init__(self, grid, n_bins: int = 360, max_range: float = 5.0):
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
        cap = min(int(math.ceil(max_range / res)) + 3, int((CODE_MAX * RANGE_Q - RANGE_BIAS) / res))
        self.cap = cap
        # Quantised normal orientation of each cell.
        nx, ny = grid.normals
        psi = np.mod(np.arctan2(ny, nx), math.pi)
        kcell = (np.rint(psi / (math.pi / N_NORMALS)).astype(np.int32) % N_NORMALS).ravel()
        ang = np.arange(N_NORMALS) * (math.pi / N_NORMALS)
        self.normals = np.stack([np.cos(ang), np.sin(ang)], axis=1)  # (N_NORMALS, 2)
        angles = 2.0 * math.pi * np.arange(self.n_bins) / self.n_bins
        self.dirs = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        codes = np.empty((self.n_bins, self.n_cells), dtype=np.uint16)
        half = self.n_bins // 2
        flat = np.arange(self.n_cells, dtype=np.int32)
        for b in range(half):
            fwd, back = _line_offsets(occ, angles[b], cap)
            for bb, (dx, dy) in ((b, fwd), (b + half, back)):
                codes[bb] = self._encode(dx.ravel(), dy.ravel(), flat, kcell, bb)
        self.codes = codes.ravel()
        code = np.arange(1 << 16)
        tq = code >> 4
        self.decode_t = np.where(tq >= CODE_MAX, np.inf, tq * RANGE_Q)  # biased range (m)
        self.decode_k = (code & (N_NORMALS - 1)).astype(np.int64)

    def _encode(self, dx, dy, flat, kcell, b) -> np.ndarray:
        """Codes of one direction bin b from the hit offsets (dx, dy) of every cell."""
        nohit = dx == NO_HIT
        dxs = np.where(nohit, 0, dx).astype(np.int32)
        dys = np.where(nohit, 0, dy).astype(np.int32)
        hit = flat + dxs
        hit += dys * self.width
        np.clip(hit, 0, self.n_cells - 1, out=hit)
        k = kcell[hit]
        # Plane through the hit cell's face, met from the origin cell's corner q = (-dx-1/2, -dy-1/2):
        #   t = (-sign(n.u) n.q - s) / |n.u| = -(Ax[k] dx + Ay[k] dy) + D[k]   (cells)
        ux, uy = self.dirs[b]
        nx, ny = self.normals[:, 0], self.normals[:, 1]
        nu = nx * ux + ny * uy
        f = -np.sign(nu) / np.maximum(np.abs(nu), 1e-3)
        Ax, Ay = (f * nx).astype(np.float32), (f * ny).astype(np.float32)
        s_k = 0.5 * (np.abs(nx) + np.abs(ny))
        D = (-0.5 * (Ax + Ay) - s_k / np.maximum(np.abs(nu), 1e-3)).astype(np.float32)
        fdx = dxs.astype(np.float32)
        fdy = dys.astype(np.float32)
        t = D[k] - Ax[k] * fdx - Ay[k] * fdy
        # The plane is the hit cell's face; keep within 3 cells of that cell's centre so a bad normal
        # (corner, isolated cell, grazing ray) cannot throw the range far off.
        t_centre = np.float32(ux) * (fdx + 0.5) + np.float32(uy) * (fdy + 0.5)
        np.clip(t, t_centre - 3.0, t_centre + 3.0, out=t)
        t *= np.float32(self.resolution / RANGE_Q)
        t += np.float32(RANGE_BIAS / RANGE_Q)
        np.clip(t, 0, CODE_MAX - 1, out=t)
        tq = np.rint(t).astype(np.uint16)
        tq[nohit] = CODE_MAX
        tq <<= 4
        tq |= k.astype(np.uint16)
        return tq

    @property
    def nbytes(self) -> int:
        return int(self.codes.nbytes + self.decode_t.nbytes + self.decode_k.nbytes)

    def gains(self, cos_specular: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per (bin, orientation) correction gains, flat index b * N_NORMALS + k: (g_x, g_y, extra).

        g = -res n / (n . u) with |n . u| floored at NU_FLOOR; extra = -RANGE_BIAS, or +inf where the
        incidence is beyond the specular limit (|n . u| < cos_specular): that ray gets no echo.
        """
        n = self.normals[None, :, :]
        u = self.dirs[:, None, :]
        nu = (n * u).sum(axis=2)  # (n_bins, N_NORMALS)
        a = np.maximum(np.abs(nu), NU_FLOOR)
        g = -self.resolution * n * (np.sign(nu) / a)[:, :, None]
        g = np.where(np.abs(nu)[:, :, None] < 1e-12, 0.0, g)
        extra = np.full(nu.shape, -RANGE_BIAS)
        if cos_specular is not None:
            extra = np.where(np.abs(nu) < cos_specular, np.inf, extra)
        return g[..., 0].ravel(), g[..., 1].ravel(), extra.ravel()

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
        """|n . u| of the hit surface for table codes ``code`` in direction ``bins``."""
        k = self.decode_k[code]
        u = self.dirs[bins]
        n = self.normals[k]
        return np.abs((n * u).sum(axis=-1))


#: Tables kept across grids with identical occupancy (a world loaded again reuses its table).
_TABLES: "OrderedDict[tuple, RayTable]" = OrderedDict()
#: Bytes of tables kept in _TABLES besides the newest one (peak memory <= 200 MB overall).
CACHE_BYTES = 80_000_000


def ray_table(grid, n_bins: int = 360, max_range: float = 5.0, max_bytes: int = 150_000_000) -> RayTable:
    """A (cached) RayTable of ``grid``; halves ``n_bins`` (down to 90) if it would exceed ``max_bytes``."""
    h, w = grid.occ.shape
    while n_bins > 90 and n_bins * h * w * 2 > max_bytes:
        n_bins //= 2
    digest = hashlib.sha1(np.packbits(grid.occ).tobytes()).hexdigest()
    key = (digest, grid.occ.shape, grid.resolution, grid.origin, int(n_bins), float(max_range))
    table = _TABLES.get(key)
    if table is None:
        table = RayTable(grid, n_bins, max_range)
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
