"""The four controllers of the paper; importing this package registers them in ``CONTROLLERS``."""

from difnav_cli.controllers.base import CONTROLLERS, Controller, Situation
from difnav_cli.controllers import corridor, obstacle_avoidance, point_to_point, wall_following  # noqa: F401  (registers)

__all__ = ["CONTROLLERS", "Controller", "Situation"]
