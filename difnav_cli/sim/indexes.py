"""The paper's performance indexes (Table 3, after Pirjanian 2000; DESIGN §7).

Computed from samples k = 0..N taken every control period: pose (m, rad), the sonar ranges used
(m) and, in simulation, the true clearance between the robot body and the nearest obstacle (m).
"""

from __future__ import annotations

import math
import operator
from dataclasses import dataclass, asdict
from typing import Iterable, Sequence

from difnav_cli.geometry import wrap_angle

#: The sonars the paper's robot used (DESIGN §2): the eight front ones and the two rear side ones.
USED_SONARS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 15)

#: Table 3 of the paper: obtained value and ideal value of each index.
PAPER_TABLE3 = {
    "safety_mm": (212.0, 500.0),
    "average_velocity_mm_s": (273.0, 300.0),
    "smoothness_deg": (0.86, 0.0),
    "distance_m": (16.91, 17.00),
    "time_s": (57.3, 56.7),
}


@dataclass(frozen=True)
class Indexes:
    """Table 3 indexes of one run.

    safety_mm: least sonar reading along the path (mm); clearance_mm: least true distance from the body
    to an obstacle (mm, simulation only, else None); average_velocity_mm_s: distance / time (mm/s);
    smoothness_deg: mean |wrap(theta_k - theta_{k-1})| per sample (deg); distance_m; time_s.
    """

    safety_mm: float
    average_velocity_mm_s: float
    smoothness_deg: float
    distance_m: float
    time_s: float
    clearance_mm: float | None = None
    samples: int = 0

    def as_dict(self) -> dict:
        return asdict(self)


class IndexAccumulator:
    """Accumulates the indexes sample by sample, so a run interrupted at any point still has them."""

    def __init__(self, used_sonars: Sequence[int] = USED_SONARS):
        self.used = tuple(used_sonars)
        # added every control period: itemgetter picks the used sonars in one C call (a generator
        # expression over them costs several times as much); it returns a bare value for one index
        self._pick = operator.itemgetter(*self.used) if len(self.used) > 1 else (lambda r: [r[i] for i in self.used])
        self.n = 0
        self.distance = 0.0
        self.turn = 0.0
        self.least_range = math.inf
        self.least_clearance = math.inf
        self.t0 = None
        self.t = 0.0
        self._last = None

    def add(self, t: float, x: float, y: float, theta: float, ranges: Sequence[float] | None = None,
            clearance: float | None = None) -> None:
        """Add sample k at time t (s), pose (m, m, rad), sonar ranges (m) and body clearance (m)."""
        if self._last is None:
            self.t0 = t
        else:
            lx, ly, lth = self._last
            self.distance += math.hypot(x - lx, y - ly)
            self.turn += abs(wrap_angle(theta - lth))
        self._last = (x, y, theta)
        self.t = t
        self.n += 1
        if ranges is not None:
            least = min(self._pick(ranges))
            if least < self.least_range:
                self.least_range = least
        if clearance is not None and clearance < self.least_clearance:
            self.least_clearance = clearance

    def result(self) -> Indexes:
        elapsed = (self.t - self.t0) if self.t0 is not None else 0.0
        steps = max(self.n - 1, 0)
        return Indexes(
            safety_mm=self.least_range * 1000.0 if math.isfinite(self.least_range) else float("nan"),
            average_velocity_mm_s=(self.distance / elapsed * 1000.0) if elapsed > 0 else 0.0,
            smoothness_deg=math.degrees(self.turn / steps) if steps else 0.0,
            distance_m=self.distance,
            time_s=elapsed,
            clearance_mm=self.least_clearance * 1000.0 if math.isfinite(self.least_clearance) else None,
            samples=self.n,
        )


def compute_indexes(samples: Iterable[tuple], used_sonars: Sequence[int] = USED_SONARS) -> Indexes:
    """Indexes of a whole run from (t, x, y, theta, ranges | None, clearance | None) samples."""
    acc = IndexAccumulator(used_sonars)
    for s in samples:
        acc.add(*s)
    return acc.result()
