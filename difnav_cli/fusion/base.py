"""The fusion-strategy seam: one small class per strategy, registered under its YAML name.

A strategy takes every controller's proposal and (unscaled) covariance for one cycle and returns the
fused (v, w) with a full record: each controller's share of each channel, and strategy-specific
internals (the DIF's prior and posterior information). Strategies may keep state between cycles
(the DIF remembers its last estimate); ``reset`` clears it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from difnav_cli.params import RobotParams
from difnav_cli.registry import Registry


@dataclass(frozen=True)
class FusionResult:
    """One fusion step.

    v, w: fused command (m/s, rad/s). share_v, share_w: each controller's weight in the fused output,
    in controller order (for the DIF: (1/R_i) / Y; the prior's share is ``prior_share_*``).
    extra: strategy internals, e.g. {"v": {"Y_prior": .., "Y": ..}, "w": {...}} for the DIF.
    """

    v: float
    w: float
    share_v: tuple[float, ...]
    share_w: tuple[float, ...]
    prior_share_v: float = 0.0
    prior_share_w: float = 0.0
    extra: dict = field(default_factory=dict)


class FusionStrategy:
    """Base of the fusion strategies. Subclasses set ``Params`` and implement ``fuse``."""

    Params: ClassVar[type]

    #: Controller names in proposal order; the control cycle sets it. Strategies with per-name
    #: settings (weighted_sum's gains) read it; the others ignore it.
    names: tuple[str, ...] = ()

    def __init__(self, params, robot: RobotParams):
        self.params = params
        self.robot = robot

    def reset(self) -> None:
        """Forget any state kept between cycles (start of a run)."""

    def fuse(self, proposals: np.ndarray, R: np.ndarray) -> FusionResult:
        """Fuse ``proposals`` (n x 2: v m/s, w rad/s) given unscaled covariances ``R`` (n,).

        The DIF scales R by v_max^2 for the v channel and by w_max^2 for the w channel (DESIGN §4).
        """
        raise NotImplementedError


FUSIONS: Registry[type[FusionStrategy]] = Registry("fusion strategy")
