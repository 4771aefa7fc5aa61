"""Point-to-point controller (DESIGN §6): a Lyapunov-stable unicycle law toward the goal."""

from __future__ import annotations

import math
from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation

_TAU = 2.0 * math.pi


@dataclass(frozen=True)
class PointToPointParams:
    k_rho: float = param(3.0, unit="1/m", gt=0.0, doc="distance gain: v = v_max tanh(k_rho rho) cos(alpha)")
    k_w: float = param(1.0, unit="1/s", gt=0.0, doc="bearing gain: alpha' = -k_w alpha")


def point_to_point_law(rho: float, alpha: float, v_max: float, k_rho: float, k_w: float) -> tuple[float, float]:
    """(v m/s, w rad/s) from goal distance ``rho`` (m) and bearing error ``alpha`` (rad, in (-pi, pi]).

    Kinematics toward a fixed goal: rho' = -v cos(alpha), alpha' = v sin(alpha)/rho - w.
    With v = v_max tanh(k_rho rho) cos(alpha) and w = k_w alpha + v_max (tanh(k_rho rho)/rho) sin(alpha) cos(alpha)
    the second term cancels v sin(alpha)/rho, so alpha' = -k_w alpha and
    rho' = -v_max tanh(k_rho rho) cos^2(alpha): V = rho^2/2 + alpha^2/2 has V' <= 0.
    """
    # tanh(k rho)/rho -> k_rho as rho -> 0 (the law stays bounded at the goal)
    t = math.tanh(k_rho * rho)
    g = t / rho if rho > 1e-9 else k_rho
    ca = math.cos(alpha)
    v = v_max * t * ca
    w = k_w * alpha + v_max * g * math.sin(alpha) * ca
    return v, w


@CONTROLLERS.register("point_to_point")
class PointToPoint(Controller):
    """Drive to the goal; needs only pose and goal, so it always has its input."""

    Params = PointToPointParams

    def propose(self, situation: Situation) -> tuple[float, float]:
        pose = situation.pose
        gx, gy = situation.goal
        dx = gx - pose.x
        dy = gy - pose.y
        rho = math.hypot(dx, dy)
        alpha = math.remainder(math.atan2(dy, dx) - pose.theta, _TAU)  # wrapped to [-pi, pi]
        return point_to_point_law(rho, alpha, self.robot.v_max, self.params.k_rho, self.params.k_w)
