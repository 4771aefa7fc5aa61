"""Measured departures from SPEC §6's literal laws, each behind a parameter that restores SPEC:
wall following between two walls (``between_walls``) and the goal handover of the wall-guided
controllers (``goal_radius``). Hand values and closed-loop convergence with exact unicycle motion."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from difnav_cli.geometry import Pose
from difnav_cli.sensing.features import WallEstimate, extract_features
from test_core_controllers import ROBOT, SETTINGS, corridor_walls, make, open_features, situation, unicycle
from test_core_features import MAX, ring_ranges

K_D, V_W = 2.0, 0.25  # the wall follower's defaults


# --- wall following between two walls -----------------------------------------------------------

@pytest.mark.parametrize("d_l, d_r", [(0.8, 1.0), (1.0, 0.8), (0.6, 1.4)])
def test_between_walls_centre_term_is_the_same_whichever_side_is_nearer(d_l, d_r):
    # parallel walls (th~ = 0): w = k_d v (d_l - d_r)/2 with either side as "nearer"
    f = open_features(left=WallEstimate(d_l, 0.0), right=WallEstimate(d_r, 0.0))
    v, w = make("wall_following").propose(situation(f))
    assert v == pytest.approx(V_W)
    assert w == pytest.approx(K_D * V_W * (d_l - d_r) / 2)


def test_between_walls_literal_pushes_off_the_nearer_wall():
    # SPEC literal: d~ = 0.8 - 1.5 from the left wall -> w = k_d v d~ = -0.35; flip the sides: +0.35
    wf = make("wall_following", between_walls="d_ref")
    w_left = wf.propose(situation(open_features(left=WallEstimate(0.8, 0.0), right=WallEstimate(1.0, 0.0))))[1]
    w_right = wf.propose(situation(open_features(left=WallEstimate(1.0, 0.0), right=WallEstimate(0.8, 0.0))))[1]
    assert w_left == pytest.approx(-0.35) and w_right == pytest.approx(0.35)


def test_between_walls_wide_apart_keeps_d_ref():
    # half spacing 3 m > d_ref: the nearer (left, 2 m) is followed at 1.5 m, turning toward it:
    # w = +k_d v (2 - 1.5)
    f = open_features(left=WallEstimate(2.0, 0.0), right=WallEstimate(4.0, 0.0))
    assert make("wall_following").propose(situation(f))[1] == pytest.approx(K_D * V_W * 0.5)


@SETTINGS
@given(y0=st.floats(-0.6, 0.6), th0=st.floats(-0.6, 0.6))
def test_between_walls_follower_centres_in_a_narrow_corridor(y0, th0):
    wf = make("wall_following")
    pose = Pose(0.0, y0, th0)
    for _ in range(900):  # 90 s
        f = extract_features(ring_ranges(corridor_walls(pose.y, pose.theta)), MAX)
        v, w = wf.propose(situation(f, pose, goal=(1e3, 0.0)))
        pose = unicycle(pose, v, w, 0.1)
        assert abs(pose.y) < 1.0 - ROBOT.radius
    assert abs(pose.y) < 0.01 and abs(pose.theta) < 0.01


# --- goal handover ---------------------------------------------------------------------------------

@pytest.mark.parametrize("name, v0", [("wall_following", 0.25), ("corridor", 0.3)])
def test_goal_handover_by_hand(name, v0):
    c = make(name, goal_radius=2.0)
    wall = open_features(left=WallEstimate(1.0, 0.0))
    # goal 1 m ahead and 1 m left: bearing error pi/4 -> v = v0 cos(pi/4), w = k_th tanh(pi/4)
    v, w = c.propose(situation(wall, Pose(0.0, 0.0, 0.0), goal=(1.0, 1.0)))
    assert v == pytest.approx(v0 * math.cos(math.pi / 4)) and w == pytest.approx(math.tanh(math.pi / 4))
    # beyond the radius: the ordinary law (same proposal as with the handover off)
    far = situation(wall, Pose(0.0, 0.0, 0.0), goal=(3.0, 0.0))
    assert c.propose(far) == make(name).propose(far)


@SETTINGS
@given(name=st.sampled_from(["wall_following", "corridor"]), r0=st.floats(0.2, 1.9),
       bearing=st.floats(-math.pi, math.pi), theta=st.floats(-math.pi, math.pi))
def test_goal_handover_reaches_the_goal(name, r0, bearing, theta):
    # rho' = -v0 cos^2(th~) < 0 unless the goal is abeam: the robot ends within the goal tolerance
    c = make(name, goal_radius=2.0)
    pose = Pose(r0 * math.cos(bearing), r0 * math.sin(bearing), theta)
    f = open_features(left=WallEstimate(1.0, 0.0))
    for _ in range(600):  # 60 s
        if math.hypot(pose.x, pose.y) < ROBOT.goal_tolerance:
            break
        v, w = c.propose(situation(f, pose, goal=(0.0, 0.0)))
        pose = unicycle(pose, v, w, 0.1)
        assert math.hypot(pose.x, pose.y) < 2.0  # stays inside the handover disc
    assert math.hypot(pose.x, pose.y) < ROBOT.goal_tolerance
