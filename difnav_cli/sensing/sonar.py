"""Pioneer 2-DX sonar ring geometry and the dropout hold (DESIGN §2, §3).

Poses are in the robot frame: x forward, y left (m), heading CCW from the robot's x axis (rad),
relative to the centre of rotation. Sonar i is ``SONAR_POSES[i]``.
"""

from __future__ import annotations

import math
from typing import Sequence

from difnav_cli.params import SonarParams

#: Number of transducers on the ring.
N_SONARS = 16

_RING_MM_DEG = (
    (69, 136, 90), (114, 119, 50), (148, 78, 30), (166, 27, 10),
    (166, -27, -10), (148, -78, -30), (114, -119, -50), (69, -136, -90),
    (-157, -136, -90), (-203, -119, -130), (-237, -78, -150), (-255, -27, -170),
    (-255, 27, 170), (-237, 78, 150), (-203, 119, 130), (-157, 136, 90),
)

#: (x m, y m, heading rad) of each sonar, robot frame.
SONAR_POSES: tuple[tuple[float, float, float], ...] = tuple(
    (x / 1000.0, y / 1000.0, math.radians(h)) for x, y, h in _RING_MM_DEG
)

#: The eight front sonars (0..7, +90 .. -90 deg), scanned by obstacle avoidance.
FRONT = (0, 1, 2, 3, 4, 5, 6, 7)
#: The frontal sonars whose least reading is d_min (+-10, +-30, +-50 deg).
FRONTAL = (1, 2, 3, 4, 5, 6)
#: Side sonars: left pair (front, rear) and right pair (front, rear), all perpendicular to the heading.
LEFT_PAIR = (0, 15)
RIGHT_PAIR = (7, 8)


class SonarHold:
    """Dropout hold: each sonar's value is the least of its last ``hold`` readings (DESIGN §3).

    Readings at or beyond ``max_range`` (and NaN) mean "nothing seen" and are clamped to ``max_range``,
    so a single spurious no-echo reading next to a wall is masked by the previous one.
    """

    __slots__ = ("max_range", "hold", "_history")

    def __init__(self, sonar: SonarParams):
        self.max_range = float(sonar.max_range)
        self.hold = int(sonar.hold)
        self._history: list[list[float]] = []

    def reset(self) -> None:
        """Forget all past readings (start of a run)."""
        self._history.clear()

    def clamp(self, ranges: Sequence[float]) -> tuple[float, ...]:
        """Clamp raw readings (m) to at most ``max_range``; NaN compares false and becomes ``max_range``."""
        m = self.max_range
        # float(): numpy scalars and ints become floats
        return tuple(r if r < m else m for r in map(float, ranges))

    def update(self, ranges: Sequence[float]) -> tuple[float, ...]:
        """Take one ring of 16 raw readings (m) and return the 16 held values (m)."""
        if len(ranges) != N_SONARS:
            raise ValueError(f"expected {N_SONARS} sonar ranges, but got {len(ranges)}")
        clamped = self.clamp(ranges)
        hist = self._history
        hist.append(clamped)
        if len(hist) > self.hold:
            del hist[0]
        if len(hist) == 1:
            return clamped
        return tuple(map(min, *hist))
