"""The four controllers (DESIGN §6): hand-computed proposals, sign conventions, and closed-loop
convergence with unicycle kinematics integrated here (ideal corridor / wall: exact axis ranges)."""

from __future__ import annotations

import math
import random

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import difnav_cli.controllers  # noqa: F401  (registers)
from difnav_cli.controllers.base import CONTROLLERS, Situation
from difnav_cli.geometry import Pose
from difnav_cli.params import RobotParams
from difnav_cli.sensing.features import Features, WallEstimate, extract_features
from test_core_features import MAX, ring_ranges

ROBOT = RobotParams()  # v_max 0.3
SETTINGS = settings(max_examples=25, deadline=None)


def make(name, **overrides):
    cls = CONTROLLERS.get(name)
    return cls(cls.Params(**overrides), ROBOT)


def open_features(ranges=None, left=None, right=None, d_min=MAX):
    r = tuple(ranges) if ranges is not None else (MAX,) * 16
    return Features(d_min, MAX, MAX, MAX * MAX, MAX, r, left, right)


def situation(features=None, pose=Pose(0.0, 0.0, 0.0), goal=(10.0, 0.0)):
    return Situation(features or open_features(), pose, goal)


def unicycle(pose, v, w, dt):
    """Exact unicycle motion over dt at constant (v, w)."""
    if abs(w) < 1e-12:
        return Pose(pose.x + v * dt * math.cos(pose.theta), pose.y + v * dt * math.sin(pose.theta), pose.theta)
    th1 = pose.theta + w * dt
    return Pose(pose.x + v / w * (math.sin(th1) - math.sin(pose.theta)),
                pose.y - v / w * (math.cos(th1) - math.cos(pose.theta)), th1)


def test_registered_under_canonical_names():
    assert {"corridor", "point_to_point", "obstacle_avoidance", "wall_following"} <= set(CONTROLLERS.names())


# --- point to point --------------------------------------------------------------------------------

def test_point_to_point_by_hand():
    p2p = make("point_to_point")
    v, w = p2p.propose(situation(goal=(1.0, 0.0)))
    assert v == pytest.approx(0.3 * math.tanh(3.0)) and w == pytest.approx(0.0)
    v, w = p2p.propose(situation(goal=(0.0, 1.0)))  # alpha = pi/2: turn on the spot
    assert v == pytest.approx(0.0, abs=1e-15) and w == pytest.approx(math.pi / 2)
    # alpha = pi/4, rho = 2: v = 0.3 tanh(6) cos, w = alpha + 0.3 tanh(6)/2 sin cos
    v, w = p2p.propose(situation(pose=Pose(1.0, 1.0, 0.0), goal=(1.0 + math.sqrt(2), 1.0 + math.sqrt(2))))
    t = math.tanh(6.0)
    assert v == pytest.approx(0.3 * t * math.sqrt(0.5))
    assert w == pytest.approx(math.pi / 4 + 0.3 * t / 2 * 0.5)
    # at the goal itself the law stays finite
    v, w = p2p.propose(situation(goal=(0.0, 0.0)))
    assert (v, w) == (0.0, 0.0)


def test_point_to_point_from_100_random_starts_with_lyapunov_non_increasing():
    p2p = make("point_to_point")
    rng = random.Random(7)
    dt = 0.02

    def f(p):
        v, w = p2p.propose(situation(pose=p, goal=goal))
        return v * math.cos(p.theta), v * math.sin(p.theta), w

    def rk4(p):
        # the closed loop integrated as an ODE (the law evaluated continuously)
        k1 = f(p)
        k2 = f(Pose(p.x + dt / 2 * k1[0], p.y + dt / 2 * k1[1], p.theta + dt / 2 * k1[2]))
        k3 = f(Pose(p.x + dt / 2 * k2[0], p.y + dt / 2 * k2[1], p.theta + dt / 2 * k2[2]))
        k4 = f(Pose(p.x + dt * k3[0], p.y + dt * k3[1], p.theta + dt * k3[2]))
        return Pose(*(a + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in
                      zip((p.x, p.y, p.theta), k1, k2, k3, k4)))

    goal = (0.0, 0.0)
    for _ in range(100):
        pose = Pose(rng.uniform(-8, 8), rng.uniform(-8, 8), rng.uniform(-math.pi, math.pi))

        def V(p):
            rho = math.hypot(goal[0] - p.x, goal[1] - p.y)
            alpha = math.atan2(goal[1] - p.y, goal[0] - p.x) - p.theta
            alpha = math.atan2(math.sin(alpha), math.cos(alpha))
            return 0.5 * rho * rho + 0.5 * alpha * alpha

        def alpha(p):
            a = math.atan2(goal[1] - p.y, goal[0] - p.x) - p.theta
            return math.atan2(math.sin(a), math.cos(a))

        last = V(pose)
        alpha0 = alpha(pose)
        for k in range(10000):  # 200 s at most
            pose = rk4(pose)
            now = V(pose)
            assert now <= last + 1e-12, (pose, now, last)  # V' <= 0
            last = now
            # the law makes the bearing error decay exactly: alpha(t) = alpha0 exp(-k_w t)
            if k < 150:
                assert alpha(pose) == pytest.approx(alpha0 * math.exp(-(k + 1) * dt), rel=1e-4, abs=1e-6)
            if math.hypot(pose.x, pose.y) < ROBOT.goal_tolerance:
                break
        assert math.hypot(pose.x, pose.y) < ROBOT.goal_tolerance


# --- corridor -------------------------------------------------------------------------------------

def corridor_walls(y, theta, half_width=1.0):
    """Walls y = +-half_width of a corridor along the world x axis, seen from (y, theta): (side, distance, angle)."""
    # wall direction in the robot frame is -theta; distances from the centre of rotation
    return [(1, half_width - y, -theta), (-1, half_width + y, -theta)]


def test_corridor_sign_conventions():
    c = make("corridor")
    # left of the centre line, parallel: turn right (w < 0)
    f = extract_features(ring_ranges(corridor_walls(0.3, 0.0)), MAX)
    v, w = c.propose(situation(f))
    assert w == pytest.approx(-2.0 * 0.3 * 0.3) and v == pytest.approx(0.3)
    # on the centre line heading left of the axis (theta > 0): turn right
    th = 0.2
    f = extract_features(ring_ranges(corridor_walls(0.0, th)), MAX)
    v, w = c.propose(situation(f))
    assert v == pytest.approx(0.3 * math.cos(th)) and w == pytest.approx(-math.tanh(th), abs=1e-9)


def test_corridor_without_walls_keeps_heading():
    assert make("corridor").propose(situation()) == (0.3, 0.0)
    # one wall only: align with it
    v, w = make("corridor").propose(situation(open_features(left=WallEstimate(1.0, 0.1))))
    assert w == pytest.approx(-math.tanh(-0.1))


@SETTINGS
@given(y0=st.floats(-0.6, 0.6), th0=st.floats(-0.7, 0.7))
def test_corridor_converges_to_the_centre_line(y0, th0):
    c = make("corridor")
    pose = Pose(0.0, y0, th0)
    dt = 0.1
    for _ in range(600):  # 60 s
        f = extract_features(ring_ranges(corridor_walls(pose.y, pose.theta)), MAX)
        v, w = c.propose(situation(f, pose))
        pose = unicycle(pose, v, w, dt)
        assert abs(pose.y) < 1.0 - ROBOT.radius  # never touches a wall
    assert abs(pose.y) < 0.01 and abs(pose.theta) < 0.01
    assert pose.x > 10.0  # it made progress along the corridor


# --- wall following --------------------------------------------------------------------------------

def test_wall_following_sign_conventions():
    wf = make("wall_following")
    # right wall 1.0 m away, parallel: too close (d~ = -0.5) -> turn left, away from it
    v, w = wf.propose(situation(open_features(right=WallEstimate(1.0, 0.0))))
    assert v == pytest.approx(0.25) and w == pytest.approx(2.0 * 0.25 * 0.5)
    # same on the left: turn right
    v, w = wf.propose(situation(open_features(left=WallEstimate(1.0, 0.0))))
    assert w == pytest.approx(-2.0 * 0.25 * 0.5)
    # nearer side wins
    v, w = wf.propose(situation(open_features(left=WallEstimate(2.0, 0.0), right=WallEstimate(1.0, 0.0))))
    assert w > 0
    assert wf.propose(situation()) == (0.25, 0.0)


@SETTINGS
@given(side=st.sampled_from([1, -1]), d0=st.floats(0.7, 2.8), th0=st.floats(-0.5, 0.5))
def test_wall_following_converges_to_d_ref(side, d0, th0):
    wf = make("wall_following")
    # wall y = side * W in the world; robot starts d0 from it, heading th0 relative to the wall (world x)
    W = 3.0
    pose = Pose(0.0, side * (W - d0), th0)
    dt = 0.1
    for _ in range(900):  # 90 s
        d = W - side * pose.y
        f = extract_features(ring_ranges([(side, d, -pose.theta)]), MAX)
        v, w = wf.propose(situation(f, pose))
        pose = unicycle(pose, v, w, dt)
        assert W - side * pose.y > ROBOT.radius
    assert W - side * pose.y == pytest.approx(1.5, abs=0.01)
    assert abs(pose.theta) < 0.01


# --- obstacle avoidance ---------------------------------------------------------------------------

def test_obstacle_avoidance_free_space_by_hand():
    oa = make("obstacle_avoidance")
    # everything free and the goal straight ahead: scores 2 - 0.5|dir|; +-10 deg tie, first (sonar 3) wins
    v, w = oa.propose(situation(open_features(), goal=(10.0, 0.0)))
    assert w == pytest.approx(math.radians(10))
    assert v == pytest.approx(0.3 * math.cos(math.radians(10)))


LITERAL = {"widen": 0, "slow_on": "d_min"}  # DESIGN §6's law as written


def test_obstacle_avoidance_blocked_front_by_hand_literal():
    oa = make("obstacle_avoidance", **LITERAL)
    r = [MAX] * 16
    for i in (2, 3, 4, 5):
        r[i] = 0.4
    r[1] = 1.5  # +50 deg: score 1.5 - 0.5*0.8727 = 1.064; -50 deg (sonar 6, 5 m -> cap 2): 2 - 0.436 = 1.564
    f = extract_features(r, MAX)
    v, w = oa.propose(situation(f, goal=(10.0, 0.0)))
    assert w == pytest.approx(math.radians(-50))
    # d_min = 0.4: (0.4 - 0.25)/(0.6 - 0.25) of v_max, times max(0.2, cos 50 deg)
    assert v == pytest.approx(0.3 * (0.15 / 0.35) * math.cos(math.radians(50)))


def test_obstacle_avoidance_blocked_front_by_hand_widened():
    oa = make("obstacle_avoidance")  # widen 1, slow on the chosen direction
    r = [MAX] * 16
    for i in (2, 3, 4, 5):
        r[i] = 0.4
    r[1] = 1.5
    f = extract_features(r, MAX)
    # widened ranges (least of each and its neighbours), sonars 0..7: 1.5, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 5
    # scores: s0 1.5 - 0.5(pi/2) = 0.715; s7 2 - 0.5(pi/2) = 1.215 (best); s1..s6 <= 0.4
    v, w = oa.propose(situation(f, goal=(10.0, 0.0)))
    assert w == pytest.approx(-math.pi / 2)
    assert v == pytest.approx(0.3 * 1.0 * 0.2)  # direction clear (5 m): full factor; cos 90 deg -> 0.2 floor
    # a narrow gap (one free beam between blocked ones) is not a way through once widened
    r = [0.5] * 16
    r[3] = MAX
    v, w = oa.propose(situation(extract_features(r, MAX), goal=(10.0, 0.0)))
    # all widened ranges are 0.5: the goal bias alone decides, +-10 deg tie -> sonar 3; speed from 0.5 m
    assert w == pytest.approx(math.radians(10))
    assert v == pytest.approx(0.3 * (0.25 / 0.35) * math.cos(math.radians(10)))


def test_obstacle_avoidance_goal_bias_and_stop():
    r = [1.0] * 16
    # goal 90 deg to the left: sonar 0 (+90 deg) scores 1.0, every other lower
    literal = make("obstacle_avoidance", **LITERAL)
    v, w = literal.propose(situation(open_features(r, d_min=0.2), goal=(0.0, 10.0)))
    assert w == pytest.approx(math.pi / 2)
    assert v == 0.0  # d_min 0.2 < d_stop
    v, w = literal.propose(situation(open_features(r, d_min=1.0), goal=(0.0, 10.0)))
    assert v == pytest.approx(0.3 * 0.2)  # cos 90 deg = 0 -> the 0.2 floor
    # slowing on the chosen direction: an obstacle elsewhere (d_min 0.2) does not stop the robot
    v, w = make("obstacle_avoidance").propose(situation(open_features(r, d_min=0.2), goal=(0.0, 10.0)))
    assert w == pytest.approx(math.pi / 2) and v == pytest.approx(0.3 * 0.2)
    r[0] = r[1] = 0.2
    v, w = make("obstacle_avoidance").propose(situation(open_features(r, d_min=0.2), goal=(0.0, 10.0)))
    # widened: sonars 0, 1, 2 -> 0.2 (scores 0.2, 0.2 - 0.5*0.698, 0.2 - 0.5*1.047); sonar 3 -> 1.0, score
    # 1.0 - 0.5*(80 deg = 1.396 rad) = 0.302, the best; its range 1.0 >= d_slow gives full speed
    assert w == pytest.approx(math.radians(10))
    assert v == pytest.approx(0.3 * math.cos(math.radians(10)))


@SETTINGS
@given(x=st.floats(-1.0, 1.0), th=st.floats(-1.2, 1.2), d=st.floats(0.2, 3.0), side=st.sampled_from([1, -1]),
       gx=st.floats(-5, 5), gy=st.floats(-5, 5), theta=st.floats(-3.1, 3.1))
def test_propose_agrees_with_the_documented_laws(x, th, d, side, gx, gy, theta):
    from difnav_cli.controllers.corridor import corridor_law
    from difnav_cli.controllers.point_to_point import point_to_point_law
    from difnav_cli.controllers.wall_following import wall_following_law

    # corridor: walls placed so that x~ = x and th~ = th
    f = open_features(left=WallEstimate(1.5 - x, -th), right=WallEstimate(1.5 + x, -th))
    assert make("corridor").propose(situation(f)) == pytest.approx(corridor_law(x, th, 0.3, 1.0, 2.0))
    wall = WallEstimate(d, -th)
    f = open_features(left=wall) if side == 1 else open_features(right=wall)
    assert make("wall_following").propose(situation(f)) == pytest.approx(
        wall_following_law(d - 1.5, th, side, 0.25, 1.0, 2.0))
    pose = Pose(0.0, 0.0, theta)
    rho = math.hypot(gx, gy)
    alpha = math.atan2(math.sin(math.atan2(gy, gx) - theta), math.cos(math.atan2(gy, gx) - theta))
    assert make("point_to_point").propose(situation(pose=pose, goal=(gx, gy))) == pytest.approx(
        point_to_point_law(rho, alpha, 0.3, 3.0, 1.0), abs=1e-12)


@settings(max_examples=100, deadline=None)
@given(r=st.lists(st.floats(0.1, 5.0), min_size=8, max_size=8), widen=st.integers(1, 3))
def test_erode_is_the_windowed_minimum(r, widen):
    from difnav_cli.controllers.obstacle_avoidance import erode

    out = list(r)
    for _ in range(widen):
        out = erode(out)
    assert out == [min(r[max(0, i - widen):i + widen + 1]) for i in range(8)]
    # the unrolled default path picks the same direction as the generic one
    ranges = list(r) + [MAX] * 8
    one = make("obstacle_avoidance").propose(situation(open_features(ranges), goal=(3.0, 4.0)))
    import difnav_cli.controllers.obstacle_avoidance as oa_mod
    ranges_w = [min(r[max(0, i - 1):i + 2]) for i in range(8)]
    best = max(range(8), key=lambda i: (min(ranges_w[i], 2.0) - 0.5 * abs(oa_mod._DIRECTIONS[i][0] - math.atan2(4.0, 3.0)), -i))
    assert one[1] == pytest.approx(oa_mod._DIRECTIONS[best][0])
