"""Obstacle-avoidance controller (SPEC §6): steer to the freest frontal direction, biased to the goal."""

from __future__ import annotations

from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation


@dataclass(frozen=True)
class ObstacleAvoidanceParams:
    k_w: float = param(1.0, unit="1/s", gt=0.0, doc="turn gain toward the chosen direction: w = k_w * direction")
    d_slow: float = param(0.6, unit="m", gt=0.0, doc="start slowing down below this frontal distance")
    d_stop: float = param(0.25, unit="m", ge=0.0, doc="frontal distance at which v reaches 0")
    range_cap: float = param(2.0, unit="m", gt=0.0, doc="ranges are capped at this when scoring directions")
    goal_bias: float = param(0.5, unit="1/rad", ge=0.0, doc="score = min(range, cap) - goal_bias |direction - goal bearing|")
    min_speed_factor: float = param(0.2, unit="1", ge=0.0, le=1.0, doc="v is scaled by max(this, cos(direction))")


@CONTROLLERS.register("obstacle_avoidance")
class ObstacleAvoidance(Controller):
    Params = ObstacleAvoidanceParams

    def propose(self, situation: Situation) -> tuple[float, float]:
        raise NotImplementedError  # control-core issue
