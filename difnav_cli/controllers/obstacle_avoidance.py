"""Obstacle-avoidance controller (DESIGN §6): steer to the freest frontal direction, biased to the goal."""

from __future__ import annotations

import math
from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation
from difnav_cli.sensing.sonar import FRONT, SONAR_POSES

_TAU = 2.0 * math.pi


@dataclass(frozen=True)
class ObstacleAvoidanceParams:
    """Obstacle avoidance (DESIGN §6): turn gain, the speed law, how directions are scored, the committed side."""

    k_w: float = param(1.0, unit="1/s", gt=0.0, doc="turn gain toward the chosen direction: w = k_w * direction")
    d_slow: float = param(0.6, unit="m", gt=0.0, doc="start slowing down below this frontal distance")
    d_stop: float = param(0.25, unit="m", ge=0.0, doc="frontal distance at which v reaches 0")
    range_cap: float = param(2.0, unit="m", gt=0.0, doc="ranges are capped at this when scoring directions")
    goal_bias: float = param(0.5, unit="1/rad", ge=0.0, doc="score = min(range, cap) - goal_bias |direction - goal bearing|")
    min_speed_factor: float = param(0.2, unit="1", ge=0.0, le=1.0, doc="v is scaled by max(this, cos(direction))")
    widen: int = param(1, unit="sonars", ge=0, le=3,
                       doc="a direction is as free as the least range over it and this many neighbouring front "
                           "sonars each side (the body is 0.5 m wide); 0 = its own sonar only")
    slow_on: str = param("direction", choices=("direction", "d_min"),
                         doc="distance that sets the speed: the chosen direction's freeness (see free_on), or "
                             "d_min (the least frontal reading; stalls beside an obstacle that is not in the way)")
    free_on: str = param("range", choices=("range", "path"),
                         doc="how free a direction is: its (widened) sonar range, or path, the free travel of "
                             "the body along it before it meets a front sonar's hit point (sees an obstacle at "
                             "+-30 deg, 0.25 m away, in the body's way, which a widened range misses)")
    path_margin: float = param(0.05, unit="m", ge=0.0,
                               doc="free_on path: the body is taken as a disc of radius robot.radius + this")
    commit: bool = param(False,
                         doc="keep turning to the side (left/right) chosen last while the front is blocked, "
                             "unless the other side's best score beats it by commit_margin: ends the stall where "
                             "the +-10 deg directions tie and the goal's bearing flips the choice every cycle")
    commit_margin: float = param(0.3, unit="m", ge=0.0,
                                 doc="commit: how much better (in score, m) the other side must be to switch")
    commit_clear: float = param(1.0, unit="m", gt=0.0,
                                doc="commit: the side is forgotten once the least frontal reading d_min is at least this")


#: Axis direction (rad) and its cosine for each front sonar 0..7 (+90 .. -90 deg), in ring order.
_DIRECTIONS = tuple((SONAR_POSES[i][2], math.cos(SONAR_POSES[i][2])) for i in FRONT)
#: commit: +1 for the directions left of the heading, -1 for those right of it
_SIDES = tuple(1 if d > 0.0 else -1 for d, _ in _DIRECTIONS)
assert FRONT == tuple(range(len(FRONT)))  # propose() zips the ring's first sonars with _DIRECTIONS


def speed_factor(d: float, d_slow: float, d_stop: float) -> float:
    """1 at d >= d_slow, 0 at d <= d_stop, linear in between (a step if d_slow <= d_stop)."""
    if d >= d_slow:
        return 1.0
    if d <= d_stop:
        return 0.0
    return (d - d_stop) / (d_slow - d_stop)


#: (x, y) of each front sonar and the unit vector of its axis, robot frame (m).
_FRONT_GEOM = tuple((SONAR_POSES[i][0], SONAR_POSES[i][1], math.cos(SONAR_POSES[i][2]), math.sin(SONAR_POSES[i][2]))
                    for i in FRONT)


def path_gap(ranges, direction: float, half_width: float) -> float:
    """Free travel (m, >= 0) of a disc of radius ``half_width`` centred on the robot's centre of
    rotation moving along ``direction`` (rad, robot frame) before it touches a front sonar's hit
    point (the point on the sonar's axis at its range). Hits off the disc's swept strip, or behind
    the centre, are not in the way; none in the way gives inf.

    A hit at (along, lateral) in the direction's frame with |lateral| < h is touched after
    along - sqrt(h^2 - lateral^2).
    """
    c, s = math.cos(direction), math.sin(direction)
    h2 = half_width * half_width
    best = math.inf
    for r, (x, y, ca, sa) in zip(ranges, _FRONT_GEOM):
        px = x + r * ca
        py = y + r * sa
        along = px * c + py * s
        if along <= 0.0:
            continue
        lat = py * c - px * s
        lat2 = lat * lat
        if lat2 < h2:
            gap = along - math.sqrt(h2 - lat2)
            if gap < best:
                best = gap
    return best if best > 0.0 else 0.0


def path_table(half_width: float) -> tuple[tuple[tuple[int, float, float, float, float, float, float], ...], ...]:
    """path_gap precomputed per direction of ``_DIRECTIONS``: for each front sonar that can be in
    the way, (sonar, along0, along1, lat0, lat1, r_lo, r_hi) with along = along0 + r along1,
    lat = lat0 + r lat1 (m) and (r_lo, r_hi) the ranges for which its hit is ahead and in the strip."""
    table = []
    for direction, _ in _DIRECTIONS:
        c, s = math.cos(direction), math.sin(direction)
        rows = []
        for i, (x, y, ca, sa) in enumerate(_FRONT_GEOM):
            a0, a1 = x * c + y * s, ca * c + sa * s
            l0, l1 = y * c - x * s, sa * c - ca * s
            lo, hi = 0.0, math.inf
            # |l0 + r l1| < h
            if abs(l1) < 1e-12:
                if abs(l0) >= half_width:
                    continue
            else:
                r1, r2 = (-half_width - l0) / l1, (half_width - l0) / l1
                lo, hi = max(lo, min(r1, r2)), min(hi, max(r1, r2))
            # a0 + r a1 > 0
            if abs(a1) < 1e-12:
                if a0 <= 0.0:
                    continue
            elif a1 > 0.0:
                lo = max(lo, -a0 / a1)
            else:
                hi = min(hi, -a0 / a1)
            if lo < hi:
                rows.append((i, a0, a1, l0, l1, lo, hi))
        table.append(tuple(rows))
    return tuple(table)


def erode(r: list[float]) -> list[float]:
    """Least of each element and its neighbours (window 3; 2 at the ends)."""
    pair = [a if a < b else b for a, b in zip(r, r[1:])]  # min(r[i], r[i+1])
    return [pair[0]] + [a if a < b else b for a, b in zip(pair, pair[1:])] + [pair[-1]]


@CONTROLLERS.register("obstacle_avoidance")
class ObstacleAvoidance(Controller):
    """Pick the front sonar direction maximising min(range, cap) - goal_bias |direction - goal bearing|,
    turn toward it (w = k_w direction) and slow down as the distance ahead shrinks.

    Two measured departures from DESIGN §6's literal default, both parameters (``widen: 0`` and
    ``slow_on: d_min`` restore it): in the office world with the noisy cone sonar the literal law
    reached the goal in 0 of 4 seeds: the robot steered at the box corner through a single free
    beam beside it, then stalled with d_min < d_stop because of an obstacle at +-50 deg that was
    not in its way, flipping between +-10 deg. Widening each direction by one neighbour on each
    side and slowing on the chosen direction's range gave 20 of 20.
    ``free_on: path`` (docs/TUNING.md) scores and slows on the body's free travel along each
    direction instead: the widened range missed a wall end at +30 deg, 0.25 m away, while the
    robot drove at full speed toward -10 deg and clipped it (open_room).
    Ties go to the first sonar in ring order (left first).
    ``commit`` (off by default, so rules/paper.yaml is unchanged) keeps the side chosen last while the
    front is blocked (hysteresis of ``commit_margin``); the side is the controller's only state, and
    ``reset`` (called by ControlCycle.reset) forgets it.
    """

    Params = ObstacleAvoidanceParams

    def __init__(self, params, robot):
        super().__init__(params, robot)
        self._half_width = robot.radius + params.path_margin
        self._table = path_table(self._half_width) if params.free_on == "path" else ()
        self._side = 0  # commit: the side turned to last (+1 left, -1 right), 0 = none

    def reset(self) -> None:
        """Start of a run: no side committed to."""
        self._side = 0

    def propose(self, situation: Situation) -> tuple[float, float]:
        p = self.params
        pose = situation.pose
        gx, gy = situation.goal
        bearing = math.remainder(math.atan2(gy - pose.y, gx - pose.x) - pose.theta, _TAU)  # [-pi, pi]
        f = situation.features
        if p.free_on == "path":
            def free(j: int) -> float:
                return self._path_gap(j, f.ranges)
        else:
            widened = f.ranges[:len(FRONT)]
            for _ in range(p.widen):
                widened = erode(widened)
            free = widened.__getitem__
        cap = p.range_cap
        penalty = [p.goal_bias * abs(direction - bearing) for direction, _ in _DIRECTIONS]
        best, best_j, best_free = -math.inf, None, 0.0
        if p.commit:  # every direction is measured: the committed side's best may not be the best overall
            frees = [free(j) for j in range(len(_DIRECTIONS))]
            best_j = self._committed(frees, penalty, f.d_min)
            best_free = frees[best_j] if best_j is not None else 0.0
        else:
            # The directions in the order of their goal penalty (a stable sort: ties keep ring order). A
            # direction scores at most range_cap - its penalty, so once that is below the best none further
            # can win: in open space one or two directions are measured instead of eight. Ties go to the
            # first in ring order, as in a scan of all eight.
            for j in sorted(range(len(_DIRECTIONS)), key=penalty.__getitem__):
                if cap - penalty[j] < best:
                    break
                r = free(j)
                score = (r if r < cap else cap) - penalty[j]
                if score > best or (score == best and j < best_j):
                    best, best_j, best_free = score, j, r
        direction, c = _DIRECTIONS[best_j] if best_j is not None else (0.0, 1.0)  # None: a NaN bearing
        k = speed_factor(best_free if p.slow_on == "direction" else f.d_min, p.d_slow, p.d_stop)
        m = p.min_speed_factor
        return self.robot.v_max * k * (c if c > m else m), p.k_w * direction

    def _committed(self, frees, penalty, d_min: float) -> int | None:
        """commit: index of the chosen front direction (None: no score, a NaN bearing). The best of each
        side (ties to the first in ring order); the committed side's unless the other's beats it by more
        than commit_margin. With the front clear (d_min >= commit_clear) the side is forgotten and the
        best overall is taken, as without commit."""
        p = self.params
        cap = p.range_cap
        best = {1: (-math.inf, None), -1: (-math.inf, None)}
        for j, r in enumerate(frees):
            score = (r if r < cap else cap) - penalty[j]
            side = _SIDES[j]
            if score > best[side][0]:
                best[side] = (score, j)
        (sl, jl), (sr, jr) = best[1], best[-1]
        if jl is None and jr is None:
            return None
        overall = 1 if sl >= sr else -1  # a tie goes left: the first in ring order
        if d_min >= p.commit_clear:
            self._side = 0
            return jl if overall == 1 else jr
        side = self._side or overall
        if best[-side][0] > best[side][0] + p.commit_margin or best[side][1] is None:
            side = -side
        self._side = side
        return best[side][1]

    def _path_gap(self, j: int, ranges) -> float:
        """free_on path: path_gap of front direction j (m, >= 0), from the precomputed table."""
        h2 = self._half_width ** 2
        g = math.inf
        for i, a0, a1, l0, l1, lo, hi in self._table[j]:
            r = ranges[i]
            if lo < r < hi:
                lat = l0 + r * l1
                gap = a0 + r * a1 - math.sqrt(h2 - lat * lat)
                if gap < g:
                    g = gap
        return 0.0 if g < 0.0 else g
