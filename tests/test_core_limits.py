"""Velocity and acceleration limits (DESIGN §2): v_max 0.3 m/s, w_max 1 rad/s, 0.3 m/s^2, 100 deg/s^2, T 0.1 s."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from difnav_cli.limits import CommandLimiter, limit_command
from difnav_cli.params import RobotParams

ROBOT = RobotParams()
DV = 0.3 * 0.1  # m/s per cycle
DW = math.radians(100.0) * 0.1  # rad/s per cycle


def test_by_hand():
    lim = CommandLimiter(ROBOT)
    assert lim.apply(1.0, 5.0) == pytest.approx((DV, DW))  # from rest: acceleration-limited
    for _ in range(20):
        v, w = lim.apply(1.0, 5.0)
    assert (v, w) == (0.3, 1.0)  # then speed-limited
    assert lim.apply(-1.0, -5.0) == pytest.approx((0.3 - DV, 1.0 - DW))
    lim.reset()
    assert lim.apply(0.01, -0.05) == (0.01, -0.05)  # reachable and inside: unchanged
    assert lim.apply(math.nan, 0.1) == (0.0, 0.0)  # never a NaN to the motors


@settings(max_examples=200, deadline=None)
@given(v=st.floats(-5, 5), w=st.floats(-10, 10), pv=st.floats(-0.3, 0.3), pw=st.floats(-1, 1))
def test_limits_hold_and_reachable_targets_pass(v, w, pv, pw):
    lv, lw = limit_command(v, w, pv, pw, ROBOT)
    assert abs(lv) <= 0.3 and abs(lw) <= 1.0
    assert abs(lv - pv) <= DV + 1e-12 and abs(lw - pw) <= DW + 1e-12
    # a target reachable with some margin (rounding of the bounds aside) passes unchanged
    if abs(v) <= 0.3 and abs(v - pv) < DV - 1e-12:
        assert lv == v
    if abs(w) <= 1.0 and abs(w - pw) < DW - 1e-12:
        assert lw == w
    lim = CommandLimiter(ROBOT)
    lim.reset(pv, pw)
    assert lim.apply(v, w) == pytest.approx((lv, lw), abs=1e-15)
