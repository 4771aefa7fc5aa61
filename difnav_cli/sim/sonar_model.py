"""Simulated Pioneer sonar ring: 16 cones of rays cast on the grid, with noise (SPEC §2, issue 4).

Each sonar's cone (``cone_deg`` wide, 30 deg by default) is sampled by ``rays`` rays at the centres of
equal sub-cones (5 rays: -12, -6, 0, 6, 12 deg). A ray meeting a surface more than
``specular_deg`` from its normal returns no echo (the sound is reflected away); the reading is the
least range over the rays that echo, clamped to [min_range, max_range]; then Gaussian range noise
(``range_sigma``) and, with probability ``dropout``, a lost reading (max range). All randomness comes
from the numpy Generator passed in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from difnav_cli.config.fields import param

try:  # the clip ufunc itself: np.clip's Python wrapper costs more than the clipping of 16 values
    from numpy._core.umath import clip as _clip
except ImportError:  # numpy < 2
    from numpy.core.umath import clip as _clip
from difnav_cli.geometry import Pose
from difnav_cli.params import SonarParams
from difnav_cli.sensing.sonar import SONAR_POSES
from difnav_cli.sim.raycast import N_NORMALS, ray_table

try:  # the ring read compiled (setup.py builds it when a C compiler is there; same readings, ~1 us a ring)
    from difnav_cli.sim._ring import Ring as _Ring
except ImportError:
    _Ring = None


@dataclass(frozen=True)
class SonarNoise:
    """Sonar model settings of a world (its ``sonar:`` block)."""

    range_sigma: float = param(0.015, unit="m", ge=0.0, doc="standard deviation of the Gaussian range noise")
    dropout: float = param(0.03, unit="1", ge=0.0, le=1.0,
                           doc="probability that a reading is lost (reads max range)")
    specular_deg: float = param(70.0, unit="deg", gt=0.0, le=90.0,
                                doc="a ray meeting a surface beyond this angle from its normal gets no echo "
                                    "(90 = never specular)")
    rays: int = param(5, unit="1", ge=1, le=15, doc="rays sampling each sonar's cone")
    cone_deg: float = param(30.0, unit="deg", ge=0.0, le=90.0, doc="full width of each sonar's beam")


class SonarModel:
    """Reads the 16 sonars at a pose. ``ideal=True``: no noise, no dropouts, no specular loss.

    grid: OccupancyGrid; noise: SonarNoise; rng: numpy Generator (seeded by the caller);
    sonar: SonarParams (range limits). The ray table is built on first use of a grid and cached.
    compiled: use the C ring read (``_ring.c``) where it was built; False, or no extension, runs the
    numpy path, which gives the same readings bit for bit.

    Speed: everything that depends only on the heading (mount positions, ray bins) is tabulated per
    heading bin (the heading is quantised to the table's 1 deg bins anyway; at the 0.26 m mount
    radius that moves a transducer by at most 2 mm), and noise is drawn in blocks, so a read is a
    couple of dozen numpy operations on 80-element arrays; with the C extension (``_ring.c``) it is
    one loop over the same operations.
    """

    _BLOCK = 1024  # rings of noise drawn at once

    def __init__(self, grid, noise: SonarNoise | None = None, rng: np.random.Generator | None = None,
                 sonar: SonarParams | None = None, *, ideal: bool = False, n_bins: int = 360,
                 compiled: bool = True):
        self.grid = grid
        self.noise = noise if noise is not None else SonarNoise()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.params = sonar if sonar is not None else SonarParams()
        self.ideal = bool(ideal)
        tb = ray_table(grid, n_bins=n_bins, max_range=self.params.max_range)
        self.table = tb
        nb = tb.n_bins
        self._nb = nb
        self._per_rad = nb / (2.0 * math.pi)
        self._n = n = len(SONAR_POSES)
        k = self.noise.rays
        self._k = k
        cone = math.radians(self.noise.cone_deg)
        offsets = [cone * ((j + 0.5) / k - 0.5) for j in range(k)]
        # Ray order: ray j of sonar i at index i * k + j, so each cone's minimum is over one contiguous
        # block of k (np.minimum.reduceat on the flat array costs about half a reduction over an axis).
        mx = np.array([SONAR_POSES[i][0] for i in range(n) for _ in offsets])
        my = np.array([SONAR_POSES[i][1] for i in range(n) for _ in offsets])
        rel = np.array([int(round((SONAR_POSES[i][2] + off) * self._per_rad)) for i in range(n) for off in offsets])
        self._starts = np.arange(0, n * k, k)
        hb = np.arange(nb)[:, None]
        th = 2.0 * math.pi * hb / nb
        res = grid.resolution
        # Mount positions in cells, rotated by each heading bin: (nb, 80).
        self._mfx = (np.cos(th) * mx - np.sin(th) * my) / res
        self._mfy = (np.sin(th) * mx + np.cos(th) * my) / res
        bins = (rel[None, :] + hb) % nb
        self._boff = bins * tb.n_cells
        self._b16 = bins * N_NORMALS
        self._bins = bins
        cos_spec = None if (self.ideal or self.noise.specular_deg >= 90.0) else math.cos(math.radians(self.noise.specular_deg))
        self._gx, self._gy, self._gextra = tb.gains(cos_spec)
        self._w = tb.width
        self._ox = grid.origin[0]
        self._oy = grid.origin[1]
        self._inv = 1.0 / res
        self._lo = float(self.params.min_range)
        self._hi = float(self.params.max_range)
        # Keep every sonar origin inside the grid: the robot centre must be this far from the edges.
        reach = max(math.hypot(x, y) for x, y, _ in SONAR_POSES) + 2 * res
        x0, x1, y0, y1 = grid.extent
        self._safe = (x0 + reach, x1 - reach, y0 + reach, y1 - reach)
        self._noise = np.zeros((0, n))
        self._next = 0
        self._ring = self._compiled_ring() if (compiled and _Ring is not None) else None

    def _compiled_ring(self):
        tb = self.table
        mf = np.ascontiguousarray(np.stack([self._mfx, self._mfy], axis=1))
        boff = np.ascontiguousarray(np.stack([self._boff, self._b16], axis=1), dtype=np.int64)
        gains = np.ascontiguousarray(np.stack([self._gx, self._gy, self._gextra]))
        h, w = self.grid.occ.shape
        return _Ring(mf, boff, tb.codes, np.ascontiguousarray(tb.decode_t), np.ascontiguousarray(tb.decode_k, dtype=np.int64),
                     gains, self._nb, self._k, self._n, w, h, self._lo, self._hi)

    @property
    def compiled(self) -> bool:
        """True when reads run through the C extension."""
        return self._ring is not None

    @property
    def n_bins(self) -> int:
        return self._nb

    def _noise_row(self) -> np.ndarray:
        if self._next >= len(self._noise):
            self._noise = self._draw(self._BLOCK)
            self._next = 0
        row = self._noise[self._next]
        self._next += 1
        return row

    def _draw(self, m: int) -> np.ndarray:
        """Additive noise for m rings: Gaussian range noise, +inf where a reading drops out."""
        nz = self.noise
        out = np.zeros((m, self._n))
        if nz.range_sigma > 0.0:
            out += self.rng.normal(0.0, nz.range_sigma, out.shape)
        if nz.dropout > 0.0:
            out[self.rng.random(out.shape) < nz.dropout] = np.inf
        return out

    def rays(self, pose: Pose) -> np.ndarray:
        """Per-ray ranges (m, inf = no echo), shape (rays, 16): ray j of sonar i at [j, i]."""
        hb = int(round(pose.theta * self._per_rad)) % self._nb
        x0, x1, y0, y1 = self._safe
        fx = self._mfx[hb] + (pose.x - self._ox) * self._inv
        fy = self._mfy[hb] + (pose.y - self._oy) * self._inv
        if not (x0 <= pose.x <= x1 and y0 <= pose.y <= y1):
            return self._rays_clipped(fx, fy, hb)
        ix = fx.astype(np.intp)
        iy = fy.astype(np.intp)
        tb = self.table
        code = tb.codes[iy * self._w + ix + self._boff[hb]]
        gi = tb.decode_k[code] + self._b16[hb]
        fx -= ix
        fy -= iy
        t = tb.decode_t[code] + self._gx[gi] * fx + self._gy[gi] * fy + self._gextra[gi]
        return t.reshape(self._n, self._k).T

    def _rays_clipped(self, fx, fy, hb) -> np.ndarray:
        # Near or beyond the grid's edge: origins off the grid see nothing (the world is empty there).
        h, w = self.grid.occ.shape
        inside = (fx >= 0) & (fx < w) & (fy >= 0) & (fy < h)
        t = np.full(fx.shape, np.inf)
        if inside.any():
            tb = self.table
            fxi, fyi = fx[inside], fy[inside]
            ix, iy = fxi.astype(np.intp), fyi.astype(np.intp)
            code = tb.codes[iy * self._w + ix + self._boff[hb][inside]]
            gi = tb.decode_k[code] + self._b16[hb][inside]
            t[inside] = (tb.decode_t[code] + self._gx[gi] * (fxi - ix) + self._gy[gi] * (fyi - iy)
                         + self._gextra[gi])
        return t.reshape(self._n, self._k).T

    def read_list(self, pose: Pose) -> list[float]:
        """``read`` as a list of Python floats (what the control cycle takes; faster than ``read().tolist()``)."""
        ring = self._ring
        if ring is None:
            return self.read(pose).tolist()
        return ring.read(int(round(pose.theta * self._per_rad)) % self._nb, (pose.x - self._ox) * self._inv,
                         (pose.y - self._oy) * self._inv, None if self.ideal else self._noise_row())

    def read(self, pose: Pose) -> np.ndarray:
        """The 16 readings (m) at ``pose``, in sonar order, within [min_range, max_range]."""
        if self._ring is not None:
            return np.array(self.read_list(pose))
        hb = int(round(pose.theta * self._per_rad)) % self._nb
        x0, x1, y0, y1 = self._safe
        if x0 <= pose.x <= x1 and y0 <= pose.y <= y1:
            # rays() inlined: this is the simulation's innermost call, ~30 numpy calls on 80 elements
            # where each call's overhead outweighs its work. So: in-place operations, the table code
            # widened to intp once (a gather with a uint16 index costs about 4x one with intp, and the
            # code indexes two tables), and the same float operations in the same order as rays().
            fx = self._mfx[hb] + (pose.x - self._ox) * self._inv
            fy = self._mfy[hb] + (pose.y - self._oy) * self._inv
            ix = fx.astype(np.intp)
            iy = fy.astype(np.intp)
            fx -= ix  # sub-cell fractions
            fy -= iy
            iy *= self._w  # iy becomes the flat table index iy * width + ix + bin offset
            iy += ix
            iy += self._boff[hb]
            tb = self.table
            code = tb.codes[iy].astype(np.intp)
            gi = tb.decode_k[code]
            gi += self._b16[hb]
            t = tb.decode_t[code]
            g = self._gx[gi]
            g *= fx
            t += g
            g = self._gy[gi]
            g *= fy
            t += g
            t += self._gextra[gi]
            r = np.minimum.reduceat(t, self._starts)
        else:
            r = np.minimum.reduce(self.rays(pose), axis=0)
        if not self.ideal:
            r += self._noise_row()
        return _clip(r, self._lo, self._hi, out=r)

    def read_many(self, poses: np.ndarray) -> np.ndarray:
        """Readings for many poses at once (vectorised): poses (N, 3) [x, y, theta] -> (N, 16), m.

        All sonar origins must lie inside the grid.
        """
        poses = np.asarray(poses, dtype=float)
        hb = np.rint(poses[:, 2] * self._per_rad).astype(np.intp) % self._nb
        fx = self._mfx[hb] + ((poses[:, 0] - self._ox) * self._inv)[:, None]
        fy = self._mfy[hb] + ((poses[:, 1] - self._oy) * self._inv)[:, None]
        ix = fx.astype(np.intp)
        iy = fy.astype(np.intp)
        tb = self.table
        code = tb.codes[iy * self._w + ix + self._boff[hb]].astype(np.intp)  # see read(): faster gathers
        gi = tb.decode_k[code] + self._b16[hb]
        t = tb.decode_t[code] + self._gx[gi] * (fx - ix) + self._gy[gi] * (fy - iy) + self._gextra[gi]
        # each cone's minimum: elementwise over its k rays (strided columns); .min(axis=2) over the
        # short last axis is several times slower
        t = t.reshape(len(poses), self._n, self._k)
        r = t[:, :, 0].copy()
        for j in range(1, self._k):
            np.minimum(r, t[:, :, j], out=r)
        if not self.ideal:
            r += self._draw(len(poses))
        return np.clip(r, self._lo, self._hi)
