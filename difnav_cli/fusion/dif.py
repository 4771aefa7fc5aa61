"""Decentralised information filter (DESIGN §5): local filters per controller, one global filter per channel.

Each channel (v and w) is a scalar random walk x(k) = x(k-1) + noise (variance q, F = 1) observed by
every controller: z_i = u_i (H = 1) with variance R_i from the fuzzy supervisor. In information form
(Y = 1/P, y = Y x):

    prediction   Y- = 1 / (1/Y + q),      y- = Y- x_prev
    local i      y_i = y- + z_i / R_i,    Y_i = Y- + 1 / R_i
    global       y = y- + sum_i (y_i - y-),   Y = Y- + sum_i (Y_i - Y-)
    output       u* = y / Y

so u* = (Y- x_prev + sum z_i/R_i) / (Y- + sum 1/R_i): a convex combination of the previous output
(weight Y-) and the proposals (weights 1/R_i). Units: R and q of the v channel are the supervisor's
dimensionless values times v_max^2 (m^2/s^2), of the w channel times w_max^2 (rad^2/s^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from difnav_cli.config.fields import param
from difnav_cli.fusion.base import FUSIONS, FusionResult, FusionStrategy


@dataclass(frozen=True)
class DIFParams:
    q_v: float = param(0.02, unit="v_max^2", gt=0.0,
                       doc="process-noise variance of the v channel's random walk, in units of v_max^2 (like the singletons)")
    q_w: float = param(0.02, unit="w_max^2", gt=0.0,
                       doc="process-noise variance of the w channel's random walk, in units of w_max^2")
    prior_information: float = param(1e-6, unit="1/(v_max^2)", gt=0.0, doc="initial information Y(0) of both channels")


def steady_pole(q: float, S: float) -> float:
    """Pole a/(a+S) of the fused output's first-order lag for constant inputs (DESIGN §5).

    S = sum(1/R_i), q the process variance (same units). The steady prior information a = Y- solves
    a = 1/(1/(a+S) + q), i.e. q a^2 + q S a - S = 0, so a = (S/2)(sqrt(1 + 4/(qS)) - 1).
    """
    a = 0.5 * S * (math.sqrt(1.0 + 4.0 / (q * S)) - 1.0)
    return a / (a + S)


class LocalFilter:
    """The local information filters of one controller, one per channel (v and w).

    It needs nothing from the global filter but the common prediction (y-, Y-) of each channel, so
    it could run on the controller's own processor: it takes the prediction and its observation
    (its proposal, with the supervisor's covariance scaled per channel) and returns its posterior.
    It keeps no state between cycles (the process model lives in the prediction it receives).
    """

    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = name

    def update(self, yp_v: float, Yp_v: float, yp_w: float, Yp_w: float,
               z_v: float, z_w: float, R_v: float, R_w: float) -> tuple[float, float, float, float]:
        """Posterior (y_v, Y_v, y_w, Y_w) from the prediction and the observation (H = 1)."""
        # y_i = y- + z_i / R_i,  Y_i = Y- + 1 / R_i
        return yp_v + z_v / R_v, Yp_v + 1.0 / R_v, yp_w + z_w / R_w, Yp_w + 1.0 / R_w


class ChannelFilter:
    """The global information filter of one channel: its state and the random-walk prediction.

    q: process variance and Y0: prior information, both in the channel's units (R scaled by
    v_max^2 or w_max^2). State: Y (information) and x (last fused output).
    """

    __slots__ = ("q", "Y0", "Y", "x")

    def __init__(self, q: float, Y0: float):
        self.q, self.Y0 = q, Y0
        self.reset()

    def reset(self) -> None:
        self.Y = self.Y0
        self.x = 0.0

    def predict(self) -> tuple[float, float]:
        """(y-, Y-): Y- = 1/(1/Y + q), y- = Y- x_prev."""
        Yp = 1.0 / (1.0 / self.Y + self.q)
        return Yp * self.x, Yp


@FUSIONS.register("dif")
class DIF(FusionStrategy):
    """Two decentralised information filters, one for v and one for w (DESIGN §5).

    One LocalFilter per controller (both channels) and one global ChannelFilter per channel.
    Each cycle: the global filters predict; every local filter turns the prediction and its own
    proposal into a posterior; the global filters add up the local contributions
    y = y- + sum(y_i - y-), Y = Y- + sum(Y_i - Y-) and output u* = y/Y.
    """

    Params = DIFParams

    def __init__(self, params, robot):
        super().__init__(params, robot)
        sv, sw = robot.v_max * robot.v_max, robot.w_max * robot.w_max
        self.scale_v, self.scale_w = sv, sw
        # q and Y0 are given in the singletons' units; the channel's own units multiply by v_max^2 (w_max^2)
        self.v_filter = ChannelFilter(params.q_v * sv, params.prior_information / sv)
        self.w_filter = ChannelFilter(params.q_w * sw, params.prior_information / sw)
        self.nodes: tuple[LocalFilter, ...] = ()

    def _build_nodes(self, n: int) -> None:
        names = tuple(self.names) if len(self.names) == n else tuple(f"c{i}" for i in range(n))
        self.nodes = tuple(LocalFilter(name) for name in names)

    def reset(self) -> None:
        """Back to the prior: Y = Y(0), previous output 0, on both channels."""
        self.v_filter.reset()
        self.w_filter.reset()

    def fuse(self, proposals, R) -> FusionResult:
        """Fuse ``proposals`` ((v, w) per controller, m/s and rad/s) with unscaled covariances ``R``."""
        n = len(R)
        if len(proposals) != n:
            raise ValueError(f"expected one proposal per covariance ({n}), but got {len(proposals)}")
        if len(self.nodes) != n:
            self._build_nodes(n)
        sv, sw = self.scale_v, self.scale_w
        gv, gw = self.v_filter, self.w_filter
        yp_v, Yp_v = gv.predict()
        yp_w, Yp_w = gw.predict()
        y_v, Y_v, y_w, Y_w = yp_v, Yp_v, yp_w, Yp_w
        dv = []
        dw = []
        for node, (z_v, z_w), r in zip(self.nodes, proposals, R):
            if not 0.0 < r < math.inf:  # also false for NaN
                raise ValueError(f"expected covariances > 0 and finite, but got {tuple(R)!r}")
            # Each local filter sees only the common prediction and its own observation, so it could
            # run on its controller's processor; the global filter assimilates y_i - y-, Y_i - Y-.
            yi_v, Yi_v, yi_w, Yi_w = node.update(yp_v, Yp_v, yp_w, Yp_w, z_v, z_w, r * sv, r * sw)
            y_v += yi_v - yp_v
            y_w += yi_w - yp_w
            Y_v += Yi_v - Yp_v
            Y_w += Yi_w - Yp_w
            dv.append(Yi_v - Yp_v)
            dw.append(Yi_w - Yp_w)
        v = y_v / Y_v
        w = y_w / Y_w
        if not (math.isfinite(v) and math.isfinite(w)):  # keep the old state
            raise ValueError(f"DIF produced a non-finite output from proposals {tuple(proposals)!r}")
        gv.x, gv.Y = v, Y_v
        gw.x, gw.Y = w, Y_w
        P_v, P_w = 1.0 / Y_v, 1.0 / Y_w  # posterior variances: each share is information x P
        return FusionResult(
            v=v, w=w, share_v=tuple(a * P_v for a in dv), share_w=tuple(b * P_w for b in dw),
            prior_share_v=Yp_v * P_v, prior_share_w=Yp_w * P_w,
            extra={"v": {"Y_prior": Yp_v, "Y": Y_v}, "w": {"Y_prior": Yp_w, "Y": Y_w}},
        )
