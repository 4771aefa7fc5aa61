"""Ray casting on an occupancy grid by marching along its distance field (sphere tracing).

The grid's clearance map holds, per cell, the distance D (cells, centre to centre) to the nearest
occupied cell, as ``D res - res/2`` (m; negative in obstacles). From any point p of a free cell c no
obstacle is nearer than ``D - |p - c| - sqrt(2)/2 >= D - sqrt(2)`` cells (an occupied cell's square
reaches sqrt(2)/2 from its centre), so a ray may jump that far without passing one: in open space a
ray crosses metres in a few steps. The march reads that step, floored to whole cells, from a
one-byte ``step_map`` (4 MB for 4 M cells, so that a building's map stays in the cache where the
float clearance map would not). Where it is 0 (within ~2.4 cells of an obstacle) the ray walks the
cells one by one (Amanatides-Woo) until it enters an occupied cell, leaves the grid, or passes
``reach``. The range is the closed-form crossing of the face it enters, computed from the ray's
origin, so it is the exact grid ray cast (``cast_ray_exact``) at any heading whatever path the
march took; nothing depends on direction bins or a precomputed table. Memory: two bytes a cell
(the step map and the surface orientation for specular reflection, ``normal_codes``) besides the
clearance map the collision check keeps anyway.

``march`` is the numpy form of the C loop in ``_ring.c`` (``march()``), operation for operation, so
both give the same bits (tests/test_sim_ring_ext.py); it is the reference, and the path used where
the extension is not built.
"""

from __future__ import annotations

import math

import numpy as np

#: step_map value of an occupied cell; 0 means "take the next cell", 1..254 a safe step of that many cells.
OCCUPIED = 255
#: Safety margin (cells) of every open-space step: covers rounding in the clearance map and in the
#: ray's position (both ~1e-13 cells).
MARCH_MARGIN = 1e-4
#: Safe step (cells) = clearance / res + STEP_BIAS = D - sqrt(2) - MARCH_MARGIN.
STEP_BIAS = 0.5 - math.sqrt(2.0) - MARCH_MARGIN


def step_map(clearance: np.ndarray, resolution: float) -> np.ndarray:
    """One byte a cell: the safe step floor(D - sqrt(2) - MARCH_MARGIN) in cells (0 to 254), OCCUPIED
    in obstacles. clearance: the grid's clearance map (m, negative in obstacles); same shape out."""
    q = clearance * (1.0 / resolution)
    q += STEP_BIAS
    np.floor(q, out=q)
    np.clip(q, 0.0, OCCUPIED - 1, out=q)
    out = q.astype(np.uint8)
    del q
    out[clearance < 0.0] = OCCUPIED
    return out
#: normal_codes value of a cell without a surface orientation (an isolated cell): it always echoes.
NO_NORMAL = 255
#: Surface orientations are stored to this many steps over 180 degrees (1 degree each).
N_ORIENT = 180


def march(steps: np.ndarray, width: int, height: int, reach: float,
          ox: np.ndarray, oy: np.ndarray, ux: np.ndarray, uy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First occupied cell met by each ray o + t u (cells from the grid origin, |u| = 1, t <= reach).

    steps: the grid's ``step_map`` flattened, ``height * width``.
    Returns (t, cell): t (cells) to the face the ray enters (0 where o is in an obstacle; inf where
    no obstacle is met within ``reach`` or the ray leaves the grid first) and the flat index of that
    cell (-1: none).
    """
    ox, oy, ux, uy = (np.asarray(a, dtype=np.float64).ravel() for a in (ox, oy, ux, uy))
    n = ox.size
    t_out = np.full(n, np.inf)
    c_out = np.full(n, -1, dtype=np.int64)
    dw, dh = float(width), float(height)
    idx = np.flatnonzero((ox >= 0.0) & (ox < dw) & (oy >= 0.0) & (oy < dh))
    ix = ox[idx].astype(np.intp)
    iy = oy[idx].astype(np.intp)
    cell = iy * width + ix
    v = steps[cell]
    inside = v == OCCUPIED
    t_out[idx[inside]] = 0.0
    c_out[idx[inside]] = cell[inside]
    keep = ~inside
    idx, ix, iy, v = idx[keep], ix[keep], iy[keep], v[keep]
    Ox, Oy, Ux, Uy = ox[idx], oy[idx], ux[idx], uy[idx]
    xfix, yfix = Ux == 0.0, Uy == 0.0
    sx = np.where(Ux > 0.0, 1, -1)
    sy = np.where(Uy > 0.0, 1, -1)
    bx = np.where(Ux > 0.0, 1.0, 0.0)
    by = np.where(Uy > 0.0, 1.0, 0.0)
    with np.errstate(divide="ignore"):
        rx = 1.0 / Ux
        ry = 1.0 / Uy
    t = np.zeros(idx.size)
    while idx.size:
        sph = v >= 1
        s = v.astype(np.float64)
        gone = np.zeros(idx.size, dtype=bool)  # no hit: beyond reach or off the grid
        # open space: a step that cannot reach any obstacle
        a = np.flatnonzero(sph)
        ta = t[a] + s[a]
        px = Ox[a] + ta * Ux[a]
        py = Oy[a] + ta * Uy[a]
        ok = ~(ta > reach) & (px >= 0.0) & (px < dw) & (py >= 0.0) & (py < dh)
        gone[a[~ok]] = True
        a, ta, px, py = a[ok], ta[ok], px[ok], py[ok]
        t[a] = ta
        ix[a] = px.astype(np.intp)
        iy[a] = py.astype(np.intp)
        # near an obstacle: to the next cell
        b = np.flatnonzero(~sph)
        with np.errstate(invalid="ignore"):
            tx = np.where(xfix[b], np.inf, ((ix[b].astype(np.float64) + bx[b]) - Ox[b]) * rx[b])
            ty = np.where(yfix[b], np.inf, ((iy[b].astype(np.float64) + by[b]) - Oy[b]) * ry[b])
        step_x = tx < ty
        tb = np.where(step_x, tx, ty)
        jx = ix[b] + np.where(step_x, sx[b], 0)
        jy = iy[b] + np.where(step_x, 0, sy[b])
        ok = ~(tb > reach) & (jx >= 0) & (jx < width) & (jy >= 0) & (jy < height)
        gone[b[~ok]] = True
        b = b[ok]
        t[b] = tb[ok]
        ix[b] = jx[ok]
        iy[b] = jy[ok]
        live = np.flatnonzero(~gone)
        cell = iy[live] * width + ix[live]
        v_live = steps[cell]
        hit = v_live == OCCUPIED
        h = live[hit]
        t_out[idx[h]] = t[h]
        c_out[idx[h]] = cell[hit]
        rest = live[~hit]
        idx, ix, iy, v, t = idx[rest], ix[rest], iy[rest], v_live[~hit], t[rest]
        Ox, Oy, Ux, Uy, rx, ry = Ox[rest], Oy[rest], Ux[rest], Uy[rest], rx[rest], ry[rest]
        xfix, yfix, sx, sy, bx, by = xfix[rest], yfix[rest], sx[rest], sy[rest], bx[rest], by[rest]
    return t_out, c_out


def boundary_normals(occ: np.ndarray, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``grid.surface_normals(occ)`` at the flat cell indices ``cells`` only: (nx, ny).

    The same formula, gathered at those cells: memory and time O(len(cells)) beyond a one-byte 3x3
    box sum of the grid, where the full-grid version holds a dozen float arrays of the grid's size
    (over 300 MB on a 4 M-cell map).
    """
    h, w = occ.shape
    p = np.pad(occ, 1).view(np.uint8)
    box = (p[:-2, :-2] + p[:-2, 1:-1] + p[:-2, 2:] + p[1:-1, :-2] + p[1:-1, 1:-1] + p[1:-1, 2:]
           + p[2:, :-2] + p[2:, 1:-1] + p[2:, 2:])  # 3x3 box sum, zero padded, as grid._box3
    cy, cx = np.divmod(np.asarray(cells, dtype=np.intp), w)
    xl, xr = np.maximum(cx - 1, 0), np.minimum(cx + 1, w - 1)  # the edge padding of surface_normals
    yl, yr = np.maximum(cy - 1, 0), np.minimum(cy + 1, h - 1)
    gx = box[cy, xr].astype(np.float64) - box[cy, xl]
    gy = box[yr, cx].astype(np.float64) - box[yl, cx]
    mag = np.hypot(gx, gy)
    big = mag > 1e-9
    safe = np.where(big, mag, 1.0)
    nx = np.where(big, -gx / safe, 0.0)
    ny = np.where(big, -gy / safe, 0.0)
    sxx = np.zeros(len(cy))
    syy = np.zeros(len(cy))
    sxy = np.zeros(len(cy))
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dx == 0 and dy == 0:
                continue
            nb = p[cy + 1 + dy, cx + 1 + dx].astype(np.float64)
            sxx += nb * dx * dx
            syy += nb * dy * dy
            sxy += nb * dx * dy
    major = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)
    use = ~big & ((sxx + syy) > 0)
    nx = np.where(use, -np.sin(major), nx)
    ny = np.where(use, np.cos(major), ny)
    return nx, ny


def normal_codes(occ: np.ndarray) -> np.ndarray:
    """Surface orientation per cell as one byte: k = orientation of the normal in whole degrees
    modulo 180 (``N_ORIENT`` steps), NO_NORMAL where there is none. Only cells a ray can enter
    first get one: occupied cells with a free 4-neighbour on the grid; the rest read NO_NORMAL.
    """
    h, w = occ.shape
    pad = np.pad(occ, 1, constant_values=True)  # off the grid is no free neighbour: no ray comes from there
    free_nb = ~pad[:-2, 1:-1] | ~pad[2:, 1:-1] | ~pad[1:-1, :-2] | ~pad[1:-1, 2:]
    cells = np.flatnonzero(occ & free_nb)
    codes = np.full(h * w, NO_NORMAL, dtype=np.uint8)
    nx, ny = boundary_normals(occ, cells)
    defined = (nx != 0.0) | (ny != 0.0)
    psi = np.mod(np.arctan2(ny, nx), math.pi)
    k = np.rint(psi * (N_ORIENT / math.pi)).astype(np.intp) % N_ORIENT
    codes[cells[defined]] = k[defined]
    return codes.reshape(h, w)


def code_normals() -> np.ndarray:
    """(2, 256) float64: the unit normal (cos row, sin row) of each normal code (NO_NORMAL: 0, 0)."""
    ang = np.arange(256) * (math.pi / N_ORIENT)
    tab = np.stack([np.cos(ang), np.sin(ang)])
    tab[:, N_ORIENT:] = 0.0
    return np.ascontiguousarray(tab)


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
