"""Measured departures from DESIGN §6's literal laws, each behind a parameter that restores it:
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
    # the first-written law (DESIGN §6): d~ = 0.8 - 1.5 from the left wall -> w = k_d v d~ = -0.35; flip the sides: +0.35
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


# --- obstacle avoidance: how free a direction is (free_on) ------------------------------------------

def test_free_on_path_avoids_a_wall_end_the_widened_range_misses():
    # one hit: sonar 2 (+30 deg, at (0.148, 0.078) m) reads 0.25 m -> point (0.3645, 0.2030), at
    # 0.4172 m and 29.1 deg from the centre. A disc of radius 0.30 along direction d meets it iff
    # 0.4172 |sin(29.1 deg - d)| < 0.30, i.e. |29.1 deg - d| < 46.0 deg: -10..+50 deg are blocked.
    r = [MAX] * 16
    r[2] = 0.25
    f = extract_features(r, MAX)
    goal = (10.0, 0.0)
    # widened ranges: -10 deg (sonars 3, 4, 5) reads 5 m: chosen, at full speed, on a collision course
    v, w = make("obstacle_avoidance").propose(situation(f, goal=goal))
    assert w == pytest.approx(math.radians(-10)) and v == pytest.approx(0.3 * math.cos(math.radians(10)))
    # free travel: -30 deg is the free direction nearest the goal (score 2 - 0.5 * 30 deg)
    v, w = make("obstacle_avoidance", free_on="path").propose(situation(f, goal=goal))
    assert w == pytest.approx(math.radians(-30)) and v == pytest.approx(0.3 * math.cos(math.radians(30)))


def test_path_gap_by_hand():
    from difnav_cli.controllers.obstacle_avoidance import path_gap

    r = [MAX] * 8
    r[2] = 0.25
    px, py = 0.148 + 0.25 * math.cos(math.radians(30)), 0.078 + 0.25 * math.sin(math.radians(30))
    d = math.radians(-10)
    along = px * math.cos(d) + py * math.sin(d)
    lat = py * math.cos(d) - px * math.sin(d)
    assert lat == pytest.approx(0.2632, abs=1e-4)
    assert path_gap(r, d, 0.30) == pytest.approx(along - math.sqrt(0.09 - lat * lat))  # 0.180 m
    assert path_gap(r, math.radians(-30), 0.30) > 4.0  # only the far 5 m readings are in the way
    # nothing seen in the strip straight ahead (the +-10 deg beams at 5 m are 0.9 m off the axis)
    assert path_gap([MAX] * 8, 0.0, 0.30) == math.inf


@SETTINGS
@given(r=st.lists(st.floats(0.1, 5.0), min_size=8, max_size=8), d=st.floats(-math.pi / 2, math.pi / 2),
       h=st.floats(0.1, 0.5))
def test_path_gap_is_the_free_travel_of_the_disc(r, d, h):
    from difnav_cli.controllers.obstacle_avoidance import path_gap
    from difnav_cli.sensing.sonar import SONAR_POSES

    gap = path_gap(r, d, h)
    assert gap >= 0.0
    u = (math.cos(d), math.sin(d))
    hits = [(x + ri * math.cos(a), y + ri * math.sin(a)) for ri, (x, y, a) in zip(r, SONAR_POSES[:8])]
    ahead = [p for p in hits if p[0] * u[0] + p[1] * u[1] > 0.0]
    if gap == math.inf:  # no hit ahead lies in the disc's swept strip
        assert all(abs(py * u[0] - px * u[1]) >= h for px, py in ahead)
    elif gap > 0.0:
        # the disc slides the whole gap without covering a hit point ahead of its start...
        for k in range(21):
            t = gap * k / 20
            for px, py in ahead:
                assert math.hypot(px - t * u[0], py - t * u[1]) >= h - 1e-9
        # ...and at the end of it touches one
        assert min(math.hypot(px - gap * u[0], py - gap * u[1]) for px, py in ahead) == pytest.approx(h, abs=1e-9)


@SETTINGS
@given(r=st.lists(st.floats(0.1, 5.0), min_size=8, max_size=8), gx=st.floats(-5, 5), gy=st.floats(-5, 5))
def test_free_on_path_propose_agrees_with_path_gap(r, gx, gy):
    # the controller's precomputed table gives the same choice as scoring with path_gap directly
    from difnav_cli.controllers.obstacle_avoidance import _DIRECTIONS, path_gap, speed_factor

    ranges = tuple(r) + (MAX,) * 8
    f = open_features(ranges, d_min=min(r[1:7]))
    v, w = make("obstacle_avoidance", free_on="path").propose(situation(f, goal=(gx, gy)))
    bearing = math.atan2(gy, gx)
    scored = [(min(path_gap(r, d, 0.30), 2.0) - 0.5 * abs(d - bearing), d, c) for d, c in _DIRECTIONS]
    best = max(s for s, _, _ in scored)
    near = [(d, c) for s, d, c in scored if s > best - 1e-9]
    assert any(w == pytest.approx(d) and v == pytest.approx(
        0.3 * speed_factor(path_gap(r, d, 0.30), 0.6, 0.25) * max(0.2, c), abs=1e-9) for d, c in near)
