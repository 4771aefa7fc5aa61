"""Multiple-objective behaviour coordination (Pirjanian 2000), DESIGN §8.

Reference: P. Pirjanian, "Multiple objective behavior-based control", Robotics and Autonomous Systems 31
(2000) 53-60 (and his thesis, Aalborg 1998).

Each controller is an objective function over one shared, evenly spaced grid of actions (v_a, w_a):
v in [v_min, v_max] (``v_cells`` values; v_min = -``reverse_fraction`` v_max), w in [-w_max, w_max]
(``w_cells`` values). [ours] A controller scores an action by how close it is to its own proposal,

    o_i(a) = exp(-d_i(a)^2 / 2),   d_i(a)^2 = ((v_a - v_i) / (width v_max))^2 + ((w_a - w_i) / (width w_max))^2,

so o_i is in (0, 1], 1 at the proposal. The satisficing set holds the actions every trusted controller
(R_i <= trust_max; when none is, the least-R ones) scores at least ``satisfice``; among them the action
maximising the weighted sum sum_i W_i o_i(a), W_i = 1/R_i, wins (ties: first in grid order, v-major).
If the satisficing set is empty the arg-max runs over the whole grid.

Properties (used by the tests): with one controller the winning action is the grid action nearest its
proposal in the normalised distance d (per axis, since the grid is rectangular and d separable).
The output is on the grid, so it is not in general in the proposals' convex hull.
Shares (both channels): W_i o_i(a*) / sum_j W_j o_j(a*). Stateless.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from difnav_cli.config.fields import param
from difnav_cli.fusion.base import FUSIONS, FusionResult, FusionStrategy
from difnav_cli.fusion.blend import checked_inputs
from difnav_cli.fusion.damn import order_free_sum, trusted_set


@dataclass(frozen=True)
class MOBCParams:
    v_cells: int = param(21, unit="1", ge=2, doc="number of speeds in the action grid")
    w_cells: int = param(41, unit="1", ge=2, doc="number of turn rates in the action grid (odd keeps w = 0)")
    reverse_fraction: float = param(0.0, unit="1", ge=0.0, le=1.0,
                                    doc="the grid's least speed is -reverse_fraction * v_max (0 = forward only)")
    width: float = param(0.25, unit="1", gt=0.0,
                         doc="score width: a controller's score falls to exp(-1/2) at width * (v_max, w_max) "
                             "from its proposal")
    satisfice: float = param(0.1, unit="1", gt=0.0, lt=1.0,
                             doc="an action is satisficing when every trusted controller scores it at least this")
    trust_max: float = param(1.0, unit="1", gt=0.0,
                             doc="a controller is trusted when its unscaled R is at most this (1 = the M singleton)")


@FUSIONS.register("mobc")
class MOBC(FusionStrategy):
    """Weighted-sum arg-max over the satisficing set of a (v, w) action grid."""

    Params = MOBCParams

    def __init__(self, params: MOBCParams, robot):
        super().__init__(params, robot)
        v_axis = np.linspace(-params.reverse_fraction * robot.v_max, robot.v_max, params.v_cells)
        w_axis = np.linspace(-robot.w_max, robot.w_max, params.w_cells)
        V, W = np.meshgrid(v_axis, w_axis, indexing="ij")
        self.v_axis, self.w_axis = v_axis, w_axis
        self.actions = np.column_stack([V.ravel(), W.ravel()])   # (v_cells * w_cells, 2), v-major
        self.scale = np.array([params.width * robot.v_max, params.width * robot.w_max])

    def fuse(self, proposals: np.ndarray, R: np.ndarray) -> FusionResult:
        P, r = checked_inputs(proposals, R)
        p = self.params
        # o_i(a) = exp(-|(a - u_i) / scale|^2 / 2) = o_i^v(v_a) o_i^w(w_a): the grid is rectangular and
        # the score separable, so two small exp tables and an outer product; shape (n, actions), v-major.
        o_v = np.exp(-0.5 * ((self.v_axis[None, :] - P[:, :1]) / self.scale[0]) ** 2)
        o_w = np.exp(-0.5 * ((self.w_axis[None, :] - P[:, 1:]) / self.scale[1]) ** 2)
        scores = (o_v[:, :, None] * o_w[:, None, :]).reshape(len(r), -1)
        weighted = scores / r[:, None]
        total = order_free_sum(weighted)

        trusted = trusted_set(r, p.trust_max)
        satisficing = (scores[trusted] >= p.satisfice).all(axis=0)
        fallback = not satisficing.any()
        objective = total if fallback else np.where(satisficing, total, -np.inf)
        a = int(np.argmax(objective))
        v, w = self.actions[a].tolist()

        # total[a] underflows only when every proposal is far outside the grid; then fall back to 1/R.
        share = weighted[:, a] / total[a] if total[a] > 0.0 else (1.0 / r) / (1.0 / r).sum()
        shares = tuple(share.tolist())
        return FusionResult(v=v, w=w, share_v=shares, share_w=shares,
                            extra={"action": a, "satisficing": int(satisficing.sum()), "fallback": fallback,
                                   "trusted": trusted.tolist()})
