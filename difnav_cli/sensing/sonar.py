"""Pioneer 2-DX sonar ring geometry and the dropout hold (SPEC §2, §3).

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
    """Dropout hold: each sonar's value is the least of its last ``hold`` readings (SPEC §3).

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
        # NaN compares false and so becomes max_range; float() drops numpy scalars (slow arithmetic)
        return tuple([r if r < m else m for r in map(float, ranges)])

    def update(self, ranges: Sequence[float]) -> tuple[float, ...]:
        """Take one ring of 16 raw readings (m) and return the 16 held values (m)."""
        if len(ranges) != N_SONARS:
            raise ValueError(f"expected {N_SONARS} sonar ranges, but got {len(ranges)}")
        m = self.max_range
        if type(ranges[0]) is not float:  # numpy scalars (slow arithmetic downstream) or ints: to float
            ranges = [float(r) for r in ranges]
        # NaN compares false and so becomes max_range
        clamped = _clamp16(ranges, m)
        hist = self._history
        hist.append(clamped)
        if len(hist) > self.hold:
            del hist[0]
        if len(hist) == 1:
            return clamped
        if len(hist) == 2:
            return _min16(hist[0], clamped)
        return tuple(map(min, *hist))


# The two per-element passes of SonarHold.update, written out for the 16 sonars: a comprehension over
# the ring costs 0.9 us (clamp) and 1.9 us (zip, pairwise least) per cycle, these 0.35 and 0.65 us
# (no per-element loop or pair tuples). Same expressions, element by element.
assert N_SONARS == 16


def _clamp16(r: Sequence[float], m: float) -> tuple[float, ...]:
    """(r_i if r_i < m else m) for the 16 readings: at most m, NaN becomes m."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8, r9, r10, r11, r12, r13, r14, r15 = r
    return (r0 if r0 < m else m, r1 if r1 < m else m, r2 if r2 < m else m, r3 if r3 < m else m,
            r4 if r4 < m else m, r5 if r5 < m else m, r6 if r6 < m else m, r7 if r7 < m else m,
            r8 if r8 < m else m, r9 if r9 < m else m, r10 if r10 < m else m, r11 if r11 < m else m,
            r12 if r12 < m else m, r13 if r13 < m else m, r14 if r14 < m else m, r15 if r15 < m else m)


def _min16(a: Sequence[float], b: Sequence[float]) -> tuple[float, ...]:
    """(a_i if a_i < b_i else b_i) for the 16 sonars: the held value of a two-reading hold."""
    a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11, a12, a13, a14, a15 = a
    b0, b1, b2, b3, b4, b5, b6, b7, b8, b9, b10, b11, b12, b13, b14, b15 = b
    return (a0 if a0 < b0 else b0, a1 if a1 < b1 else b1, a2 if a2 < b2 else b2, a3 if a3 < b3 else b3,
            a4 if a4 < b4 else b4, a5 if a5 < b5 else b5, a6 if a6 < b6 else b6, a7 if a7 < b7 else b7,
            a8 if a8 < b8 else b8, a9 if a9 < b9 else b9, a10 if a10 < b10 else b10,
            a11 if a11 < b11 else b11, a12 if a12 < b12 else b12, a13 if a13 < b13 else b13,
            a14 if a14 < b14 else b14, a15 if a15 < b15 else b15)
