"""Corridor-centring controller (DESIGN §6)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation
from difnav_cli.controllers.goal import goal_handover


@dataclass(frozen=True)
class CorridorParams:
    v_c: float = param(0.3, unit="m/s", gt=0.0, doc="cruise speed along the corridor: v = v_c cos(th~)")
    k_th: float = param(1.0, unit="1/s", gt=0.0, doc="heading gain on tanh(th~)")
    k_x: float = param(2.0, unit="1/m^2", gt=0.0, doc="lateral-offset gain")
    goal_radius: float = param(0.0, unit="m", ge=0.0,
                               doc="closer than this to the goal, align with the line to the goal instead of the "
                                   "corridor axis (x~ = 0, th~ = -bearing error); 0 = never (DESIGN §6 literal)")


def corridor_law(x_err: float, th_err: float, v_c: float, k_th: float, k_x: float) -> tuple[float, float]:
    """(v m/s, w rad/s) from the lateral offset ``x_err`` (m, positive = left of the centre line)
    and the heading ``th_err`` relative to the corridor axis (rad, CCW positive).

    Derivation (corridor along the world x axis, robot at lateral offset x~, heading th~):
      x~' = v sin(th~), th~' = w.  V = k_x x~^2/2 + th~^2/2,
      V' = k_x x~ v sin(th~) + th~ w.  With w = -k_th tanh(th~) - k_x v x~ sin(th~)/th~,
      th~ w = -k_th th~ tanh(th~) - k_x v x~ sin(th~), so V' = -k_th th~ tanh(th~) <= 0; LaSalle:
      th~ -> 0 and then th~' = -k_x v x~ = 0 forces x~ -> 0 (v = v_c cos(th~) > 0 near the axis).
    """
    v = v_c * math.cos(th_err)
    s = math.sin(th_err) / th_err if abs(th_err) > 1e-9 else 1.0  # sin(th~)/th~, 1 at 0
    w = -k_th * math.tanh(th_err) - k_x * v * x_err * s
    return v, w


@CONTROLLERS.register("corridor")
class Corridor(Controller):
    """Keep to the centre line between the left and right wall lines.

    Inputs from the features: x~ = (d_r - d_l)/2 with d_l, d_r the perpendicular distances of the
    estimated wall lines (d_r > d_l means the robot is left of the centre: x~ > 0), and
    th~ = -(mean wall angle), since a wall angle is the wall's direction seen from the robot.
    One wall only: align with it (x~ = 0). No wall: keep heading at cruise speed (w = 0); the
    supervisor distrusts this controller then anyway.
    """

    Params = CorridorParams

    def propose(self, situation: Situation) -> tuple[float, float]:
        f = situation.features
        left, right = f.left_wall, f.right_wall
        p = self.params
        handover = goal_handover(situation, p.goal_radius, p.v_c, p.k_th)
        if handover is not None:
            return handover
        if left is not None and right is not None:
            x_err = 0.5 * (right.distance - left.distance)
            th_err = -0.5 * (left.angle + right.angle)
        elif left is not None or right is not None:
            x_err = 0.0
            th_err = -(left if left is not None else right).angle
        else:
            return p.v_c, 0.0
        return corridor_law(x_err, th_err, p.v_c, p.k_th, p.k_x)
