"""The goal handover shared by the wall-guided controllers (corridor and wall following)."""

from __future__ import annotations

import math

from difnav_cli.controllers.base import Situation


def goal_heading_error(situation: Situation, radius: float) -> float | None:
    """Heading relative to the line to the goal (rad, = -bearing error), or None beyond ``radius`` (m)."""
    pose = situation.pose
    dx = situation.goal[0] - pose.x
    dy = situation.goal[1] - pose.y
    if dx * dx + dy * dy >= radius * radius:
        return None
    return -math.remainder(math.atan2(dy, dx) - pose.theta, 2.0 * math.pi)


def goal_handover(situation: Situation, radius: float, v0: float, k_th: float) -> tuple[float, float] | None:
    """Within ``radius`` (m) of the goal: (v m/s, w rad/s) aligning with the line to the goal; else None.

    A wall-guided law with the line to the goal as its axis and offset 0 is v = v0 cos(th~),
    w = -k_th tanh(th~) (th~ the heading relative to that line); it drives to the goal, since
    rho' = -v0 cos^2(th~). ``radius`` 0 never hands over.
    """
    if radius <= 0.0:
        return None
    th = goal_heading_error(situation, radius)
    if th is None:
        return None
    return v0 * math.cos(th), -k_th * math.tanh(th)
