"""Feature types (SPEC §3). The extraction functions live beside them (control-core issue)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class WallEstimate:
    """A wall line seen by one side's sonars, in the robot frame.

    distance: perpendicular distance from the robot's centre of rotation to the wall line (m, > 0).
    angle: direction of the wall line relative to the robot heading (rad, wrapped to (-pi/2, pi/2]);
      0 = parallel; positive = the wall runs to the robot's left of straight ahead.
    """

    distance: float
    angle: float


@dataclass(frozen=True)
class Features:
    """Everything derived from one held sonar ring. Distances in m, products in m^2.

    d_min: least of the frontal sonars 1..6; d_l = min(s0, s15); d_r = min(s7, s8);
    side_product = d_l * d_r; side_min = min(d_l, d_r); ranges: the 16 held ranges (m);
    left_wall / right_wall: wall-line estimates, None where a side sees no wall.
    """

    d_min: float
    d_l: float
    d_r: float
    side_product: float
    side_min: float
    ranges: tuple[float, ...]
    left_wall: WallEstimate | None = None
    right_wall: WallEstimate | None = None
