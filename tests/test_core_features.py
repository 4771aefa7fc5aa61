"""Sonar ring, dropout hold and features (DESIGN §2, §3).

Expected values: DESIGN §2's pose table by hand, and exact axis ranges of each sonar to a known wall
line computed here by ray/line intersection (independent of the estimator's hit-point geometry).
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from difnav_cli.params import SonarParams
from difnav_cli.sensing.features import Features, WallEstimate, extract_features, wall_from_hits
from difnav_cli.sensing.sonar import SONAR_POSES, SonarHold

MAX = 5.0
SETTINGS = settings(max_examples=80, deadline=None)


def ray_to_line(pose, normal, offset, max_range=MAX):
    """Range along a sonar's axis to the line {p : normal . p = offset} (unit normal pointing from the
    robot to the line, offset > 0), max_range when the ray points away or the hit is too far."""
    x, y, h = pose
    nx, ny = normal
    along = nx * math.cos(h) + ny * math.sin(h)
    if along <= 1e-12:
        return max_range
    t = (offset - (nx * x + ny * y)) / along
    return t if 0.0 <= t < max_range else max_range


def wall_normal(side, angle):
    """Unit normal toward a wall whose direction is ``angle`` (rad) in the robot frame, on side +1 left / -1 right."""
    return (-side * math.sin(angle), side * math.cos(angle))


def ring_ranges(walls, max_range=MAX):
    """16 axis ranges to a set of walls [(side, distance, angle)], nearest hit per sonar."""
    out = []
    for pose in SONAR_POSES:
        out.append(min([ray_to_line(pose, wall_normal(s, a), d, max_range) for s, d, a in walls] + [max_range]))
    return out


# --- ring geometry -------------------------------------------------------------------------------

def test_ring_poses_match_the_spec_table():
    assert len(SONAR_POSES) == 16
    assert SONAR_POSES[0] == pytest.approx((0.069, 0.136, math.pi / 2))
    assert SONAR_POSES[3] == pytest.approx((0.166, 0.027, math.radians(10)))
    assert SONAR_POSES[8] == pytest.approx((-0.157, -0.136, -math.pi / 2))
    assert SONAR_POSES[12] == pytest.approx((-0.255, 0.027, math.radians(170)))
    # left/right mirror symmetry of the ring: sonar i and 7 - i (front), 15 - (i - 8) (rear)
    for i in range(8):
        x, y, h = SONAR_POSES[i]
        xm, ym, hm = SONAR_POSES[7 - i]
        assert (xm, ym, hm) == pytest.approx((x, -y, -h))


# --- dropout hold --------------------------------------------------------------------------------

def test_hold_masks_a_single_dropout_and_clamps():
    hold = SonarHold(SonarParams())  # hold 2, max 5 m
    first = [1.0] * 16
    assert hold.update(first) == tuple(first)
    second = [1.2] * 16
    second[3] = 5.0  # dropout next to a wall
    second[4] = 7.5  # beyond max range: nothing seen, clamped
    second[5] = float("nan")
    held = hold.update(second)
    assert held[3] == 1.0 and held[4] == 1.0 and held[5] == 1.0
    assert held[0] == 1.0  # least of 1.0 and 1.2
    third = [2.0] * 16
    held = hold.update(third)
    assert held[0] == 1.2 and held[3] == 2.0 and held[4] == 2.0  # the 5 m / 7.5 m readings were clamped to 5


def test_hold_of_one_is_the_clamped_reading_and_reset_forgets():
    hold = SonarHold(SonarParams(hold=1))
    hold.update([1.0] * 16)
    assert hold.update([9.0] * 16) == (5.0,) * 16
    hold3 = SonarHold(SonarParams(hold=3))
    for r in (1.0, 3.0, 4.0):
        held = hold3.update([r] * 16)
    assert held == (1.0,) * 16
    assert hold3.update([4.5] * 16) == (3.0,) * 16
    hold3.reset()
    assert hold3.update([4.5] * 16) == (4.5,) * 16


def test_hold_rejects_a_short_ring():
    with pytest.raises(ValueError, match="expected 16 sonar ranges, but got 15"):
        SonarHold(SonarParams()).update([1.0] * 15)


# --- scalar features -----------------------------------------------------------------------------

def test_scalar_features_by_hand():
    r = [5.0] * 16
    r[0], r[15] = 0.8, 0.7  # left pair
    r[7], r[8] = 1.4, 1.6  # right pair
    r[2], r[5] = 0.9, 0.6  # frontal
    r[9] = 0.1  # rear sonar: not frontal, must not be d_min
    f = extract_features(r, MAX)
    assert isinstance(f, Features)
    assert f.d_min == 0.6
    assert f.d_l == 0.7 and f.d_r == 1.4
    assert f.side_product == pytest.approx(0.98)
    assert f.side_min == 0.7
    assert f.ranges == tuple(r)


def test_nothing_seen_gives_no_walls():
    f = extract_features([MAX] * 16, MAX)
    assert f.left_wall is None and f.right_wall is None
    assert f.d_min == MAX and f.side_min == MAX and f.side_product == MAX * MAX
    r = [MAX] * 16
    r[0] = 1.0  # one sonar of the pair only: no line
    assert extract_features(r, MAX).left_wall is None


def test_parallel_walls_by_hand():
    # corridor walls 1.0 m left and 0.8 m right of the centre of rotation: side sonars sit 0.136 m off-centre
    r = [MAX] * 16
    r[0] = r[15] = 1.0 - 0.136
    r[7] = r[8] = 0.8 - 0.136
    f = extract_features(r, MAX)
    assert f.left_wall.distance == pytest.approx(1.0, abs=1e-12)
    assert f.left_wall.angle == pytest.approx(0.0, abs=1e-12)
    assert f.right_wall.distance == pytest.approx(0.8, abs=1e-12)
    assert f.right_wall.angle == pytest.approx(0.0, abs=1e-12)


def test_angle_sign_convention():
    # the left wall gets farther toward the front: it runs to the robot's left of straight ahead -> angle > 0
    r = [MAX] * 16
    r[0], r[15] = 1.2, 1.0
    r[7], r[8] = 1.0, 1.2  # right wall nearer at the front: it runs to the left too -> angle > 0
    f = extract_features(r, MAX)
    expected = math.atan2(0.2, 0.069 + 0.157)
    assert f.left_wall.angle == pytest.approx(expected, abs=1e-12)
    assert f.right_wall.angle == pytest.approx(expected, abs=1e-12)


@SETTINGS
@given(side=st.sampled_from([1, -1]), distance=st.floats(0.3, 3.0), angle=st.floats(-0.6, 0.6))
def test_wall_recovered_exactly_from_axis_ranges(side, distance, angle):
    f = extract_features(ring_ranges([(side, distance, angle)]), MAX)
    wall = f.left_wall if side == 1 else f.right_wall
    assert (f.right_wall if side == 1 else f.left_wall) is None
    assert wall.distance == pytest.approx(distance, abs=1e-9)
    assert wall.angle == pytest.approx(angle, abs=1e-9)


@SETTINGS
@given(side=st.sampled_from([1, -1]), distance=st.floats(0.3, 3.0), angle=st.floats(-0.6, 0.6))
def test_wall_within_tolerance_from_millimetre_ranges(side, distance, angle):
    # P2OS reports whole millimetres: each range is off by <= 0.5 mm. Stated tolerance: angle within
    # 1 mm / 0.226 m baseline ~ 0.0045 rad (0.006 allowed); distance within 10 mm (the angle error
    # times the lever from the hits to the foot of the perpendicular, <= ~1.8 m here).
    ranges = [round(r * 1000.0) / 1000.0 for r in ring_ranges([(side, distance, angle)])]
    f = extract_features(ranges, MAX)
    wall = f.left_wall if side == 1 else f.right_wall
    assert abs(wall.angle - angle) < 0.006
    assert abs(wall.distance - distance) < 0.010


def test_wall_from_hits_general_poses():
    # two sonars looking straight ahead from y = +-0.5 at x = 0 see a wall x = 2 (perpendicular to the heading)
    pa, pb = (0.0, 0.5, 0.0), (0.0, -0.5, 0.0)
    w = wall_from_hits(2.0, 2.0, pa, pb)
    assert isinstance(w, WallEstimate)
    assert w.distance == pytest.approx(2.0)
    assert w.angle == pytest.approx(math.pi / 2)  # wrapped into (-pi/2, pi/2]
