"""Priority arbitration: winner takes all (subsumption-like), DESIGN §8.

Reference: R. A. Brooks, "A robust layered control system for a mobile robot", IEEE J. Robotics and
Automation 2(1) (1986) 14-23 — the arbitration class of Pirjanian's 2000 survey ("Multiple objective
behavior-based control", Robotics and Autonomous Systems 31, 53-60).

Instead of a fixed layer order the priority is the supervisor's trust: the controller with the least R_i
wins and its proposal is the command, unchanged. Ties (R_i within ``tie_tolerance`` of the least, relatively)
go to the controller listed first in the rule base. The output is always one of the proposals (a vertex
of their convex hull); it switches abruptly when the winner changes, which the smoothness index shows.
Stateless.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from difnav_cli.config.fields import param
from difnav_cli.fusion.base import FUSIONS, FusionResult, FusionStrategy
from difnav_cli.fusion.blend import checked_inputs


@dataclass(frozen=True)
class PriorityParams:
    tie_tolerance: float = param(1e-9, unit="1", ge=0.0,
                                 doc="covariances within this relative distance of the least count as a tie; "
                                     "ties go to the controller listed first")


def winner(R: np.ndarray, tie_tolerance: float) -> int:
    """Index of the least R_i; among ties (relative ``tie_tolerance``) the first in order."""
    r_min = float(R.min())
    return int(np.flatnonzero(R <= r_min * (1.0 + tie_tolerance))[0])


@FUSIONS.register("priority")
class Priority(FusionStrategy):
    """The least-R controller's proposal is the command."""

    Params = PriorityParams

    def fuse(self, proposals: np.ndarray, R: np.ndarray) -> FusionResult:
        P, r = checked_inputs(proposals, R)
        i = winner(r, self.params.tie_tolerance)
        share = np.zeros(len(r))
        share[i] = 1.0
        shares = tuple(share.tolist())
        return FusionResult(v=float(P[i, 0]), w=float(P[i, 1]), share_v=shares, share_w=shares,
                            extra={"winner": i})
