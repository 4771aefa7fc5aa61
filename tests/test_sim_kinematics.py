"""Robot body: exact arcs, acceleration limits, collision with the grid; odometry drift."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from difnav_cli.geometry import Pose, wrap_angle
from difnav_cli.params import RobotParams
from difnav_cli.sim.grid import rasterise
from difnav_cli.sim.kinematics import Odometry, OdometryNoise, RobotBody


@pytest.mark.parametrize("v,w", [(0.3, 0.5), (0.2, -1.0), (0.25, 0.0), (0.0, 0.7)])
def test_constant_speeds_follow_the_closed_form_arc(v, w):
    body = RobotBody(Pose(1.0, 2.0, 0.4), RobotParams(), v=v, w=w)
    t = 0.0
    for _ in range(50):
        body.step(v, w, 0.1)
        t += 0.1
    th = 0.4 + w * t
    if w:
        x = 1.0 + v / w * (math.sin(th) - math.sin(0.4))
        y = 2.0 - v / w * (math.cos(th) - math.cos(0.4))
    else:
        x, y = 1.0 + v * t * math.cos(0.4), 2.0 + v * t * math.sin(0.4)
    p = body.pose
    assert p.x == pytest.approx(x, abs=1e-9) and p.y == pytest.approx(y, abs=1e-9)
    assert wrap_angle(p.theta - th) == pytest.approx(0.0, abs=1e-9)


def test_ramp_from_rest():
    rp = RobotParams()
    body = RobotBody(Pose(0.0, 0.0, 0.0), rp)
    body.step(1.0, 0.0, 0.5)  # command above what 0.5 s of 0.3 m/s^2 allows
    assert body.v == pytest.approx(rp.a_v * 0.5)
    # distance under a constant acceleration, 1/2 a t^2 (the ramp is integrated exactly)
    assert body.pose.x == pytest.approx(0.5 * rp.a_v * 0.25, abs=1e-12)
    # reaching the command part-way: 0.3 m/s from 0.25 m/s takes 1/6 s, then constant
    body = RobotBody(Pose(0.0, 0.0, 0.0), rp, v=0.25)
    body.step(0.3, 0.0, 0.5)
    tau = 0.05 / rp.a_v
    assert body.pose.x == pytest.approx(0.25 * tau + 0.5 * rp.a_v * tau ** 2 + 0.3 * (0.5 - tau), abs=1e-12)


def test_ramped_turn_matches_fine_integration():
    # accelerating into a turn: the substep arcs agree with a 1e-4 s Euler integration to < 1 mm
    rp = RobotParams()
    body = RobotBody(Pose(0.0, 0.0, 0.0), rp)
    x = y = th = v = w = 0.0
    h = 1e-4
    for _ in range(10):
        body.step(0.3, 1.0, 0.1)
        for _ in range(1000):
            v = min(0.3, v + rp.a_v * h)
            w = min(1.0, w + rp.a_w * h)
            x += v * h * math.cos(th + 0.5 * w * h)
            y += v * h * math.sin(th + 0.5 * w * h)
            th += w * h
    assert math.hypot(body.pose.x - x, body.pose.y - y) < 1e-3
    assert abs(wrap_angle(body.pose.theta - th)) < 1e-3


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-3.0, 3.0)), min_size=1, max_size=20))
def test_acceleration_limits_hold(commands):
    rp = RobotParams()
    body = RobotBody(Pose(0.0, 0.0, 0.0), rp)
    for v_cmd, w_cmd in commands:
        v0, w0 = body.v, body.w
        body.step(v_cmd, w_cmd, 0.1)
        assert abs(body.v - v0) <= rp.a_v * 0.1 + 1e-12
        assert abs(body.w - w0) <= rp.a_w * 0.1 + 1e-12
        # and it moves toward the command, never past it
        assert min(v0, v_cmd) - 1e-12 <= body.v <= max(v0, v_cmd) + 1e-12


def test_collision_stops_the_body():
    g = rasterise(0.05, (-1.0, -1.0, 3.0, 1.0), rects=[(1.0, -1.0, 1.1, 1.0)])
    body = RobotBody(Pose(0.0, 0.0, 0.0), RobotParams(), grid=g, v=0.3)
    for _ in range(100):
        body.step(0.3, 0.0, 0.1)
    assert body.collided
    # stopped at the first substep closer than the radius: the face is 1.0 m away
    assert 1.0 - 0.25 - 0.3 * body.substep - 1e-9 <= body.pose.x < 0.75 + 1e-9
    assert body.v == 0.0


def test_odometry_without_noise_is_the_truth():
    body = RobotBody(Pose(0.0, 0.0, 0.0), RobotParams(), v=0.3, w=0.2)
    odo = Odometry(body.pose)
    for _ in range(30):
        odo.update(body.step(0.3, 0.2, 0.1))
    assert odo.pose == body.pose


def test_odometry_scale_error_and_heading_drift():
    # straight line: a 10% scale error reads 10% long; a heading drift turns the odometry by rad/m
    body = RobotBody(Pose(0.0, 0.0, 0.0), RobotParams(), v=0.3)
    odo = Odometry(body.pose, OdometryNoise(scale_error=0.1), np.random.default_rng(0))
    for _ in range(20):
        odo.update(body.step(0.3, 0.0, 0.1))
    assert odo.pose.x == pytest.approx(1.1 * body.pose.x, rel=1e-9)
    body = RobotBody(Pose(0.0, 0.0, 0.0), RobotParams(), v=0.3)
    odo = Odometry(body.pose, OdometryNoise(heading_drift=0.05), np.random.default_rng(0))
    for _ in range(20):
        odo.update(body.step(0.3, 0.0, 0.1))
    assert odo.pose.theta == pytest.approx(0.05 * 0.6, rel=1e-9)
