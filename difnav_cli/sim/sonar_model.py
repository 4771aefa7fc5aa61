"""Simulated Pioneer sonar ring: 16 cones of rays cast on the grid, with noise (DESIGN §2, issues 4, 11).

Each sonar's cone (``cone_deg`` wide, 30 deg by default) is sampled by ``rays`` rays at the centres of
equal sub-cones (5 rays: -12, -6, 0, 6, 12 deg). A ray meeting a surface more than
``specular_deg`` from its normal returns no echo (the sound is reflected away); the reading is the
least range over the rays that echo, clamped to [min_range, max_range]; then Gaussian range noise
(``range_sigma``) and, with probability ``dropout``, a lost reading (max range). All randomness comes
from the numpy Generator passed in.

Rays are marched along the grid's distance field (``raycast``): each ray's range is the exact grid
ray cast at its true heading (no direction bins, no table), so memory is the clearance map the
collision check keeps anyway plus two bytes a cell, and setup is the distance transform (O(cells)).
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
from difnav_cli.sim.raycast import MARCH_MARGIN, N_ORIENT, NO_NORMAL, code_normals, march

try:  # the ray march compiled (setup.py builds it when a C compiler is there; the same readings)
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


#: Rays are followed this far (m) beyond max_range, so a surface just beyond it can still read
#: within range once range noise is added (~17 standard deviations of the default noise).
REACH_MARGIN = 0.25


def describe(grid, noise: SonarNoise, sonar: SonarParams | None = None, *, compiled: bool | None = None) -> str:
    """One line saying at what resolution the sonar of ``grid`` is simulated (for logs and ``worlds show``)."""
    params = sonar if sonar is not None else SonarParams()
    if compiled is None:
        compiled = _Ring is not None
    h, w = grid.occ.shape
    return (f"sonar: distance-field ray march on {grid.resolution:g} m cells ({w} x {h} = {w * h:,} cells), "
            f"exact first hit at any heading, {noise.rays} rays per {noise.cone_deg:g} deg cone, "
            f"surface normals to {180 / N_ORIENT:g} deg, rays followed to {params.max_range + REACH_MARGIN:g} m, "
            f"{'C extension' if compiled else 'numpy (extension not built)'}")


def resolution(grid, noise: SonarNoise, sonar: SonarParams | None = None, *, compiled: bool | None = None) -> dict:
    """What ``describe`` says, as fields, the line itself included (the run log's header records these)."""
    params = sonar if sonar is not None else SonarParams()
    h, w = grid.occ.shape
    return {"description": describe(grid, noise, params, compiled=compiled), "method": "distance-field march", "cell_m": grid.resolution, "cells": [w, h],
            "rays_per_cone": noise.rays, "cone_deg": noise.cone_deg, "normal_deg": 180 / N_ORIENT,
            "march_margin_cells": MARCH_MARGIN, "reach_m": params.max_range + REACH_MARGIN,
            "compiled": bool(_Ring is not None if compiled is None else compiled)}


class SonarModel:
    """Reads the 16 sonars at a pose. ``ideal=True``: no noise, no dropouts, no specular loss.

    grid: OccupancyGrid; noise: SonarNoise; rng: numpy Generator (seeded by the caller);
    sonar: SonarParams (range limits). Setup is the grid's clearance map, step map and surface
    orientations (kept on the grid, so later models of the same grid cost nothing).
    compiled: march in C (``_ring.c``) where it was built; False, or no extension, runs the numpy
    path (``raycast.march``), which gives the same readings bit for bit, much more slowly.

    A ray j of sonar i starts at the mount position rotated by the heading and points along the
    mount heading plus its offset in the cone, rotated the same way: both from cos and sin of the
    heading computed once per read, so the C and numpy paths start from the same numbers.
    """

    _BLOCK = 1024  # rings of noise drawn at once

    def __init__(self, grid, noise: SonarNoise | None = None, rng: np.random.Generator | None = None,
                 sonar: SonarParams | None = None, *, ideal: bool = False, compiled: bool = True):
        self.grid = grid
        self.noise = noise if noise is not None else SonarNoise()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.params = sonar if sonar is not None else SonarParams()
        self.ideal = bool(ideal)
        self._n = n = len(SONAR_POSES)
        k = self.noise.rays
        self._k = k
        cone = math.radians(self.noise.cone_deg)
        offsets = [cone * ((j + 0.5) / k - 0.5) for j in range(k)]
        res = grid.resolution
        self._res = res
        # Ray order: ray j of sonar i at index i * k + j, so each cone is one contiguous block of k.
        self._mx = np.array([SONAR_POSES[i][0] / res for i in range(n) for _ in offsets])  # cells, robot frame
        self._my = np.array([SONAR_POSES[i][1] / res for i in range(n) for _ in offsets])
        self._dx = np.array([math.cos(SONAR_POSES[i][2] + off) for i in range(n) for off in offsets])
        self._dy = np.array([math.sin(SONAR_POSES[i][2] + off) for i in range(n) for off in offsets])
        self._starts = np.arange(0, n * k, k)
        self._field = grid.step_map.ravel()
        self._codes = grid.normal_codes.ravel()
        self._ntab = code_normals()
        h, w = grid.occ.shape
        self._w, self._h = w, h
        self._ox, self._oy = grid.origin
        self._inv = 1.0 / res
        self._lo = float(self.params.min_range)
        self._hi = float(self.params.max_range)
        self._reach = (self._hi + REACH_MARGIN) / res  # cells
        self._cos_spec = (-1.0 if (self.ideal or self.noise.specular_deg >= 90.0)
                          else math.cos(math.radians(self.noise.specular_deg)))
        self._noise = np.zeros((0, n))
        self._next = 0
        self._ring = None
        if compiled and _Ring is not None:
            geom = np.ascontiguousarray(np.stack([self._mx, self._my, self._dx, self._dy]))
            self._ring = _Ring(self._field, self._codes, self._ntab, geom, w, h, k, n, res, self._reach,
                               self._lo, self._hi, self._cos_spec)

    @property
    def compiled(self) -> bool:
        """True when reads run through the C extension."""
        return self._ring is not None

    def describe(self) -> str:
        """One line: the resolution this model simulates at (see ``describe``)."""
        return describe(self.grid, self.noise, self.params, compiled=self.compiled)

    def resolution(self) -> dict:
        return resolution(self.grid, self.noise, self.params, compiled=self.compiled)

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

    def _ray_ranges(self, px, py, ct, st) -> np.ndarray:
        """Per-ray ranges (m, inf = no echo) for robot centres (px, py) in cells and heading cos/sin
        (scalars, or (N, 1) columns): shape (80,) or (N, 80). The numpy form of ``cone()`` in _ring.c."""
        ox = px + (ct * self._mx - st * self._my)
        oy = py + (st * self._mx + ct * self._my)
        ux = ct * self._dx - st * self._dy
        uy = st * self._dx + ct * self._dy
        shape = ox.shape
        ux, uy = np.broadcast_to(ux, shape), np.broadcast_to(uy, shape)
        t, cell = march(self._field, self._w, self._h, self._reach, ox, oy, ux, uy)
        t = t * self._res
        if self._cos_spec >= 0.0:
            hit = np.flatnonzero((cell >= 0) & (t > 0.0))
            q = self._codes[cell[hit]]
            u_x, u_y = ux.ravel()[hit], uy.ravel()[hit]
            lost = (q != NO_NORMAL) & (np.abs(self._ntab[0, q] * u_x + self._ntab[1, q] * u_y) < self._cos_spec)
            t[hit[lost]] = np.inf
        return t.reshape(shape)

    def rays(self, pose: Pose) -> np.ndarray:
        """Per-ray ranges (m, inf = no echo), shape (rays, 16): ray j of sonar i at [j, i]."""
        t = self._ray_ranges((pose.x - self._ox) * self._inv, (pose.y - self._oy) * self._inv,
                             math.cos(pose.theta), math.sin(pose.theta))
        return t.reshape(self._n, self._k).T

    def read_list(self, pose: Pose) -> list[float]:
        """``read`` as a list of Python floats (what the control cycle takes; faster than ``read().tolist()``)."""
        ring = self._ring
        if ring is None:
            return self.read(pose).tolist()
        return ring.read((pose.x - self._ox) * self._inv, (pose.y - self._oy) * self._inv,
                         math.cos(pose.theta), math.sin(pose.theta), None if self.ideal else self._noise_row())

    def read(self, pose: Pose) -> np.ndarray:
        """The 16 readings (m) at ``pose``, in sonar order, within [min_range, max_range]."""
        if self._ring is not None:
            return np.array(self.read_list(pose))
        t = self._ray_ranges((pose.x - self._ox) * self._inv, (pose.y - self._oy) * self._inv,
                             math.cos(pose.theta), math.sin(pose.theta))
        r = np.minimum.reduceat(t, self._starts)
        if not self.ideal:
            r += self._noise_row()
        return _clip(r, self._lo, self._hi, out=r)

    def read_many(self, poses: np.ndarray) -> np.ndarray:
        """Readings for many poses at once: poses (N, 3) [x, y, theta] (m, rad) -> (N, 16), m.

        The batched read for localisation: one call, one C loop over every ray. Noise (unless
        ideal) is drawn afresh for the N rings.
        """
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        px = (poses[:, 0] - self._ox) * self._inv
        py = (poses[:, 1] - self._oy) * self._inv
        ct = np.cos(poses[:, 2])
        st = np.sin(poses[:, 2])
        noise = None if self.ideal else self._draw(len(poses))
        if self._ring is not None:
            out = np.empty((len(poses), self._n))
            self._ring.read_many(np.ascontiguousarray(px), np.ascontiguousarray(py), ct, st, noise, out)
            return out
        t = self._ray_ranges(px[:, None], py[:, None], ct[:, None], st[:, None])
        r = np.minimum.reduceat(t, self._starts, axis=1)
        if noise is not None:
            r += noise
        return _clip(r, self._lo, self._hi, out=r)
