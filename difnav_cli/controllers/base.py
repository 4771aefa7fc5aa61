"""The controller seam: one small class per control law, registered under its YAML name.

A controller receives the situation (features, pose, goal) and proposes (v, w) in m/s and rad/s.
It touches no device and keeps no hidden global state, so it can be built and tested offline; what
it keeps from one cycle to the next (obstacle avoidance's committed side) it forgets in ``reset``,
which ControlCycle.reset calls at the start of every run.
To add one: write a module with a ``Params`` frozen dataclass (fields declared with ``param``) and a
class with ``propose``; decorate it with ``@CONTROLLERS.register("name")``; import the module in
``controllers/__init__.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from difnav_cli.geometry import Pose
from difnav_cli.params import RobotParams
from difnav_cli.registry import Registry
from difnav_cli.sensing.features import Features


@dataclass(frozen=True)
class Situation:
    """What every controller sees in one cycle: features (m), pose (m, rad) and goal (m, world frame)."""

    features: Features
    pose: Pose
    goal: tuple[float, float]


class Controller:
    """Base of the four controllers. Subclasses set ``Params`` and implement ``propose``."""

    Params: ClassVar[type]

    def __init__(self, params, robot: RobotParams):
        self.params = params
        self.robot = robot

    def propose(self, situation: Situation) -> tuple[float, float]:
        """Return the proposed (v [m/s], w [rad/s]) for this situation."""
        raise NotImplementedError

    def reset(self) -> None:
        """Start of a run: forget whatever was kept from earlier cycles (most controllers keep nothing)."""


CONTROLLERS: Registry[type[Controller]] = Registry("controller")
