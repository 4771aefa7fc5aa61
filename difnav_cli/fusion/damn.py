"""DAMN: distributed architecture for mobile navigation, voting over turn commands (Rosenblatt 1997), DESIGN §8.

Reference: J. K. Rosenblatt, "DAMN: a distributed architecture for mobile navigation", J. Experimental and
Theoretical Artificial Intelligence 9 (1997) 339-360.

Turn arbiter. Every controller votes over one discrete, evenly spaced set of ``cells`` turn commands
x_j in [-x_max, x_max]; its vote profile is a Gaussian peaked at its own proposal x_i,

    vote_ij = exp(-(x_j - x_i)^2 / (2 (vote_width x_max)^2)),

weighted by W_i = 1/R_i (the supervisor plays DAMN's mode manager; the singletons make the trusted
controller dominate by up to 1e4). The weighted votes are summed over controllers, smoothed across
neighbouring commands with a Gaussian kernel of standard deviation ``smoothing`` cells, and the arg-max cell
wins (ties: the lower cell). [ours] The smoothing is done exactly rather than with a truncated discrete
kernel: a Gaussian vote of width s smoothed by a Gaussian kernel of width k is a Gaussian of width
sqrt(s^2 + k^2) (times a constant common to all votes), so there are no edge effects at +-x_max.
Our controllers only propose, so votes are in (0, 1]; DAMN's negative votes (vetoes) are not used.

What the commands are [ours, ``vote_space``]:
- ``turn_rate`` (default): x = w (rad/s), x_max = w_max; the command's w is the winning cell. Chosen
  because obstacle avoidance slows to v = 0 at d_stop and asks to turn in place, where a curvature is
  undefined: with curvature votes the command w = kappa v would be 0 and the robot would stall.
- ``curvature``: x = kappa = w / max(v, v_floor) (1/m), x_max = curvature_max, as Rosenblatt's arcs;
  the command is w = kappa* max(v*, v_floor), clipped to +-w_max (v_floor keeps it turning at v* = 0).
  Forward motion is assumed: a proposal with v < v_floor counts as v_floor.

Speed arbiter: v* = the least v_i among the trusted controllers (R_i <= trust_max); when none is trusted,
the least-R ones (within a relative 1e-9) count as trusted.

Guarantees (used by the tests): with every proposal inside the range, the winning cell lies within one
cell of [min_i x_i, max_i x_i] (a sum of equal-width Gaussians peaked in that interval rises left of it
and falls right of it); with a single x_i the nearest cell wins; v* is one of the proposals' speeds.
Shares: w channel, each controller's weighted smoothed vote at the winning cell over their sum;
v channel, 1 for the controller whose speed was taken. Stateless.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from difnav_cli.config.fields import param
from difnav_cli.fusion.base import FUSIONS, FusionResult, FusionStrategy
from difnav_cli.fusion.blend import checked_inputs


def trusted_set(R: np.ndarray, trust_max: float) -> np.ndarray:
    """Boolean mask of the trusted controllers: R_i <= trust_max, else the least-R ones (relative 1e-9)."""
    mask = R <= trust_max
    return mask if mask.any() else R <= R.min() * (1.0 + 1e-9)


def order_free_sum(a: np.ndarray) -> np.ndarray:
    """Sum over axis 0 after sorting it, so the float result does not depend on the rows' order."""
    return np.sort(a, axis=0).sum(axis=0)


@dataclass(frozen=True)
class DAMNParams:
    vote_space: str = param("turn_rate", choices=("turn_rate", "curvature"),
                            doc="what the controllers vote over: turn_rate w (rad/s, in +-w_max) or "
                                "curvature w/v (1/m, in +-curvature_max)")
    cells: int = param(41, unit="1", ge=3, doc="number of evenly spaced turn commands voted over (odd keeps 0 in the set)")
    vote_width: float = param(0.1, unit="1", gt=0.0,
                              doc="standard deviation of each vote profile, as a fraction of the range's half-width")
    smoothing: float = param(1.0, unit="cells", ge=0.0, doc="standard deviation of the smoothing kernel; 0 = none")
    trust_max: float = param(1.0, unit="1", gt=0.0,
                             doc="a controller is trusted when its unscaled R is at most this (1 = the M singleton)")
    curvature_max: float = param(10.0, unit="1/m", gt=0.0, doc="for vote_space curvature: the largest |kappa| voted on")
    v_floor: float = param(0.05, unit="m/s", gt=0.0,
                           doc="for vote_space curvature: speed used for kappa = w/v and w = kappa v below it")


@FUSIONS.register("damn")
class DAMN(FusionStrategy):
    """Weighted, smoothed votes over turn commands, arg-max; speed = least trusted speed."""

    Params = DAMNParams

    def __init__(self, params: DAMNParams, robot):
        super().__init__(params, robot)
        self.x_max = robot.w_max if params.vote_space == "turn_rate" else params.curvature_max
        self.grid = np.linspace(-self.x_max, self.x_max, params.cells)
        self.cell = 2.0 * self.x_max / (params.cells - 1)

    def fuse(self, proposals: np.ndarray, R: np.ndarray) -> FusionResult:
        P, r = checked_inputs(proposals, R)
        p = self.params
        v_i, w_i = P[:, 0], P[:, 1]
        if p.vote_space == "turn_rate":
            x_i = w_i
        else:
            x_i = w_i / np.maximum(v_i, p.v_floor)
        x_i = np.clip(x_i, -self.x_max, self.x_max)

        # Smoothed votes: vote_ij = W_i exp(-(x_j - x_i)^2 / (2 sigma^2)), W_i = 1/R_i,
        # sigma^2 = (vote_width x_max)^2 + (smoothing * cell)^2
        sigma = float(np.hypot(p.vote_width * self.x_max, p.smoothing * self.cell))
        votes = np.exp(-0.5 * ((self.grid[None, :] - x_i[:, None]) / sigma) ** 2) / r[:, None]
        total = order_free_sum(votes)
        j = int(np.argmax(total))
        x_star = float(self.grid[j])

        trusted = trusted_set(r, p.trust_max)
        candidates = np.flatnonzero(trusted)
        # Least trusted speed; among equal speeds the first listed controller takes the share.
        k = int(candidates[np.argmin(v_i[candidates])])
        v = float(v_i[k])

        if p.vote_space == "turn_rate":
            w = x_star
        else:
            w = float(np.clip(x_star * max(v, p.v_floor), -self.robot.w_max, self.robot.w_max))

        share_w = votes[:, j] / total[j]
        share_v = np.zeros(len(r))
        share_v[k] = 1.0
        return FusionResult(v=v, w=w, share_v=tuple(share_v.tolist()), share_w=tuple(share_w.tolist()),
                            extra={"winner_cell": j, "command_voted": x_star,
                                   "trusted": trusted.tolist()})
