"""Decentralised information filter (SPEC §5): local filters per controller, one global filter per channel."""

from __future__ import annotations

from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.fusion.base import FUSIONS, FusionStrategy


@dataclass(frozen=True)
class DIFParams:
    q_v: float = param(0.02, unit="v_max^2", gt=0.0,
                       doc="process-noise variance of the v channel's random walk, in units of v_max^2 (like the singletons)")
    q_w: float = param(0.02, unit="w_max^2", gt=0.0,
                       doc="process-noise variance of the w channel's random walk, in units of w_max^2")
    prior_information: float = param(1e-6, unit="1/(v_max^2)", gt=0.0, doc="initial information Y(0) of both channels")


@FUSIONS.register("dif")
class DIF(FusionStrategy):
    Params = DIFParams
