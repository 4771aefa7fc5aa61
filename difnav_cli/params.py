"""Robot, sonar and supervisor parameters shared by every stage (DESIGN §2, §3, §4).

Each field is a ``param``: default, unit, documentation and bounds; the rule base's ``robot:`` and
``sonar:`` blocks are validated against these fields.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from difnav_cli.config.fields import param

#: The Pioneer 2-DX's own top translational speed (m/s); v_max above it is a lint error.
PIONEER_V_LIMIT = 1.2
#: The Pioneer 2-DX's own top rotational speed (rad/s).
PIONEER_W_LIMIT = math.radians(300.0)


@dataclass(frozen=True)
class RobotParams:
    """Motion limits and body of the robot (DESIGN §2)."""

    v_max: float = param(0.3, unit="m/s", gt=0.0, doc="navigation speed limit |v| (the paper's ideal 0.3 m/s)")
    w_max: float = param(1.0, unit="rad/s", gt=0.0, doc="navigation turn-rate limit |w|")
    a_v: float = param(0.3, unit="m/s^2", gt=0.0, doc="translational acceleration/deceleration limit")
    a_w: float = param(math.radians(100.0), unit="rad/s^2", gt=0.0,
                       doc="rotational acceleration/deceleration limit (100 deg/s^2)")
    radius: float = param(0.25, unit="m", gt=0.0, doc="body radius used for collision checks")
    period: float = param(0.1, unit="s", gt=0.0, doc="control cycle period T (the SIP period)")
    goal_tolerance: float = param(0.1, unit="m", gt=0.0, doc="goal reached when closer than this")


@dataclass(frozen=True)
class SonarParams:
    """Sonar range limits and the dropout hold (DESIGN §2, §3)."""

    min_range: float = param(0.1, unit="m", ge=0.0, doc="shortest range a sonar reports")
    max_range: float = param(5.0, unit="m", gt=0.0, doc="range meaning 'no echo'; longer readings are clamped")
    hold: int = param(2, unit="samples", ge=1, le=100,
                      doc="each sonar's value is the least of its last N readings (at most 100: 10 s at 10 Hz)")
