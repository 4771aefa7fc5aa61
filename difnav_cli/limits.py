"""The robot's velocity and acceleration limits applied to the fused command (DESIGN §2).

|v| <= v_max, |w| <= w_max, then |v - v_prev| <= a_v T and |w - w_prev| <= a_w T, where the
previous values are the last command sent (m/s, rad/s; T the control period in s).
"""

from __future__ import annotations

import math

from difnav_cli.params import RobotParams


def clamp(x: float, lo: float, hi: float) -> float:
    """x limited to [lo, hi]; NaN becomes lo."""
    return hi if x > hi else (x if x >= lo else lo)


def limit_command(v: float, w: float, v_prev: float, w_prev: float, robot: RobotParams) -> tuple[float, float]:
    """The command closest to (v, w) within the speed limits and reachable from (v_prev, w_prev) in one period."""
    dv = robot.a_v * robot.period
    dw = robot.a_w * robot.period
    v = clamp(v, -robot.v_max, robot.v_max)
    w = clamp(w, -robot.w_max, robot.w_max)
    return clamp(v, v_prev - dv, v_prev + dv), clamp(w, w_prev - dw, w_prev + dw)


class CommandLimiter:
    """Stateful ``limit_command``: remembers the last command it let through."""

    __slots__ = ("v_max", "w_max", "dv", "dw", "v", "w")

    def __init__(self, robot: RobotParams):
        self.v_max, self.w_max = robot.v_max, robot.w_max
        self.dv = robot.a_v * robot.period
        self.dw = robot.a_w * robot.period
        self.v = 0.0
        self.w = 0.0

    def reset(self, v: float = 0.0, w: float = 0.0) -> None:
        """Set the previous command (m/s, rad/s); 0 at the start of a run."""
        self.v, self.w = float(v), float(w)

    def apply(self, v: float, w: float) -> tuple[float, float]:
        """Limit (v, w) and remember the result as the previous command."""
        if not (math.isfinite(v) and math.isfinite(w)):  # never pass a NaN to the motors
            v, w = 0.0, 0.0
        v = clamp(clamp(v, -self.v_max, self.v_max), self.v - self.dv, self.v + self.dv)
        w = clamp(clamp(w, -self.w_max, self.w_max), self.w - self.dw, self.w + self.dw)
        self.v, self.w = v, w
        return v, w
