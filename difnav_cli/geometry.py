"""Planar geometry shared by every stage: poses in metres and radians, angle wrapping."""

from __future__ import annotations

import math
from dataclasses import dataclass


def wrap_angle(a: float) -> float:
    """Wrap an angle (rad) to (-pi, pi]."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


@dataclass(frozen=True)
class Pose:
    """Robot pose in the world (or odometry) frame: x, y in m, theta in rad (0 = +x, CCW positive)."""

    x: float
    y: float
    theta: float
