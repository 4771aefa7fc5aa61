"""Obstacle avoidance's committed turn direction (commit): no +-10 deg flip; commit off is the plain law."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import difnav_cli.controllers  # noqa: F401  (registers)
from difnav_cli.config.rulebase import load_rulebase
from difnav_cli.controllers.base import Situation
from difnav_cli.controllers.obstacle_avoidance import ObstacleAvoidance, ObstacleAvoidanceParams
from difnav_cli.cycle import ControlCycle
from difnav_cli.geometry import Pose
from difnav_cli.params import RobotParams
from difnav_cli.sensing.features import extract_features

MAX = 5.0
ROBOT = RobotParams()
ROOT = Path(__file__).resolve().parents[1]
# a wall 0.4 m ahead across the front: the +-10 deg sonars (3, 4) read the same, +-30 (2, 5) a little more
WALL = [0.6, 0.5, 0.46, 0.41, 0.41, 0.46, 0.5, 0.6] + [MAX] * 8
AXES_DEG = (90, 50, 30, 10, -10, -30, -50, -90)


def sit(ranges, theta=0.0, goal=(5.0, 0.0)):
    return Situation(extract_features(ranges, MAX), Pose(0.0, 0.0, theta), goal)


def reference(ranges, bearing, p: ObstacleAvoidanceParams, v_max=ROBOT.v_max):
    """The documented law, written out: widen by erosion, score min(r, cap) - bias |dir - bearing|,
    the first best in ring order, w = k_w dir, v = v_max k(free) max(m, cos dir)."""
    free = list(ranges[:8])
    for _ in range(p.widen):
        free = [min(free[max(i - 1, 0):i + 2]) for i in range(8)]
    scores = [min(r, p.range_cap) - p.goal_bias * abs(math.radians(a) - bearing) for r, a in zip(free, AXES_DEG)]
    j = scores.index(max(scores))
    d = free[j] if p.slow_on == "direction" else min(ranges[1:7])
    k = 1.0 if d >= p.d_slow else 0.0 if d <= p.d_stop else (d - p.d_stop) / (p.d_slow - p.d_stop)
    direction = math.radians(AXES_DEG[j])
    return v_max * k * max(p.min_speed_factor, math.cos(direction)), p.k_w * direction


@pytest.mark.parametrize("free_on", ["range", "path"])
def test_tied_plus_minus_10_deg_do_not_flip_the_turn(free_on):
    # the turn itself swings the goal's bearing across 0 (heading +-0.01 rad): plain, the choice flips
    # between +10 and -10 deg every cycle (w = +-0.1745 rad/s, the stall); committed, it keeps its side
    plain = ObstacleAvoidance(ObstacleAvoidanceParams(free_on=free_on), ROBOT)
    committed = ObstacleAvoidance(ObstacleAvoidanceParams(free_on=free_on, commit=True), ROBOT)
    headings = [0.01 * (-1) ** k for k in range(20)]
    w_plain = [plain.propose(sit(WALL, th))[1] for th in headings]
    w_committed = [committed.propose(sit(WALL, th))[1] for th in headings]
    ten = math.radians(10)
    assert w_plain == [-ten if th > 0 else ten for th in headings]  # bearing -th: the nearer of +-10 deg
    assert w_committed == [w_committed[0]] * 20 and abs(w_committed[0]) == ten
    assert w_committed[0] == -ten  # the first cycle chose as the plain law does (heading +0.01: right)


def test_the_other_side_wins_only_when_clearly_freer_and_the_side_is_forgotten_when_clear():
    p = ObstacleAvoidanceParams(commit=True, commit_margin=0.3, widen=0)  # widen 0: a direction = its sonar
    oa = ObstacleAvoidance(p, ROBOT)
    assert oa.propose(sit(WALL, 0.01))[1] < 0  # the tie, bearing -0.01 rad: committed to the right (-10 deg)

    def left_by(r3):  # +10 deg reads r3, -10 deg 0.41; bearing -0.01: scores r3 - 0.5 (0.1745 + 0.01)
        ranges = list(WALL)  # and 0.41 - 0.5 (0.1745 - 0.01): the left is better by r3 - 0.41 - 0.01
        ranges[3] = r3
        return ranges

    for r3 in (0.61, 0.70):  # better by 0.19, 0.28: the plain law turns left, committed stays right
        assert ObstacleAvoidance(ObstacleAvoidanceParams(widen=0), ROBOT).propose(sit(left_by(r3), 0.01))[1] > 0
        assert oa.propose(sit(left_by(r3), 0.01))[1] == -math.radians(10)
    assert oa.propose(sit(left_by(0.75), 0.01))[1] == math.radians(10)  # by 0.33 > 0.3: switches left
    assert oa.propose(sit(WALL, 0.01))[1] > 0  # and now keeps left at the tie
    # front clear (d_min >= commit_clear 1.0): forgotten, the plain choice
    clear = [MAX, 1.2, 1.1, 1.05, 1.05, 1.1, 1.2, MAX] + [MAX] * 8
    assert oa.propose(sit(clear, 0.01)) == reference(clear, -0.01, p)
    assert oa.propose(sit(WALL, 0.01))[1] < 0  # a fresh choice at the tie: right, as the plain law


def test_reset_forgets_the_side_and_the_cycle_resets_its_controllers():
    rb = load_rulebase(ROOT / "rules" / "paper.yaml")
    cycle = ControlCycle.from_rulebase(rb)
    oa = cycle.controllers[cycle.names.index("obstacle_avoidance")]
    oa.params = ObstacleAvoidanceParams(commit=True)  # the rule base's law, committed
    assert oa.propose(sit(WALL, 0.01))[1] < 0
    assert oa.propose(sit(WALL, -0.01))[1] < 0  # kept
    cycle.reset()
    assert oa.propose(sit(WALL, -0.01))[1] > 0  # forgotten: bearing +0.01 chooses +10 deg


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(0.1, MAX), min_size=16, max_size=16), st.floats(-math.pi, math.pi),
       st.integers(0, 3), st.sampled_from(["direction", "d_min"]))
def test_commit_off_is_the_plain_law_and_keeps_no_state(ranges, theta, widen, slow_on):
    p = ObstacleAvoidanceParams(widen=widen, slow_on=slow_on)
    oa = ObstacleAvoidance(p, ROBOT)
    s = sit(ranges, theta)
    first = oa.propose(s)
    oa.propose(sit(WALL, 0.3))  # an unrelated cycle in between changes nothing
    assert oa.propose(s) == first
    bearing = math.remainder(-theta, 2 * math.pi)
    v, w = reference(ranges, bearing, p)
    assert first[1] == w and math.isclose(first[0], v, rel_tol=1e-12, abs_tol=1e-15)
