"""Features of one held sonar ring (SPEC §3): d_min, d_l, d_r, side product and minimum, wall lines.

``extract_features`` is on the scalar path of every control cycle: plain floats and tuples only.
The two records are NamedTuples (immutable, attribute access like a frozen dataclass) because a
frozen dataclass costs about three times as much to build, and three are built every cycle.
"""

from __future__ import annotations

import math
from math import atan2, hypot
from typing import NamedTuple, Sequence

from difnav_cli.sensing.sonar import FRONTAL, LEFT_PAIR, N_SONARS, RIGHT_PAIR, SONAR_POSES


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
    return _wall(r_a, r_b, xa, ya, math.cos(ha), math.sin(ha), xb, yb, math.cos(hb), math.sin(hb))


def _wall(r_a, r_b, xa, ya, ca, sa, xb, yb, cb, sb) -> WallEstimate:
    pbx = xb + r_b * cb
    pby = yb + r_b * sb
    dx = xa + r_a * ca - pbx
    dy = ya + r_a * sa - pby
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
#: NamedTuple construction without the generated Python-level __new__ (what ``_make`` does): all
#: fields are passed, so it is the same object at a fifth of the cost on the per-cycle path.
_new = tuple.__new__

# Only the perpendicular side sonars are used for the wall lines: with a ~30 deg cone the +-50 deg
# and +-130 deg sonars return the nearest point in their cone, not the point on their axis, which
# would bend the fitted line; the perpendicular pair reads each sensor's perpendicular distance for
# walls within the half-cone, and the line through those points still has slope ~ sin(angle).
_LA, _LB = LEFT_PAIR
_RA, _RB = RIGHT_PAIR
# extract_features unpacks the ring by position: the pairs are sonars 0 and 15, 7 and 8, d_min 1..6
assert (_LA, _LB, _RA, _RB) == (0, 15, 7, 8) and FRONTAL == (1, 2, 3, 4, 5, 6) and N_SONARS == 16


def _consts(i: int) -> tuple[float, float, float, float]:
    x, y, h = SONAR_POSES[i]
    return x, y, math.cos(h), math.sin(h)


_GEOM_L = _consts(_LA) + _consts(_LB)
_GEOM_R = _consts(_RA) + _consts(_RB)
# extract_features skips wall_from_hits' angle wrap and zero-length guard: with both sonars of a pair
# looking perpendicular to the heading from x positions 0.226 m apart, dx = 0.226 m > 0 always.
assert _GEOM_L[0] > _GEOM_L[4] and abs(_GEOM_L[2]) < 1e-12 and abs(_GEOM_L[6]) < 1e-12
assert _GEOM_R[0] > _GEOM_R[4] and abs(_GEOM_R[2]) < 1e-12 and abs(_GEOM_R[6]) < 1e-12


def extract_features(held: Sequence[float], max_range: float) -> Features:
    """Features of 16 held ranges (m, already clamped to ``max_range``; SPEC §3).

    A reading at or beyond ``max_range`` means "nothing seen": a side's wall line is estimated only
    when both of its perpendicular sonars (left 0 and 15, right 7 and 8) see something.
    """
    if type(held) is not tuple:
        held = tuple(held)
    if len(held) == N_SONARS:
        # one unpacking of the ring instead of a slice, min() and four subscripts (0.3 us per cycle);
        # d_min = min(s1..s6) as min() computes it: keep the running least unless an element is below it
        la, d_min, s2, s3, s4, s5, s6, ra, rb, _, _, _, _, _, _, lb = held
        if s2 < d_min:
            d_min = s2
        if s3 < d_min:
            d_min = s3
        if s4 < d_min:
            d_min = s4
        if s5 < d_min:
            d_min = s5
        if s6 < d_min:
            d_min = s6
    else:  # not a ring of 16: the same by index (and the same IndexError when too short)
        d_min = min(held[1:7])
        la, lb, ra, rb = held[_LA], held[_LB], held[_RA], held[_RB]
    d_l = la if la < lb else lb
    d_r = ra if ra < rb else rb
    # the two wall lines, _wall inlined (hot path); see wall_from_hits for the geometry
    left = right = None
    if la < max_range and lb < max_range:
        xa, ya, ca, sa, xb, yb, cb, sb = _GEOM_L
        pbx = xb + lb * cb
        pby = yb + lb * sb
        dx = xa + la * ca - pbx
        dy = ya + la * sa - pby
        norm = hypot(dx, dy)  # > 0: the two sonars sit 0.226 m apart along x and look sideways
        left = _new(WallEstimate, (abs(dx * pby - dy * pbx) / norm, atan2(dy, dx)))
    if ra < max_range and rb < max_range:
        xa, ya, ca, sa, xb, yb, cb, sb = _GEOM_R
        pbx = xb + rb * cb
        pby = yb + rb * sb
        dx = xa + ra * ca - pbx
        dy = ya + ra * sa - pby
        norm = hypot(dx, dy)
        right = _new(WallEstimate, (abs(dx * pby - dy * pbx) / norm, atan2(dy, dx)))
    return _new(Features, (d_min, d_l, d_r, d_l * d_r, d_l if d_l < d_r else d_r, held, left, right))
