"""Wall-following controller (DESIGN §6): hold d_ref from the nearer side's wall."""

from __future__ import annotations

import math
from dataclasses import dataclass

from difnav_cli.config.fields import param
from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation
from difnav_cli.controllers.goal import goal_handover

@dataclass(frozen=True)
class WallFollowingParams:
    d_ref: float = param(1.5, unit="m", gt=0.0, doc="distance to hold from the wall (1.5 m hands over to point-to-point in open space)")
    v_w: float = param(0.25, unit="m/s", gt=0.0, doc="speed along the wall")
    k_th: float = param(1.0, unit="1/s", gt=0.0, doc="heading gain on tanh(th~)")
    k_d: float = param(2.0, unit="1/m^2", gt=0.0, doc="distance-error gain")
    between_walls: str = param("centre", choices=("centre", "d_ref"),
                               doc="with a wall line on both sides: hold min(d_ref, half their spacing) from the "
                                   "nearer (centre), or d_ref (DESIGN §6 literal: in a corridor narrower than 2 d_ref "
                                   "it pushes off each wall in turn as the nearer side flips)")
    goal_radius: float = param(0.0, unit="m", ge=0.0,
                               doc="closer than this to the goal, align with the line to the goal instead of the wall "
                                   "(d~ = 0, th~ = -bearing error); 0 = never (DESIGN §6 literal)")


def wall_following_law(d_err: float, th_err: float, side: int, v_w: float, k_th: float, k_d: float) -> tuple[float, float]:
    """(v m/s, w rad/s) from the distance error ``d_err`` = d - d_ref (m), the heading ``th_err``
    relative to the wall direction (rad, CCW positive) and ``side`` (+1 wall on the left, -1 right).

    Derivation: right-hand wall, d' = v sin(th~); left-hand wall, d' = -v sin(th~), i.e. d' = -side v sin(th~).
    V = k_d d~^2/2 + th~^2/2, V' = -side k_d d~ v sin(th~) + th~ w. With
    w = -k_th tanh(th~) + side k_d v d~ sin(th~)/th~ the cross terms cancel: V' = -k_th th~ tanh(th~) <= 0.
    """
    v = v_w * math.cos(th_err)
    s = math.sin(th_err) / th_err if abs(th_err) > 1e-9 else 1.0  # sin(th~)/th~, 1 at 0
    w = -k_th * math.tanh(th_err) + side * k_d * v * d_err * s
    return v, w


@CONTROLLERS.register("wall_following")
class WallFollowing(Controller):
    """Follow the nearer estimated wall line at d_ref; with no wall seen keep heading at v_w.

    One measured departure from DESIGN §6's literal law, a parameter (``between_walls: d_ref``
    restores it): with walls on both sides closer than 2 d_ref (the office's 2 m corridors) the
    literal follower cannot reach d_ref from either; as sonar noise flips the nearer side, the
    distance term k_d v d~ flips sign (about +-0.3 rad/s), and the robot weaves. Holding
    min(d_ref, half the spacing) makes that term k_d v (d_l - d_r)/2 whichever side is nearer,
    continuous across the flip: it centres, as the corridor controller does.

    A second, ``goal_radius`` (0 restores the first-written law): the supervisor trusts wall following wherever the
    nearer side is within about 1.5 m, so a goal 1 m from two walls (open_room) was circled at d_ref
    until the time limit. Within goal_radius of the goal the follower aligns with the line to the
    goal instead of the wall and drives to it.
    """

    Params = WallFollowingParams

    def propose(self, situation: Situation) -> tuple[float, float]:
        f = situation.features
        left, right = f.left_wall, f.right_wall
        p = self.params
        handover = goal_handover(situation, p.goal_radius, p.v_w, p.k_th)
        if handover is not None:
            return handover
        if left is not None and (right is None or left.distance <= right.distance):
            wall, side = left, 1
        elif right is not None:
            wall, side = right, -1
        else:
            return p.v_w, 0.0
        # the wall angle is the wall's direction seen from the robot: the heading relative to it is -angle
        th_err = -wall.angle
        d_ref = p.d_ref
        if right is not None and left is not None and p.between_walls == "centre":
            half = 0.5 * (left.distance + right.distance)
            if half < d_ref:
                d_ref = half
        return wall_following_law(wall.distance - d_ref, th_err, side, p.v_w, p.k_th, p.k_d)
