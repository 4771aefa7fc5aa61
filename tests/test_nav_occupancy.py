"""Learned obstacle grid: the sonar model against hand geometry, exact decay, map walls, forgetting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from difnav_cli.errors import DifnavError
from difnav_cli.geometry import Pose
from difnav_cli.navigator.occupancy import LearnedGrid, OccupancyParams
from difnav_cli.sensing.sonar import SONAR_POSES

NO_ECHO = 5.0  # SonarParams().max_range
HALF_CONE = math.radians(15.0)


def ring(**readings: float) -> list[float]:
    """16 no-echo readings except those given as s3=1.2, ..."""
    out = [NO_ECHO] * 16
    for k, v in readings.items():
        out[int(k[1:])] = v
    return out


def grid(params: OccupancyParams | None = None, prior=None, size=(8.0, 6.0), origin=(-2.0, -3.0), res=0.05):
    shape = (int(round(size[1] / res)), int(round(size[0] / res)))
    return LearnedGrid(shape, res, origin, params or OccupancyParams(half_life=0.0), prior)


def centres(g: LearnedGrid) -> tuple[np.ndarray, np.ndarray]:
    """World (x, y) of the learned cells' centres, [iy, ix]."""
    ny, nx = g.log_odds().shape
    xs = g.origin[0] + (np.arange(nx) + 0.5) * g.cell
    ys = g.origin[1] + (np.arange(ny) + 0.5) * g.cell
    return np.meshgrid(xs, ys)


def transducer(pose: Pose, i: int) -> tuple[float, float, float]:
    sx, sy, h = SONAR_POSES[i]
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return pose.x + c * sx - s * sy, pose.y + s * sx + c * sy, pose.theta + h


def cone_geometry(g, pose, i):
    """Each learned cell centre's distance (m) from sonar i's transducer and angle (rad) off its axis."""
    X, Y = centres(g)
    tx, ty, th = transducer(pose, i)
    d = np.hypot(X - tx, Y - ty)
    off = np.abs(np.remainder(np.arctan2(Y - ty, X - tx) - th + math.pi, 2 * math.pi) - math.pi)
    return d, off


def test_wall_two_metres_ahead_marks_the_wall_and_clears_the_way():
    # a wall the map lacks at x = 2, seen by the +10 and -10 deg sonars (3, 4) of a robot at the origin
    g = grid()
    pose = Pose(0.0, 0.0, 0.0)
    r3 = (2.0 - SONAR_POSES[3][0]) / math.cos(SONAR_POSES[3][2])
    r4 = (2.0 - SONAR_POSES[4][0]) / math.cos(SONAR_POSES[4][2])
    g.update(pose, ring(s3=r3, s4=r4), 0.0)
    assert not g.blocked().any()  # one echo (0.85) is below the threshold (1.2)
    g.update(pose, ring(s3=r3, s4=r4), 0.1)
    b = g.blocked()
    X, Y = centres(g)
    L = g.log_odds()
    # the points of the wall on each axis lie in blocked cells
    for i, r in ((3, r3), (4, r4)):
        tx, ty, th = transducer(pose, i)
        px, py = tx + r * math.cos(th), ty + r * math.sin(th)
        ix, iy = g.cell_of(px - 1e-6, py)  # the cell just in front of the wall's surface
        assert L[iy, ix] == pytest.approx(2 * 0.85)
        # and everything on the axis from 0.3 m to a cell short of the wall was cleared twice
        for s in np.arange(0.3, r - 0.2, 0.05):
            jx, jy = g.cell_of(tx + s * math.cos(th), ty + s * math.sin(th))
            assert L[jy, jx] == pytest.approx(-2 * 0.4)
    bx = g.origin[0] + (np.nonzero(b)[1] + 0.5) * g.resolution  # blocked() is on the map's 0.05 m grid
    # every blocked cell lies on one of the two arcs (radius r about the transducer, 30 deg wide), which
    # touch the wall on their axes and bend back to x = 0.166 + 1.86 cos(25 deg) = 1.85 m at their edges
    assert b.any() and np.all(bx <= 2.15) and np.all(bx >= 0.166 + r3 * math.cos(math.radians(25)) - 0.1)
    by = g.origin[1] + (np.nonzero(b)[0] + 0.5) * g.resolution
    # and within the two cones: |y| <= tan(25 deg) * 1.9 m + a cell
    assert np.all(np.abs(by) <= math.tan(math.radians(25)) * 1.9 + 0.1)
    assert np.ptp(by) >= 2 * math.tan(math.radians(20)) * 1.8  # the arcs span both cones
    # nothing behind the wall (no ray goes through it) or off the cones changed
    assert np.all(L[X > 2.2] == 0.0)
    assert np.all(L[np.abs(np.arctan2(Y, X)) > math.radians(28)] == 0.0)


@settings(max_examples=300, deadline=None)
@given(x=st.floats(-1.0, 1.0), y=st.floats(-1.0, 1.0), theta=st.floats(-math.pi, math.pi),
       i=st.integers(0, 15), r=st.floats(0.4, 4.5))
def test_one_reading_against_the_cone_geometry(x, y, theta, i, r):
    # every cell clearly inside the cleared cone loses `miss`, clearly on the arc gains `hit`, clearly
    # outside both is untouched. "Clearly": away from each boundary by more than the tables' quantisation
    # (heading bins of 1 deg; the transducer taken at a quarter-cell point, <= 0.036 m off at 0.1 m cells;
    # distances counted in steps of c / 8 = 0.0125 m): 0.05 m, and the angle that 0.05 m subtends
    p = OccupancyParams(half_life=0.0, footprint=0.0)
    g = grid(p, size=(12.0, 12.0), origin=(-6.0, -6.0))  # every cone within the grid
    pose = Pose(x, y, theta)
    g.update(pose, ring(**{f"s{i}": r}), 0.0)
    L = g.log_odds()
    d, off = cone_geometry(g, pose, i)
    eps = 0.05
    ang = math.radians(0.5) + np.arcsin(np.minimum(1.0, eps / np.maximum(d, eps)))
    inside = off < HALF_CONE - ang
    outside = off > HALF_CONE + ang
    c = g.cell
    clear_to = min(r - c / 2, p.max_range)
    assert np.all(L[inside & (d < clear_to - eps)] == -p.miss)
    if r <= p.max_range:
        arc = inside & (d > r - c / 2 + eps) & (d < r + c - eps)
        assert np.all(L[arc] == p.hit)  # (may be empty: the band is 0.05 m wide once the margins are off)
        far = r + c + eps
    else:
        assert not (L > 0).any()  # beyond max_range: nothing marked
        far = clear_to + eps
    assert np.all(L[outside | (d > far)] == 0.0)
    assert (L != 0).any()


def test_no_echo_clears_nothing_and_far_echoes_clear_only_up_to_max_range():
    g = grid()
    for t in range(20):
        g.update(Pose(0.0, 0.0, 0.3), [NO_ECHO] * 16, 0.1 * t)
    assert np.all(g.log_odds() == 0.0)
    assert not g.blocked().any()
    # an echo at 4.5 m (beyond max_range 3 m): the cone is cleared to 3 m, no further, and nothing marked
    g.update(Pose(0.0, 0.0, 0.0), ring(s3=4.5), 2.0)
    L = g.log_odds()
    d, off = cone_geometry(g, Pose(0.0, 0.0, 0.0), 3)
    assert not (L > 0).any()
    assert np.all(L[d > 3.0 + 0.05] == 0.0)
    assert np.all(L[(d < 2.9) & (d > 0.5) & (off < math.radians(10))] == -0.4)


def test_decay_is_exponential_with_the_half_life():
    h = 10.0
    g = grid(OccupancyParams(half_life=h))
    g.mark(1.0, 1.0, 0.0, t=0.0)  # log-odds = clamp 3.5
    ix, iy = g.cell_of(1.0, 1.0)
    for t in (0.0, 5.0, 10.0, 37.0, 100.0, 300.0):
        g.update(Pose(-1.0, -2.0, math.pi), [NO_ECHO] * 16, t)  # no evidence, the clock moves on
        assert g.log_odds()[iy, ix] == pytest.approx(3.5 * 0.5 ** (t / h), rel=1e-12)
    assert g.log_odds()[iy, ix] < 1e-8  # back at the prior after 30 half-lives
    # blocked while 3.5 * 0.5^(t/h) > 1.2, i.e. until t = h log2(3.5/1.2)
    g2 = grid(OccupancyParams(half_life=h))
    g2.mark(1.0, 1.0, 0.0, t=0.0)
    t_cross = h * math.log2(3.5 / 1.2)
    g2.update(Pose(-1.0, -2.0, math.pi), [NO_ECHO] * 16, t_cross - 0.01)
    assert g2.blocked().sum() == 4  # one 0.1 m learned cell = 2 x 2 map cells
    g2.update(Pose(-1.0, -2.0, math.pi), [NO_ECHO] * 16, t_cross + 0.01)
    assert not g2.blocked().any()


def test_decay_stays_exact_across_the_rescaling_of_stored_values():
    # the stored values are rescaled every 256 half-lives; a mark after that decays from the clamp again
    g = grid(OccupancyParams(half_life=1.0))
    g.mark(0.5, 0.5, 0.0, t=0.0)
    g.mark(1.5, 0.5, 0.0, t=300.0)
    ax, ay = g.cell_of(0.5, 0.5)
    bx, by = g.cell_of(1.5, 0.5)
    assert g.log_odds()[ay, ax] == pytest.approx(3.5 * 0.5 ** 300, rel=1e-9)
    assert g.log_odds()[by, bx] == pytest.approx(3.5, rel=1e-12)
    g.update(Pose(-1.0, -2.0, math.pi), [NO_ECHO] * 16, 302.0)
    assert g.log_odds()[by, bx] == pytest.approx(3.5 / 4, rel=1e-12)


def test_map_walls_are_never_cleared_nor_learned():
    res = 0.05
    shape = (120, 160)
    prior = np.zeros(shape, dtype=bool)
    prior[:, 60:62] = True  # a wall at x in [1.0, 1.1) (origin -2, -3)
    g = LearnedGrid(shape, res, (-2.0, -3.0), OccupancyParams(half_life=0.0), prior)
    # readings "through" the wall (as a drifting pose would give) clear the cone to 2.5 m, many times
    for t in range(50):
        g.update(Pose(0.0, 0.0, 0.0), ring(s3=2.5, s4=2.5), 0.1 * t)
    assert np.array_equal(g.occupied()[prior], np.ones(prior.sum(), dtype=bool))
    b = g.blocked()
    assert b.any() and not (b & prior).any()  # blocked() is the learned obstacles (the 2.5 m arcs) only
    assert np.all(g.origin[0] + (np.nonzero(b)[1] + 0.5) * res > 2.0)
    # echoes on the wall itself do not make it a learned obstacle either
    for t in range(5):
        g.update(Pose(0.0, 0.0, 0.0), ring(s3=(1.0 - 0.166) / math.cos(math.radians(10))), 10 + 0.1 * t)
    assert not (g.blocked() & prior).any()
    assert np.all(np.isnan(g.log_odds()[:, 30]))  # the learned cells holding the wall are not learned
    g.mark(1.05, 0.0, 0.3)
    assert not (g.blocked() & prior).any() and np.all(g.occupied()[prior])
    new = g.take_new_blocked()
    assert len(new) and np.all(np.abs(new[:, 0] - 1.05) > 0.05)  # the wall's cells are not reported


def test_a_moved_box_is_forgotten_once_the_sonar_sees_past_it():
    g = grid()
    pose = Pose(0.0, 0.0, 0.0)
    for t in range(10):  # a box 1 m ahead, in sonar 3's cone only
        g.update(pose, ring(s3=0.85), 0.1 * t)
    box = g.blocked()
    assert box.any()
    L = g.log_odds()
    assert np.all(L[L > 0] == 3.5)  # ten echoes (8.5) clamped to 3.5
    # the box leaves: sonar 3 sees the wall 2.5 m away. Each ring takes 0.4 from every cell it clears:
    # 3.5 - 5 * 0.4 = 1.5 > 1.2 (still blocked), 3.5 - 6 * 0.4 = 1.1 (forgotten)
    for t in range(5):
        g.update(pose, ring(s3=2.5), 1.0 + 0.1 * t)
    assert (g.blocked() & box).sum() == box.sum()
    g.update(pose, ring(s3=2.5), 1.5)
    assert not (g.blocked() & box).any()


def test_overlap_policy_when_one_sonar_clears_what_another_marks():
    # sonars 3 and 4 (+-10 deg) overlap in -5..5 deg: 4 sees an echo at 1.5 m, 3 sees past it to 2.5 m
    pose = Pose(0.0, 0.0, 0.0)
    for overlap, expect in (("clear", -0.4), ("hit", 0.85)):
        g = grid(OccupancyParams(half_life=0.0, overlap=overlap))
        g.update(pose, ring(s3=2.5, s4=1.5), 0.0)
        tx, ty, th = transducer(pose, 4)
        # straight ahead of transducer 4 (10 deg off its axis): on its arc, and 2 deg off 3's axis toward
        # 4, so in the cone that 3 clears up to 2.45 m
        ix, iy = g.cell_of(tx + 1.53, ty)
        assert g.log_odds()[iy, ix] == pytest.approx(expect)


def test_mark_and_new_blocked_cells():
    g = grid()
    assert g.version == 0 and len(g.take_new_blocked()) == 0
    g.mark(1.0, 1.0, 0.2)
    new = g.take_new_blocked()
    # learned cells (0.1 m) with their centre within 0.2 m of (1, 1): centres at 0.05 + 0.1 k
    ks = np.arange(-3, 3) * 0.1 + 0.05
    want = {(round(1.0 + a, 2), round(1.0 + b, 2)) for a in ks for b in ks if a * a + b * b <= 0.04 + 1e-12}
    assert {(round(x, 2), round(y, 2)) for x, y in new} == want
    assert g.version == 1
    assert len(g.take_new_blocked()) == 0  # taken
    g.mark(1.0, 1.0, 0.2)  # already blocked: nothing new
    assert g.version == 1 and len(g.take_new_blocked()) == 0
    b = g.blocked()
    assert b.sum() == 4 * len(want)  # each learned cell is 2 x 2 map cells
    g.mark_points(np.array([[-1.02, 2.02], [-1.07, 2.08], [50.0, 50.0]]))  # two in one cell, one off the grid
    assert len(g.take_new_blocked()) == 1 and g.version == 2


def test_echoes_report_new_obstacles_once_when_they_cross_the_threshold():
    g = grid()
    pose = Pose(0.0, 0.0, 0.0)
    g.update(pose, ring(s3=1.5), 0.0)
    assert len(g.take_new_blocked()) == 0 and g.version == 0  # 0.85 < 1.2
    g.update(pose, ring(s3=1.5), 0.1)
    new = g.take_new_blocked()
    assert len(new) and g.version == 1
    # the reported centres are those of the cells now above the threshold (2 x 0.85), each once
    reported = {g.cell_of(x, y) for x, y in new}
    iy, ix = np.nonzero(g.log_odds() > 1.2)
    assert len(reported) == len(new) and reported == set(zip(ix.tolist(), iy.tolist()))
    g.update(pose, ring(s3=1.5), 0.2)
    assert len(g.take_new_blocked()) == 0 and g.version == 1


def test_the_robots_own_cells_are_never_obstacles():
    g = grid()
    g.mark(0.0, 0.0, 0.5)
    g.update(Pose(0.0, 0.0, 0.0), [NO_ECHO] * 16, 0.0)
    X, Y = centres(g)
    L = g.log_odds()
    assert np.all(L[np.hypot(X, Y) <= 0.2] == 0.0)
    assert np.all(L[(np.hypot(X, Y) > 0.25) & (np.hypot(X, Y) <= 0.45)] == 3.5)


def test_near_and_beyond_the_edges():
    g = grid(OccupancyParams(half_life=0.0, footprint=0.0))
    # the robot at the grid's lower-left corner looking out: its cones run off the grid, nothing wraps round
    assert g.update(Pose(-2.0, -3.0, math.radians(-135)), [1.0] * 16, 0.0)
    L = g.log_odds()
    X, Y = centres(g)
    assert np.all(L[np.hypot(X + 2.0, Y + 3.0) > 1.5] == 0.0)
    assert (L != 0).any()
    assert not g.update(Pose(-10.0, 0.0, 0.0), [1.0] * 16, 0.1)  # far off the grid: skipped
    assert not g.update(Pose(float("nan"), 0.0, 0.0), [1.0] * 16, 0.2)


def test_coarse_cells_and_map_resolution_outputs():
    g = grid(OccupancyParams(half_life=0.0, cell_size=0.0))  # the map's own 0.05 m cells
    assert g.cell == 0.05 and g.log_odds().shape == g.shape
    g.mark(0.01, 0.01, 0.0)
    assert g.blocked().sum() == 1
    g3 = LearnedGrid((101, 99), 0.05, (0.0, 0.0), OccupancyParams(cell_size=0.15))
    assert g3.k == 3 and g3.log_odds().shape == (34, 33)
    g3.mark(4.9, 5.0, 0.0)  # the last learned cell, cut by the map's edge
    b = g3.blocked()
    assert b.shape == (101, 99) and b.sum() == 2 * 3 and b[99:, 96:].all()


def test_period_skips_updates_and_bad_parameters_are_refused():
    g = grid(OccupancyParams(half_life=0.0, period=0.2))
    pose = Pose(0.0, 0.0, 0.0)
    assert g.update(pose, ring(s3=1.5), 0.0)
    assert not g.update(pose, ring(s3=1.5), 0.1)
    assert g.update(pose, ring(s3=1.5), 0.2)
    assert g.log_odds().max() == pytest.approx(1.7)
    g.reset()
    assert g.update(pose, ring(s3=1.5), 0.0) and g.log_odds().max() == pytest.approx(0.85)
    with pytest.raises(DifnavError, match="threshold < clamp"):
        grid(OccupancyParams(threshold=4.0))
    with pytest.raises(ValueError, match="shape"):
        LearnedGrid((10, 10), 0.05, (0.0, 0.0), None, np.zeros((10, 11), dtype=bool))


def test_forget_returns_every_cell_to_the_prior_and_counts_as_a_change():
    prior = np.zeros((120, 160), dtype=bool)
    prior[:, 60:62] = True
    g = LearnedGrid((120, 160), 0.05, (-2.0, -3.0), OccupancyParams(half_life=0.0), prior)
    g.mark(0.0, 1.0, 0.3)
    g.update(Pose(0.0, 0.0, 0.0), ring(s3=0.8), 0.0)
    v = g.version
    g.forget()
    assert g.version == v + 1 and not g.blocked().any() and len(g.take_new_blocked()) == 0
    L = g.log_odds()
    # the wall's column of learned cells and the column touching it on each side (f167db9: a learned cell
    # touching a map wall is the wall's)
    assert np.all(L[~np.isnan(L)] == 0.0) and np.isnan(L).sum() == 3 * (120 // 2)
    assert np.array_equal(g.occupied(), prior)


def test_version_counts_obstacles_that_went_away_within_a_second():
    g = grid(OccupancyParams(half_life=2.0))
    pose = Pose(0.0, 0.0, 0.0)
    g.mark(-1.0, 2.0, 0.2, t=0.0)  # out of every cone; decays below 1.2 at 2 log2(3.5 / 1.2) = 3.09 s
    for t in range(10):  # a box 0.85 m ahead of sonar 3, seen from t = 0 to 0.9
        g.update(pose, ring(s3=0.85), 0.1 * t)
    v = g.version
    assert v == 2  # the mark, then the box at its second echo
    # from t = 1.0 sonar 3 sees past it (4 m: clears to 3 m, marks nothing); the sweeps run at 1.0, 2.0, ...
    for t in range(10, 20):
        g.update(pose, ring(s3=4.0), 0.1 * t)
    b = g.blocked()
    assert not b[:, 40:].any() and b[:, :40].any()  # x > 0: the box is gone; the disc (x = -1 m) is left
    assert g.version == v  # not counted before the next sweep
    g.update(pose, ring(s3=4.0), 2.0)
    assert g.version == v + 1
    for t in range(21, 31):
        g.update(pose, ring(s3=4.0), 0.1 * t)
    assert g.version == v + 1 and g.blocked().any()  # the disc is still blocked at t = 3.0
    for t in range(31, 41):
        g.update(pose, ring(s3=4.0), 0.1 * t)
    assert not g.blocked().any() and g.version == v + 2  # decayed at 3.09 s, counted at the sweep of 4.0
