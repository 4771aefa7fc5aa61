"""One simulated episode: world + rule base -> control cycles until goal, collision or time limit.

The loop per control period T (DESIGN §1): the sonar model reads the ring at the true pose, the
control cycle turns ranges + odometry pose + goal into a command, the robot body integrates it with
its acceleration limits, and the grid's clearance decides collision. ``Simulation`` exposes one
``step()`` so the CLI can pace, draw and stop it; ``run_episode`` runs it to the end (compare,
benchmarks, tests).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable

import numpy as np

from difnav_cli.cycle import ControlCycle
from difnav_cli.geometry import Pose
from difnav_cli.runlog import nav_to_log, record_to_log
from difnav_cli.sim.indexes import IndexAccumulator, Indexes
from difnav_cli.sim.kinematics import Odometry, RobotBody
from difnav_cli.sim.sonar_model import SonarModel

#: Outcomes of an episode and the CLI exit code of each.
#: ``left_map``: the robot's centre went beyond an ARIA map's bounds (unknown space, not an obstacle).
#: ``stuck``: the navigator's recoveries made no progress (the robot never stands still to the time limit).
EXIT_CODES = {"goal": 0, "collision": 3, "timeout": 4, "stuck": 6, "left_map": 7, "interrupted": 130}


@dataclass
class Sample:
    """One control cycle of a simulated run: time (s), true pose, sonar (m), clearance (m), record."""

    t: float
    pose: Pose
    ranges: tuple[float, ...]
    clearance: float
    record: Any  # StepRecord
    nav: Any = None  # NavStep of the navigator, or None without one

    def to_log(self) -> dict:
        out = {"t": round(self.t, 4), "pose": [self.pose.x, self.pose.y, self.pose.theta],
               "sonar": list(self.ranges), "clearance": self.clearance, **record_to_log(self.record)}
        if self.nav is not None:
            out.update(nav_to_log(self.nav))
        return out


@dataclass
class EpisodeResult:
    outcome: str  # goal | collision | timeout | left_map | interrupted
    indexes: Indexes
    samples: list[Sample] = field(default_factory=list)

    @property
    def success(self) -> bool:
        return self.outcome == "goal"


class Simulation:
    """A steppable episode. Build with ``Simulation.create(world, rulebase, seed=...)``."""

    def __init__(self, world, cycle: ControlCycle, sonar: SonarModel, body: RobotBody, robot_radius: float,
                 period: float, max_time: float, keep_samples: bool = True, odometry: Odometry | None = None,
                 navigator=None):
        self.world = world
        self.cycle = cycle
        self.sonar = sonar
        self.body = body
        # The controllers see the odometry pose (the world's drift, if any); indexes use the true pose.
        self.odometry = odometry if odometry is not None else Odometry(body.pose)
        self.radius = robot_radius
        self.period = period
        self.max_time = max_time
        self.keep = keep_samples
        self.t = 0.0
        self.outcome: str | None = None
        self.acc = IndexAccumulator()
        self.samples: list[Sample] = []
        self.min_clearance = float("inf")
        self.navigator = navigator
        #: every route the navigator planned: (t s, Route), for the plot
        self.routes: list = []

    @classmethod
    def create(cls, world, rulebase, *, seed: int = 0, ideal_sonar: bool = False, max_time: float | None = None,
               fusion: str | None = None, keep_samples: bool = True, plan: bool = False,
               use_map: bool = True) -> "Simulation":
        """Episode of ``world`` under ``rulebase``; ``fusion`` overrides the rule base's strategy by name.

        The navigator runs when the rule base has a ``navigator:`` block or ``plan`` is True (its
        defaults then); ``use_map`` False gives it no map: it knows only what its sonar has seen.
        """
        if fusion is not None and fusion != rulebase.fusion.type:
            from difnav_cli.config.rulebase import default_fusion_spec
            rulebase = replace(rulebase, fusion=default_fusion_spec(fusion))
        rng = np.random.default_rng(seed)
        world.blocked.clearance_map  # per-world setup: the collision check's distance transform (the sonar's is grid's)
        cycle = ControlCycle.from_rulebase(rulebase)
        sonar = SonarModel(world.grid, world.sonar, rng, sonar=rulebase.sonar, ideal=ideal_sonar)
        body = RobotBody(world.start, rulebase.robot)
        odometry = Odometry(world.start, world.odometry, rng)
        limit = max_time if max_time is not None else world.time_limit
        navigator = None
        if rulebase.navigator is not None or plan:
            navigator = make_navigator(world, rulebase, use_map=use_map)
        return cls(world, cycle, sonar, body, rulebase.robot.radius, rulebase.robot.period, limit, keep_samples,
                   odometry, navigator)

    @property
    def done(self) -> bool:
        return self.outcome is not None

    def step(self) -> Sample:
        """Run one control period; sets ``outcome`` when the episode ends."""
        pose = self.body.pose
        ranges = self.sonar.read_list(pose)  # plain floats: numpy scalars slow the cycle down
        odo = self.odometry.pose
        nav = None
        if self.navigator is None:
            rec = self.cycle.step(ranges, odo, self.world.goal)
        else:
            nav = self.navigator.update(self.t, odo, ranges)
            if nav.route is not None:
                self.routes.append((self.t, nav.route))
            rec = self.cycle.step(ranges, odo, self.world.goal, target=nav.target, override=nav.override,
                                  forward_only=nav.forward_only, v_cap=nav.v_cap)
        # The body may not cross what is blocked (walls, and a map's forbidden lines and areas).
        clearance = self.world.blocked.clearance(pose.x, pose.y) - self.radius
        self.min_clearance = min(self.min_clearance, clearance)
        sample = Sample(self.t, pose, ranges, clearance, rec, nav)
        self.acc.add(self.t, pose.x, pose.y, pose.theta, ranges, clearance)
        if self.keep:
            self.samples.append(sample)
        if rec.goal_reached:
            self.outcome = "goal"
            return sample
        if self.world.bounds is not None and not self.world.inside_bounds(pose.x, pose.y):
            self.outcome = "left_map"
            return sample
        if clearance < 0.0:
            self.outcome = "collision"
            return sample
        if nav is not None and nav.state == "STUCK":
            self.outcome = "stuck"
            return sample
        if self.t >= self.max_time - 1e-9:
            self.outcome = "timeout"
            return sample
        self.odometry.update(self.body.step(rec.command[0], rec.command[1], self.period))
        self.t += self.period
        return sample

    def interrupt(self) -> None:
        if self.outcome is None:
            self.outcome = "interrupted"

    def result(self) -> EpisodeResult:
        return EpisodeResult(self.outcome or "interrupted", self.acc.result(), self.samples)


def make_navigator(world, rulebase, *, use_map: bool = True):
    """The navigator of a simulated run: the rule base's ``navigator:`` block (defaults if it has none)
    on the world's grid, with the world's blocked cells (walls, forbidden lines) as its map, or no map."""
    from difnav_cli.navigator.navigator import GridGeometry, Navigator, NavigatorSpec

    from difnav_cli.sim.world import navigable

    spec = rulebase.navigator if rulebase.navigator is not None else NavigatorSpec()
    blocked = navigable(world)  # walls, forbidden lines and areas, and beyond the map's bounds
    geometry = GridGeometry(blocked.occ.shape, blocked.resolution, tuple(blocked.origin))
    return Navigator(spec, rulebase.robot, geometry, blocked.occ if use_map else None, world.goal,
                     rulebase.sonar)


def run_episode(world, rulebase, *, seed: int = 0, ideal_sonar: bool = False, max_time: float | None = None,
                fusion: str | None = None, keep_samples: bool = False,
                on_sample: Callable[[Sample], None] | None = None, plan: bool = False,
                use_map: bool = True) -> EpisodeResult:
    """Run an episode to its end and return its outcome and indexes."""
    sim = Simulation.create(world, rulebase, seed=seed, ideal_sonar=ideal_sonar, max_time=max_time,
                            fusion=fusion, keep_samples=keep_samples, plan=plan, use_map=use_map)
    while not sim.done:
        s = sim.step()
        if on_sample is not None:
            on_sample(s)
    return sim.result()
