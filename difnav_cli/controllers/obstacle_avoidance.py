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


#: Axis direction (rad) and its cosine for each front sonar 0..7 (+90 .. -90 deg), in ring order.
_DIRECTIONS = tuple((SONAR_POSES[i][2], math.cos(SONAR_POSES[i][2])) for i in FRONT)
assert FRONT == tuple(range(len(FRONT)))  # propose() zips the ring's first sonars with _DIRECTIONS


def speed_factor(d_min: float, d_slow: float, d_stop: float) -> float:
    """1 at d_min >= d_slow, 0 at d_min <= d_stop, linear in between (a step if d_slow <= d_stop)."""
    if d_min >= d_slow:
        return 1.0
    if d_min <= d_stop:
        return 0.0
    return (d_min - d_stop) / (d_slow - d_stop)


@CONTROLLERS.register("obstacle_avoidance")
class ObstacleAvoidance(Controller):
    """Pick the front sonar direction maximising min(range, cap) - goal_bias |direction - goal bearing|,
    turn toward it (w = k_w direction) and slow down as the frontal distance d_min shrinks.
    Ties go to the first sonar in ring order (left first).
    """

    Params = ObstacleAvoidanceParams

    def propose(self, situation: Situation) -> tuple[float, float]:
        p = self.params
        pose = situation.pose
        gx, gy = situation.goal
        bearing = math.remainder(math.atan2(gy - pose.y, gx - pose.x) - pose.theta, _TAU)  # [-pi, pi]
        ranges = situation.features.ranges
        cap, bias = p.range_cap, p.goal_bias
        best = -math.inf
        best_dir = 0.0
        best_cos = 1.0
        for r, (direction, c) in zip(ranges, _DIRECTIONS):  # zip stops after the front sonars
            score = (r if r < cap else cap) - bias * abs(direction - bearing)
            if score > best:
                best, best_dir, best_cos = score, direction, c
        k = speed_factor(situation.features.d_min, p.d_slow, p.d_stop)
        m = p.min_speed_factor
        v = self.robot.v_max * k * (best_cos if best_cos > m else m)
        return v, p.k_w * best_dir
