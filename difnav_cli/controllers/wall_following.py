"""Wall-following controller (SPEC §6): hold d_ref from the nearer side's wall."""

from __future__ import annotations

from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation


@dataclass(frozen=True)
class WallFollowingParams:
    d_ref: float = param(1.5, unit="m", gt=0.0, doc="distance to hold from the wall (1.5 m hands over to point-to-point in open space)")
    v_w: float = param(0.25, unit="m/s", gt=0.0, doc="speed along the wall")
    k_th: float = param(1.0, unit="1/s", gt=0.0, doc="heading gain on tanh(th~)")
    k_d: float = param(2.0, unit="1/m^2", gt=0.0, doc="distance-error gain")


@CONTROLLERS.register("wall_following")
class WallFollowing(Controller):
    Params = WallFollowingParams

    def propose(self, situation: Situation) -> tuple[float, float]:
        raise NotImplementedError  # control-core issue
