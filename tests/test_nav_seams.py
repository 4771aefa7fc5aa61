"""The navigator's seams into the paper's cycle: a sub-goal (target) changes only where the controllers
steer, the goal alone decides the distance and the goal flag, an override replaces the fused command
under the same limits; the live session's map frame."""

from __future__ import annotations

import math

import pytest

from difnav_cli.geometry import Pose
from difnav_cli.robot.session import to_frame
from test_core_cycle import CORRIDOR, FixedSupervisor, build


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


def test_forward_only_keeps_the_fused_v_at_or_above_zero_but_not_an_override():
    # point-to-point trusted, a target behind the robot: v = v_max tanh(k rho) cos(pi) < 0
    trust_p2p = FixedSupervisor(R=(100.0, 0.01, 100.0, 100.0))
    behind = (-5.0, 0.0)
    free = build(trust_p2p).step(CORRIDOR, Pose(0.0, 0.0, 0.0), behind)
    assert free.fused[0] < 0.0 and free.command[0] < 0.0
    kept = build(trust_p2p).step(CORRIDOR, Pose(0.0, 0.0, 0.0), behind, forward_only=True)
    assert kept.command[0] == 0.0 and kept.command[1] == free.command[1]
    backing = build(trust_p2p).step(CORRIDOR, Pose(0.0, 0.0, 0.0), behind, override=(-0.1, 0.0), forward_only=True)
    assert backing.command[0] == pytest.approx(-0.03)  # a recovery's back-off is not clipped
