"""Corridor-centring controller (SPEC §6)."""

from __future__ import annotations

from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation


@dataclass(frozen=True)
class CorridorParams:
    v_c: float = param(0.3, unit="m/s", gt=0.0, doc="cruise speed along the corridor: v = v_c cos(th~)")
    k_th: float = param(1.0, unit="1/s", gt=0.0, doc="heading gain on tanh(th~)")
    k_x: float = param(2.0, unit="1/m^2", gt=0.0, doc="lateral-offset gain")


@CONTROLLERS.register("corridor")
class Corridor(Controller):
    Params = CorridorParams

    def propose(self, situation: Situation) -> tuple[float, float]:
        raise NotImplementedError  # control-core issue
