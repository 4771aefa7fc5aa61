"""Unicycle robot body with acceleration limits, and simulated odometry with optional drift (DESIGN §2).

x' = v cos(theta), y' = v sin(theta), theta' = w. A run at constant (v, w) follows the closed-form
circle exactly; while the speeds ramp (a_v, a_w) toward the command, each substep takes the exact
distance and heading change of the ramp and lays them along one arc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from difnav_cli.config.fields import param
from difnav_cli.geometry import Pose, wrap_angle
from difnav_cli.params import RobotParams


def arc(x: float, y: float, theta: float, v: float, w: float, dt: float) -> tuple[float, float, float]:
    """Exact unicycle motion for time dt (s) at constant v (m/s), w (rad/s); theta not wrapped."""
    th1 = theta + w * dt
    if abs(w * dt) < 1e-9:
        # Straight line (second-order term keeps the limit smooth).
        mid = theta + 0.5 * w * dt
        return x + v * dt * math.cos(mid), y + v * dt * math.sin(mid), th1
    r = v / w
    return x + r * (math.sin(th1) - math.sin(theta)), y - r * (math.cos(th1) - math.cos(theta)), th1


def ramp(v0: float, target: float, a: float, h: float) -> tuple[float, float]:
    """Speed after h seconds ramping from v0 toward target at rate a, and its exact integral over h.

    Works for v (m/s, a in m/s^2; the integral is the distance, m) and w (rad/s; the heading change).
    """
    d = target - v0
    if abs(d) <= a * h:
        tau = abs(d) / a  # the command is reached after tau, then held
        return target, 0.5 * (v0 + target) * tau + target * (h - tau)
    v1 = v0 + (a * h if d > 0 else -a * h)
    return v1, 0.5 * (v0 + v1) * h


def _cached_pose(self) -> Pose:
    """The pose of an object holding x, y, theta (m, m, rad), theta wrapped to (-pi, pi].

    Read several times per simulated period: the (immutable) Pose is kept while x, y, theta are the
    same objects (identity, not ==, so even a sign of zero is never carried over).
    """
    x, y, th = self.x, self.y, self.theta
    key = self._pose_key
    if key is None or key[0] is not x or key[1] is not y or key[2] is not th:
        self._pose_key = (x, y, th)
        self._pose = Pose(x, y, wrap_angle(th))
    return self._pose


class RobotBody:
    """Pioneer 2-DX body: pose (m, rad), current speeds v (m/s), w (rad/s).

    ``step(v_cmd, w_cmd, dt)`` ramps v and w toward the command at most a_v, a_w (RobotParams) per
    second. The period is split into substeps (``substep`` s, 0.05 by default: 2 per 0.1 s period);
    in each, the distance and heading change are the exact integrals of the ramping speeds, laid
    along one arc, so speeds, travelled distance and heading are exact and only the arc's shape
    within a substep is approximated (by a circle instead of a clothoid). With ``grid`` given, the
    body stops at the first substep whose clearance is below the radius and sets ``collided``;
    ``min_clearance`` (m, centre to obstacle) is tracked over the substeps.
    """

    def __init__(self, pose: Pose, robot: RobotParams | None = None, *, substep: float = 0.05,
                 grid=None, v: float = 0.0, w: float = 0.0):
        self.robot = robot if robot is not None else RobotParams()
        self.substep = float(substep)
        self.grid = grid
        self.x, self.y, self.theta = float(pose.x), float(pose.y), float(pose.theta)
        self.v, self.w = float(v), float(w)
        self.collided = False
        self.min_clearance = math.inf
        self.distance = 0.0  # path length travelled (m)
        self._pose_key: tuple | None = None
        self._pose: Pose | None = None

    pose = property(_cached_pose, doc="Current pose; theta wrapped to (-pi, pi].")

    def step(self, v_cmd: float, w_cmd: float, dt: float) -> Pose:
        """Advance dt seconds toward the commanded speeds; return the new pose."""
        if self.collided:
            return self.pose
        x, y, th, v, w = self.x, self.y, self.theta, self.v, self.w
        grid = self.grid
        if grid is None and v == v_cmd and w == w_cmd:
            # Already at the command: one exact arc covers the whole period.
            x, y, th = arc(x, y, th, v, w, dt)
            self.distance += abs(v) * dt
        else:
            n = max(1, int(math.ceil(dt / self.substep - 1e-9)))
            h = dt / n
            a_v, a_w = self.robot.a_v, self.robot.a_w
            for _ in range(n):
                v, ds = ramp(v, v_cmd, a_v, h)
                w, dth = ramp(w, w_cmd, a_w, h)
                x, y, th = arc(x, y, th, ds / h, dth / h, h)
                self.distance += abs(ds)
                if grid is not None:
                    c = grid.clearance(x, y)
                    if c < self.min_clearance:
                        self.min_clearance = c
                    if c < self.robot.radius:
                        self.collided = True
                        v = w = 0.0
                        break
        self.x, self.y, self.theta, self.v, self.w = x, y, wrap_angle(th), v, w
        return self.pose


@dataclass(frozen=True)
class OdometryNoise:
    """Odometry drift settings of a world (its ``odometry:`` block). All zero = odometry is the truth."""

    scale_error: float = param(0.0, unit="1", ge=-0.5, le=0.5,
                               doc="systematic error of the measured distance (0.01 = reads 1% long)")
    heading_drift: float = param(0.0, unit="rad/m", ge=-1.0, le=1.0,
                                 doc="systematic heading error per metre travelled")
    distance_sigma: float = param(0.0, unit="m/sqrt(m)", ge=0.0,
                                  doc="random error of the distance increment, per sqrt(metre)")
    heading_sigma: float = param(0.0, unit="rad/sqrt(m)", ge=0.0,
                                 doc="random error of the heading increment, per sqrt(metre)")

    @property
    def enabled(self) -> bool:
        return any((self.scale_error, self.heading_drift, self.distance_sigma, self.heading_sigma))


class Odometry:
    """Dead-reckoned pose from the true motion, with the drift of ``noise`` (seeded ``rng``).

    ``update(true_pose)`` after each step takes the true increment (distance along the chord and
    heading change), corrupts it, and integrates it; returns the odometry pose. With noise all
    zero the odometry pose equals the true pose.
    """

    def __init__(self, start: Pose, noise: OdometryNoise | None = None, rng: np.random.Generator | None = None):
        self.noise = noise if noise is not None else OdometryNoise()
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self._true = start
        self.x, self.y, self.theta = start.x, start.y, start.theta
        self._pose_key: tuple | None = None
        self._pose: Pose | None = None

    pose = property(_cached_pose, doc="Odometry pose; theta wrapped to (-pi, pi].")

    def update(self, true_pose: Pose) -> Pose:
        p0, p1 = self._true, true_pose
        self._true = p1
        nz = self.noise
        if not nz.enabled:
            self.x, self.y, self.theta = p1.x, p1.y, p1.theta
            return p1
        dx, dy = p1.x - p0.x, p1.y - p0.y
        ds = math.hypot(dx, dy)
        # Signed distance: negative when moving backwards relative to the heading.
        mid = p0.theta + 0.5 * wrap_angle(p1.theta - p0.theta)
        if dx * math.cos(mid) + dy * math.sin(mid) < 0:
            ds = -ds
        dth = wrap_angle(p1.theta - p0.theta)
        root = math.sqrt(abs(ds))
        ds_m = ds * (1.0 + nz.scale_error)
        dth_m = dth + nz.heading_drift * abs(ds)
        if nz.distance_sigma > 0:
            ds_m += float(self.rng.normal(0.0, nz.distance_sigma * root))
        if nz.heading_sigma > 0:
            dth_m += float(self.rng.normal(0.0, nz.heading_sigma * root))
        m = self.theta + 0.5 * dth_m
        self.x += ds_m * math.cos(m)
        self.y += ds_m * math.sin(m)
        self.theta = wrap_angle(self.theta + dth_m)
        return self.pose
