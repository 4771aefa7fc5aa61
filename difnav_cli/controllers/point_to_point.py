"""Point-to-point controller (SPEC §6): a Lyapunov-stable unicycle law toward the goal."""

from __future__ import annotations

from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation


@dataclass(frozen=True)
class PointToPointParams:
    k_rho: float = param(3.0, unit="1/m", gt=0.0, doc="distance gain: v = v_max tanh(k_rho rho) cos(alpha)")
    k_w: float = param(1.0, unit="1/s", gt=0.0, doc="bearing gain: alpha' = -k_w alpha")


@CONTROLLERS.register("point_to_point")
class PointToPoint(Controller):
    Params = PointToPointParams

    def propose(self, situation: Situation) -> tuple[float, float]:
        raise NotImplementedError  # control-core issue
