"""The navigator's seams into the paper's cycle: a sub-goal (target) changes only where the controllers
steer, the goal alone decides the distance and the goal flag, an override replaces the fused command
under the same limits; the live session's map frame."""

from __future__ import annotations

import math

import pytest

from difnav_cli.geometry import Pose
from difnav_cli.robot.session import to_frame
from test_core_cycle import CORRIDOR, build


def test_target_steers_the_controllers_but_the_goal_decides_distance():
    goal, target = (10.0, 0.0), (0.0, 5.0)
    plain = build().step(CORRIDOR, Pose(0.0, 0.0, 0.0), target)
    nav = build().step(CORRIDOR, Pose(0.0, 0.0, 0.0), goal, target=target)
    # the controllers saw the target: the same proposals as a cycle whose goal is the target
    assert nav.proposals == plain.proposals and nav.fused == plain.fused
    assert nav.distance_to_goal == pytest.approx(10.0)
    assert not nav.goal_reached


def test_reaching_the_target_is_not_reaching_the_goal():
    rec = build().step(CORRIDOR, Pose(0.0, 0.0, 0.0), (10.0, 0.0), target=(0.05, 0.0))
    assert not rec.goal_reached and rec.distance_to_goal == pytest.approx(10.0)


def test_override_replaces_the_fused_command_under_the_acceleration_limits():
    cyc = build()
    rec = cyc.step(CORRIDOR, Pose(0.0, 0.0, 0.0), (10.0, 0.0), override=(-0.2, 1.0))
    # from rest: a_v T = 0.03 m/s and a_w T = 100 deg/s^2 * 0.1 s
    assert rec.command == pytest.approx((-0.03, math.radians(10.0)))
    for _ in range(40):
        rec = cyc.step(CORRIDOR, Pose(0.0, 0.0, 0.0), (10.0, 0.0), override=(-0.2, 5.0))
    assert rec.command == pytest.approx((-0.2, 1.0))  # w clipped at w_max = 1 rad/s


def test_to_frame_rotates_then_shifts():
    start = Pose(2.0, -1.0, math.pi / 2)
    p = to_frame(start, Pose(1.0, 0.5, 0.25))
    # odometry x (forward at start) is map +y; odometry y (left at start) is map -x
    assert (p.x, p.y) == pytest.approx((2.0 - 0.5, -1.0 + 1.0))
    assert p.theta == pytest.approx(math.pi / 2 + 0.25)
    assert to_frame(start, Pose(0.0, 0.0, 0.0)) == start
