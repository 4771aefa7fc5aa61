"""Table 3 indexes against closed forms (DESIGN §7)."""

import math

import pytest

from difnav_cli.sim.indexes import IndexAccumulator, compute_indexes


def test_straight_line_at_constant_speed():
    # 0.3 m/s for 10 s sampled at 0.1 s: distance 3 m, 300 mm/s, smoothness 0.
    samples = [(k * 0.1, 0.03 * k, 0.0, 0.0, None, None) for k in range(101)]
    ind = compute_indexes(samples)
    assert ind.distance_m == pytest.approx(3.0)
    assert ind.time_s == pytest.approx(10.0)
    assert ind.average_velocity_mm_s == pytest.approx(300.0)
    assert ind.smoothness_deg == 0.0
    assert ind.samples == 101


def test_circle_chords_and_turn_rate():
    # On a circle of radius r turning dth per sample: chord 2 r sin(dth/2) per step, smoothness = dth.
    r, dth, n = 2.0, math.radians(1.5), 240  # 360 deg in 240 samples
    samples = [(k * 0.1, r * math.cos(k * dth), r * math.sin(k * dth), math.pi / 2 + k * dth, None, None)
               for k in range(n + 1)]
    ind = compute_indexes(samples)
    assert ind.distance_m == pytest.approx(n * 2 * r * math.sin(dth / 2))
    assert ind.smoothness_deg == pytest.approx(1.5)


def test_heading_wraps_across_pi():
    # Turning from 179 deg to -179 deg is a 2 deg step, not 358.
    ind = compute_indexes([(0.0, 0, 0, math.radians(179), None, None), (0.1, 0, 0, math.radians(-179), None, None)])
    assert ind.smoothness_deg == pytest.approx(2.0)


def test_safety_uses_only_the_ten_paper_sonars():
    ranges = [5.0] * 16
    ranges[11] = 0.2  # a rear sonar the paper did not use
    ranges[15] = 0.7
    acc = IndexAccumulator()
    acc.add(0.0, 0, 0, 0, ranges, 0.4)
    acc.add(0.1, 0.01, 0, 0, [5.0] * 16, 0.3)
    ind = acc.result()
    assert ind.safety_mm == pytest.approx(700.0)
    assert ind.clearance_mm == pytest.approx(300.0)


def test_empty_run_has_no_division_by_zero():
    ind = IndexAccumulator().result()
    assert ind.distance_m == 0.0 and ind.average_velocity_mm_s == 0.0 and ind.samples == 0
