"""Features of one held sonar ring (DESIGN §3): d_min, d_l, d_r, side product and minimum, wall lines.

The two records are NamedTuples: immutable, with attribute access like a frozen dataclass.
"""

from __future__ import annotations

import math
from typing import NamedTuple, Sequence

from difnav_cli.sensing.sonar import FRONTAL, LEFT_PAIR, RIGHT_PAIR, SONAR_POSES


class WallEstimate(NamedTuple):
    """A wall line seen by one side's sonars, in the robot frame.

    distance: perpendicular distance from the robot's centre of rotation to the wall line (m, > 0).
    angle: direction of the wall line relative to the robot heading (rad, wrapped to (-pi/2, pi/2]);
      0 = parallel; positive = the wall runs to the robot's left of straight ahead.
      The robot's heading relative to the wall is therefore ``-angle``.
    """

    distance: float
    angle: float


class Features(NamedTuple):
    """Everything derived from one held sonar ring. Distances in m, products in m^2.

    d_min: least of the frontal sonars 1..6; d_l = min(s0, s15); d_r = min(s7, s8);
    side_product = d_l * d_r; side_min = min(d_l, d_r); ranges: the 16 held ranges (m);
    left_wall / right_wall: wall-line estimates, None where a side sees no wall.
    """

    d_min: float
    d_l: float
    d_r: float
    side_product: float
    side_min: float
    ranges: tuple[float, ...]
    left_wall: WallEstimate | None = None
    right_wall: WallEstimate | None = None


def wall_from_hits(
    r_a: float, r_b: float,
    pose_a: tuple[float, float, float], pose_b: tuple[float, float, float],
) -> WallEstimate:
    """The wall line through two sonar hit points (ranges in m along each sonar's axis).

    Hit point i = (x_i + r_i cos h_i, y_i + r_i sin h_i). The line direction is taken from b to a
    and flipped if it points backwards, so the angle lies in (-pi/2, pi/2]. Distance = |d x p_b| / |d|.
    """
    xa, ya, ha = pose_a
    xb, yb, hb = pose_b
    pbx = xb + r_b * math.cos(hb)
    pby = yb + r_b * math.sin(hb)
    dx = xa + r_a * math.cos(ha) - pbx
    dy = ya + r_a * math.sin(ha) - pby
    norm = math.hypot(dx, dy)
    if norm == 0.0:  # both hits coincide: no direction; report the point's distance, parallel
        return WallEstimate(math.hypot(pbx, pby), 0.0)
    angle = math.atan2(dy, dx)
    if angle > _HALF_PI:
        angle -= math.pi
    elif angle <= -_HALF_PI:
        angle += math.pi
    return WallEstimate(abs(dx * pby - dy * pbx) / norm, angle)


_HALF_PI = 0.5 * math.pi

# Only the perpendicular side sonars are used for the wall lines: with a ~30 deg cone the +-50 deg
# and +-130 deg sonars return the nearest point in their cone, not the point on their axis, which
# would bend the fitted line; the perpendicular pair reads each sensor's perpendicular distance for
# walls within the half-cone, and the line through those points still has slope ~ sin(angle).
def extract_features(held: Sequence[float], max_range: float) -> Features:
    """Features of 16 held ranges (m, already clamped to ``max_range``; DESIGN §3).

    A reading at or beyond ``max_range`` means "nothing seen": a side's wall line is estimated only
    when both of its perpendicular sonars (left 0 and 15, right 7 and 8) see something.
    """
    held = tuple(held)
    d_min = min(held[i] for i in FRONTAL)
    la, lb = (held[i] for i in LEFT_PAIR)
    ra, rb = (held[i] for i in RIGHT_PAIR)
    d_l = la if la < lb else lb
    d_r = ra if ra < rb else rb
    left = right = None
    if la < max_range and lb < max_range:
        left = wall_from_hits(la, lb, *(SONAR_POSES[i] for i in LEFT_PAIR))
    if ra < max_range and rb < max_range:
        right = wall_from_hits(ra, rb, *(SONAR_POSES[i] for i in RIGHT_PAIR))
    return Features(d_min=d_min, d_l=d_l, d_r=d_r, side_product=d_l * d_r, side_min=d_l if d_l < d_r else d_r,
                    ranges=held, left_wall=left, right_wall=right)
