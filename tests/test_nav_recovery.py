"""Stuck detection and recovery: every transition from a scripted run, timed from the parameters."""

from __future__ import annotations

import math

import pytest

from difnav_cli.geometry import Pose
from difnav_cli.navigator.recovery import (BACK_OFF, FOLLOW, REPLAN, ROTATE, STUCK, Recovery, RecoveryParams,
                                           freest_direction, rear_free_travel)
from difnav_cli.params import RobotParams

DT = 0.1
# front blocked at 0.3 m, the left side freest (sonars 14, 15 at 2.5 m, 0 at 2.0 m), the rear open
BLOCKED_AHEAD = [2.0, 0.3, 0.3, 0.3, 0.3, 0.3, 0.3, 1.0, 1.0, 1.5, 1.5, 1.5, 1.5, 1.5, 2.5, 2.5]
REAR_BLOCKED = BLOCKED_AHEAD[:11] + [0.2, 0.2] + BLOCKED_AHEAD[13:]


def times(t0: float, t1: float):
    """Cycle times t0, t0 + 0.1, ... < t1 + 1e-9, as k / 10 (no accumulated rounding)."""
    k0, k1 = round(t0 * 10), round(t1 * 10)
    return [k / 10 for k in range(k0, k1 + 1)]


def events_of(directives, name):
    return [e for d in directives for e in d.events if e[0] == name]


def test_freest_sector_of_the_whole_ring():
    # sonar 15 (+90 deg, rear left): min(r14, r15, r0) = 2.0 beats sonar 14's min(r13, r14, r15) = 1.5
    assert freest_direction(BLOCKED_AHEAD) == (15, pytest.approx(math.pi / 2))
    ring = [1.0] * 16
    ring[9] = ring[10] = ring[11] = 3.0  # a gap behind on the right, three sonars wide
    assert freest_direction(ring)[0] == 10
    ring[13] = 4.0  # one long beam beside an obstacle is no way for a 0.5 m body...
    assert freest_direction(ring)[0] == 10
    assert freest_direction(ring, widen=0)[0] == 13  # ...unless sectors are not widened
    # the ring wraps: 15 and 0 are neighbours
    ring = [0.5] * 16
    ring[15] = ring[0] = ring[1] = 3.0
    assert freest_direction(ring)[0] == 0
    # ties go to the smallest turn from `prefer`, then to the lower index
    assert freest_direction([5.0] * 16)[0] == 3  # +10 and -10 deg tie: the lower index
    assert freest_direction([5.0] * 16, prefer=math.radians(-165))[0] == 11  # -170 deg is nearest
    with pytest.raises(ValueError, match="16"):
        freest_direction([1.0] * 8)


def test_rear_free_travel_from_hand_geometry():
    # nothing near behind: no hit point in the body's strip
    assert rear_free_travel([5.0] * 16, 0.25) == math.inf
    # sonars 11, 12 (-170, 170 deg at x = -0.255 m) read 0.2 m: the nearest point, 15 deg off their axes,
    # lies 0.255 + 0.2 cos(5 deg) behind and 0.027 + 0.2 sin(-5 deg) aside: met after 0.2044 m
    ring = [5.0] * 16
    ring[11] = ring[12] = 0.2
    assert rear_free_travel(ring, 0.25) == pytest.approx(0.20442, abs=1e-5)
    # a wall 2 m behind: sonar 11's edge at 175 deg meets it 2.247 m back, 0.147 m aside: 2.0454 m
    ring = [5.0] * 16
    ring[11] = 2.0
    assert rear_free_travel(ring, 0.25) == pytest.approx(2.04540, abs=1e-5)


class Run:
    """Drives a Recovery with a scripted cost-to-go and ranges; the pose follows a script or the commands."""

    def __init__(self, params=None, robot=None):
        self.rec = Recovery(params or RecoveryParams(), robot or RobotParams())
        self.pose = Pose(0.0, 0.0, 0.0)
        self.log = []

    def step(self, t, cost, ranges, pose=None, integrate=False):
        if pose is not None:
            self.pose = pose
        d = self.rec.update(t, cost, ranges, self.pose)
        self.log.append((t, d))
        if integrate and d.command is not None:
            v, w = d.command
            p = self.pose
            self.pose = Pose(p.x + v * DT * math.cos(p.theta), p.y + v * DT * math.sin(p.theta), p.theta + w * DT)
        return d


def test_every_transition_at_the_times_the_parameters_give():
    p = RecoveryParams()  # window 5 s, rotate_time 6 s, back off 0.3 m at 0.1 m/s
    run = Run(p)
    # FOLLOW while the cost-to-go falls by >= 0.2 m within every 5 s window (here 0.25 m every 4 s)
    for t in times(0.0, 12.0):
        d = run.step(t, 20.0 - 0.25 * math.floor(t / 4.0), BLOCKED_AHEAD)
        assert d.state == FOLLOW and d.command is None and d.events == ()
    # then nothing: the last progress was at t = 12.0, so the recovery starts at 12.0 + 5.0, not before
    for t in times(12.1, 16.9):
        assert run.step(t, 19.25, BLOCKED_AHEAD).state == FOLLOW
    d = run.step(17.0, 19.25, BLOCKED_AHEAD)
    assert d.state == ROTATE and d.events == (("recovery_start", 17.0, "no_progress"),)
    assert d.command == (0.0, 0.8)  # toward +90 deg (sonar 15): left, at rotate_speed
    assert d.tries == 1
    # the heading stays put: the turn times out after rotate_time = 6 s, then BACK_OFF (the rear is open)
    for t in times(17.1, 22.9):
        d = run.step(t, 19.25, BLOCKED_AHEAD)
        assert d.state == ROTATE and d.command == (0.0, 0.8)
    d = run.step(23.0, 19.25, BLOCKED_AHEAD)
    assert d.state == BACK_OFF and d.command == (-0.1, 0.0)
    # backing off at 0.1 m/s as commanded: 0.3 m after 3 s
    for k in range(1, 30):
        d = run.step(23.0 + k / 10, 19.25, BLOCKED_AHEAD, Pose(-0.01 * k, 0.0, 0.0))
        assert d.state == BACK_OFF, k
    d = run.step(26.0, 19.25, BLOCKED_AHEAD, Pose(-0.3, 0.0, 0.0))
    # REPLAN: mark the disc just ahead of where it was stuck (origin, heading 0): centre 0.25 + 0.25 m ahead
    assert d.state == REPLAN and d.command == (0.0, 0.0)
    assert d.events == (("mark_blocked", 0.5, 0.0, 0.25), ("replan", 26.0))
    # FOLLOW on the new route (longer: 19 m); progress is measured on it from now
    d = run.step(26.1, 19.0, BLOCKED_AHEAD)
    assert d.state == FOLLOW and d.command is None
    for t in times(26.2, 31.0):
        assert run.step(t, 19.0, BLOCKED_AHEAD).state == FOLLOW
    assert run.step(31.1, 19.0, BLOCKED_AHEAD).state == ROTATE  # 26.1 + 5 s
    assert run.rec.tries == 2


def test_rotate_ends_when_facing_the_freest_sector():
    run = Run()
    for t in times(0.0, 4.9):
        run.step(t, 10.0, BLOCKED_AHEAD)
    d = run.step(5.0, 10.0, BLOCKED_AHEAD, Pose(1.0, 2.0, 0.5))
    assert d.state == ROTATE
    # target heading 0.5 + pi/2; 0.2 rad short of it the turn goes on (tolerance 0.15), slower (2 err)
    d = run.step(5.1, 10.0, BLOCKED_AHEAD, Pose(1.0, 2.0, 0.5 + math.pi / 2 - 0.2))
    assert d.state == ROTATE and d.command == (0.0, pytest.approx(0.4))
    d = run.step(5.2, 10.0, BLOCKED_AHEAD, Pose(1.0, 2.0, 0.5 + math.pi / 2 - 0.1))
    assert d.state == BACK_OFF


def test_turning_on_the_commands_reaches_the_sector_and_respects_the_robots_limits():
    robot = RobotParams(v_max=0.05, w_max=0.5)
    run = Run(RecoveryParams(backoff_distance=0.1), robot)
    for t in times(0.0, 4.9):
        run.step(t, 10.0, BLOCKED_AHEAD)
    states = [run.step(t, 10.0, BLOCKED_AHEAD, integrate=True) for t in times(5.0, 12.0)]
    for d in states:
        if d.command is not None:
            assert abs(d.command[0]) <= 0.05 and abs(d.command[1]) <= 0.5
    assert states[0].command == (0.0, 0.5)
    assert any(d.state == BACK_OFF and d.command == (-0.05, 0.0) for d in states)
    assert any(d.state == REPLAN for d in states)
    # it turned to within the tolerance of +90 deg (and no timeout: pi/2 at <= 0.5 rad/s takes < 6 s)
    ends = [t for t, d in run.log if d.state == BACK_OFF]
    assert ends[0] < 5.0 + 6.0


def test_back_off_is_skipped_when_the_rear_is_blocked():
    run = Run()
    for t in times(0.0, 4.9):
        run.step(t, 10.0, REAR_BLOCKED)
    run.step(5.0, 10.0, REAR_BLOCKED)
    d = run.step(5.1, 10.0, REAR_BLOCKED, Pose(0.0, 0.0, math.pi / 2))  # facing the sector
    assert d.state == REPLAN
    assert [e[0] for e in d.events] == ["back_off_skipped", "mark_blocked", "replan"]
    assert d.events[0][2] == pytest.approx(0.20442, abs=1e-5)  # < 0.3 + 0.15 m
    # the mark is ahead of where it was stuck (heading 0), not of where it turned to
    assert d.events[1] == ("mark_blocked", 0.5, 0.0, 0.25)


def test_back_off_stops_when_the_rear_closes():
    run = Run()
    for t in times(0.0, 4.9):
        run.step(t, 10.0, BLOCKED_AHEAD)
    run.step(5.0, 10.0, BLOCKED_AHEAD)
    assert run.step(5.1, 10.0, BLOCKED_AHEAD, Pose(0.0, 0.0, math.pi / 2)).state == BACK_OFF
    assert run.step(5.2, 10.0, BLOCKED_AHEAD, Pose(0.0, -0.01, math.pi / 2)).state == BACK_OFF
    closing = [5.0] * 16
    closing[11] = closing[12] = 0.05  # something 0.06 m behind the body
    assert rear_free_travel(closing, 0.25) < 0.15
    assert run.step(5.3, 10.0, closing, Pose(0.0, -0.02, math.pi / 2)).state == REPLAN


def test_stuck_after_exactly_max_tries_failed_recoveries():
    # rotate never reaches its sector (6 s timeout), back-off skipped: each recovery takes 6 s, then
    # REPLAN (one cycle), then FOLLOW measures progress again from the next cycle for 5 s
    run = Run(RecoveryParams(max_tries=3))
    ds = [run.step(t, 10.0, REAR_BLOCKED) for t in times(0.0, 60.0)]
    starts = [e[1] for e in events_of(ds, "recovery_start")]
    assert starts == pytest.approx([5.0, 16.1, 27.2])  # 5 + (6 + 0.1 + 5) k
    assert [e[1] for e in events_of(ds, "replan")] == pytest.approx([11.0, 22.1, 33.2])
    assert [e[1] for e in events_of(ds, "stuck")] == pytest.approx([38.3])
    k = [round(t * 10) for t, d in run.log if d.state == STUCK]
    assert k[0] == 383 and all(d.state == STUCK and d.command == (0.0, 0.0) for _, d in run.log[383:])
    assert len(events_of(ds, "stuck")) == 1  # reported once


def test_progress_between_recoveries_resets_the_count():
    run = Run(RecoveryParams(max_tries=2))
    cost = 10.0
    ds = []
    for t in times(0.0, 80.0):
        if abs(t - 24.0) < 1e-9:
            cost -= 0.25  # real progress after two recoveries (starts 5.0, 16.1)
        ds.append(run.step(t, cost, REAR_BLOCKED))
    starts = [e[1] for e in events_of(ds, "recovery_start")]
    # recoveries at 5.0 and 16.1; progress at 24.0; then two more (29.0, 40.1) before STUCK at 51.2
    assert starts == pytest.approx([5.0, 16.1, 29.0, 40.1])
    assert [e[1] for e in events_of(ds, "stuck")] == pytest.approx([51.2])


def test_a_replanned_route_is_neither_progress_nor_setback():
    # a shorter route (10 -> 7 m, on the spot) is no progress: the clock runs on from the last progress
    run = Run()
    for t in times(0.0, 2.0):
        run.step(t, 10.0, BLOCKED_AHEAD)
    run.rec.rebase()
    for t in times(2.1, 4.9):
        assert run.step(t, 7.0, BLOCKED_AHEAD).state == FOLLOW
    assert run.step(5.0, 7.0, BLOCKED_AHEAD).state == ROTATE
    # a longer route (10 -> 15 m) is no setback: 0.25 m along it is progress
    run = Run()
    run.step(0.0, 10.0, BLOCKED_AHEAD)
    run.rec.rebase()
    run.step(1.0, 15.0, BLOCKED_AHEAD)
    run.step(4.0, 14.75, BLOCKED_AHEAD)  # progress at 4.0
    assert run.step(8.9, 14.75, BLOCKED_AHEAD).state == FOLLOW
    assert run.step(9.0, 14.75, BLOCKED_AHEAD).state == ROTATE
    # replanned every second while creeping at 0.1 m/s: the jumps are 0 and the creep adds up to progress
    run = Run()
    for k in range(0, 121):
        t = k / 10
        if k % 10 == 0:
            run.rec.rebase()
        assert run.step(t, 10.0 - 0.01 * k, BLOCKED_AHEAD).state == FOLLOW
    # two routes swapped on the spot (10 m / 12 m) are no progress
    run = Run()
    states = []
    for k in range(0, 51):
        run.rec.rebase()
        states.append(run.step(k / 10, 10.0 if k % 2 else 12.0, BLOCKED_AHEAD).state)
    assert states[:50] == [FOLLOW] * 50 and states[50] == ROTATE


def test_no_route_is_no_progress_and_reset_starts_over():
    run = Run()
    for t in times(0.0, 4.9):
        assert run.step(t, math.inf, BLOCKED_AHEAD).state == FOLLOW
    assert run.step(5.0, float("nan"), BLOCKED_AHEAD).state == ROTATE
    run.rec.reset()
    assert run.rec.state == FOLLOW and run.rec.tries == 0
    assert run.step(5.1, 3.0, BLOCKED_AHEAD).state == FOLLOW
    assert run.step(10.0, 3.0, BLOCKED_AHEAD).state == FOLLOW  # 4.9 s after the reset
    assert run.step(10.1, 3.0, BLOCKED_AHEAD).state == ROTATE


def test_backoff_first_order():
    run = Run(RecoveryParams(backoff_first=True))
    for t in times(0.0, 4.9):
        run.step(t, 10.0, BLOCKED_AHEAD)
    d = run.step(5.0, 10.0, BLOCKED_AHEAD)
    assert d.state == BACK_OFF and d.events == (("recovery_start", 5.0, "no_progress"),)
    d = run.step(5.1, 10.0, BLOCKED_AHEAD, Pose(-0.3, 0.0, 0.0))
    assert d.state == ROTATE and d.command == (0.0, 0.8)
    d = run.step(5.2, 10.0, BLOCKED_AHEAD, Pose(-0.3, 0.0, math.pi / 2))
    assert d.state == REPLAN and d.events[-2:] == (("mark_blocked", 0.5, 0.0, 0.25), ("replan", 5.2))
