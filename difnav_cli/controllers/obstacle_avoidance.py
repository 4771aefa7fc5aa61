"""Obstacle-avoidance controller (SPEC §6): steer to the freest frontal direction, biased to the goal."""

from __future__ import annotations

import math
from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation
from difnav_cli.sensing.sonar import FRONT, SONAR_POSES

_TAU = 2.0 * math.pi


@dataclass(frozen=True)
class ObstacleAvoidanceParams:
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
                         doc="distance that sets the speed: the chosen direction's (widened) range, or d_min "
                             "(the least frontal reading; stalls beside an obstacle that is not in the way)")


#: Axis direction (rad) and its cosine for each front sonar 0..7 (+90 .. -90 deg), in ring order.
_DIRECTIONS = tuple((SONAR_POSES[i][2], math.cos(SONAR_POSES[i][2])) for i in FRONT)
assert FRONT == tuple(range(len(FRONT)))  # propose() zips the ring's first sonars with _DIRECTIONS


def speed_factor(d: float, d_slow: float, d_stop: float) -> float:
    """1 at d >= d_slow, 0 at d <= d_stop, linear in between (a step if d_slow <= d_stop)."""
    if d >= d_slow:
        return 1.0
    if d <= d_stop:
        return 0.0
    return (d - d_stop) / (d_slow - d_stop)


def erode(r: list[float]) -> list[float]:
    """Least of each element and its neighbours (window 3; 2 at the ends)."""
    pair = [a if a < b else b for a, b in zip(r, r[1:])]  # min(r[i], r[i+1])
    return [pair[0]] + [a if a < b else b for a, b in zip(pair, pair[1:])] + [pair[-1]]


@CONTROLLERS.register("obstacle_avoidance")
class ObstacleAvoidance(Controller):
    """Pick the front sonar direction maximising min(range, cap) - goal_bias |direction - goal bearing|,
    turn toward it (w = k_w direction) and slow down as the distance ahead shrinks.

    Two measured departures from SPEC §6's literal default, both parameters (``widen: 0`` and
    ``slow_on: d_min`` restore it): in the office world with the noisy cone sonar the literal law
    reached the goal in 0 of 4 seeds: the robot steered at the box corner through a single free
    beam beside it, then stalled with d_min < d_stop because of an obstacle at +-50 deg that was
    not in its way, flipping between +-10 deg. Widening each direction by one neighbour on each
    side and slowing on the chosen direction's range gave 20 of 20.
    Ties go to the first sonar in ring order (left first).
    """

    Params = ObstacleAvoidanceParams

    def propose(self, situation: Situation) -> tuple[float, float]:
        p = self.params
        pose = situation.pose
        gx, gy = situation.goal
        bearing = math.remainder(math.atan2(gy - pose.y, gx - pose.x) - pose.theta, _TAU)  # [-pi, pi]
        f = situation.features
        widen = p.widen
        if widen == 1:  # the default: erode() unrolled (hot path)
            r0, r1, r2, r3, r4, r5, r6, r7 = f.ranges[:8]
            a = r0 if r0 < r1 else r1
            b = r1 if r1 < r2 else r2
            c = r2 if r2 < r3 else r3
            d = r3 if r3 < r4 else r4
            e = r4 if r4 < r5 else r5
            g = r5 if r5 < r6 else r6
            h = r6 if r6 < r7 else r7
            ranges = (a, a if a < b else b, b if b < c else c, c if c < d else d,
                      d if d < e else e, e if e < g else g, g if g < h else h, h)
        else:
            ranges = f.ranges[:8]
            for _ in range(widen):
                ranges = erode(ranges)
        cap, bias = p.range_cap, p.goal_bias
        best = -math.inf
        best_dir = 0.0
        best_cos = 1.0
        best_r = 0.0
        for r, (direction, c) in zip(ranges, _DIRECTIONS):
            score = (r if r < cap else cap) - bias * abs(direction - bearing)
            if score > best:
                best, best_dir, best_cos, best_r = score, direction, c, r
        k = speed_factor(best_r if p.slow_on == "direction" else f.d_min, p.d_slow, p.d_stop)
        m = p.min_speed_factor
        v = self.robot.v_max * k * (best_cos if best_cos > m else m)
        return v, p.k_w * best_dir
