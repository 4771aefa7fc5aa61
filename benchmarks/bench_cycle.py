"""Benchmark: one full control cycle (16 ranges in, command out) on the scalar path.

No target: the robot's cycle is 100 ms, and the simulator's whole loop (benchmarks/bench_sim.py,
>= 10,000 steps/s) is the figure that matters. Prints the median, 10th and 90th percentiles over a
synthetic drive down a corridor with random sonar noise, for
  (a) the real supervisor from rules/paper.yaml, when the rule base loads, and
  (b) a constant stand-in supervisor (the cycle's own cost: hold, features, controllers, DIF, limits).

    python benchmarks/bench_cycle.py [--n 20000]
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import difnav_cli.controllers  # noqa: E402,F401
import difnav_cli.fusion  # noqa: E402,F401
from difnav_cli.controllers.base import CONTROLLERS  # noqa: E402
from difnav_cli.cycle import ControlCycle  # noqa: E402
from difnav_cli.fusion.base import FUSIONS  # noqa: E402
from difnav_cli.geometry import Pose  # noqa: E402
from difnav_cli.params import RobotParams, SonarParams  # noqa: E402
from difnav_cli.sensing.sonar import SONAR_POSES  # noqa: E402

NAMES = ("corridor", "point_to_point", "obstacle_avoidance", "wall_following")


class ConstantSupervisor:
    names = NAMES

    def covariances(self, d_min, side_product, side_min):
        return (0.01, 100.0, 100.0, 1.0)


def corridor_ranges(y: float, theta: float, half_width: float, rng: random.Random) -> list[float]:
    """Axis ranges of the 16 sonars in a straight corridor |Y| <= half_width (robot at lateral y, heading theta)."""
    out = []
    for sx, sy, h in SONAR_POSES:
        py = y + sx * math.sin(theta) + sy * math.cos(theta)
        a = theta + h
        s = math.sin(a)
        if s > 1e-9:
            r = (half_width - py) / s
        elif s < -1e-9:
            r = (-half_width - py) / s
        else:
            r = 5.0
        r = min(5.0, max(0.1, r + rng.gauss(0.0, 0.01)))
        if rng.random() < 0.05:
            r = 5.0  # dropout
        out.append(r)
    return out


def make_cycle(supervisor) -> ControlCycle:
    robot, sonar = RobotParams(), SonarParams()
    ctrls = [(n, CONTROLLERS.get(n)(CONTROLLERS.get(n).Params(), robot)) for n in NAMES]
    dif = FUSIONS.get("dif")(FUSIONS.get("dif").Params(), robot)
    return ControlCycle(supervisor, ctrls, dif, robot, sonar)


def real_cycle():
    try:
        from difnav_cli.config.rulebase import load_rulebase
        return ControlCycle.from_rulebase(load_rulebase(ROOT / "rules" / "paper.yaml"))
    except Exception as exc:  # not landed yet, or broken: say so and bench the stand-in only
        print(f"(real supervisor unavailable: {type(exc).__name__}: {exc})")
        return None


def bench(cycle: ControlCycle, n: int) -> list[float]:
    rng = random.Random(1)
    inputs = []
    for k in range(n):
        y = 0.3 * math.sin(k / 50.0)
        th = 0.2 * math.cos(k / 37.0)
        inputs.append((tuple(corridor_ranges(y, th, 1.0, rng)), Pose(0.03 * k, y, th)))
    goal = (50.0, 5.0)
    step = cycle.step
    clock = time.perf_counter_ns
    for ranges, pose in inputs[:200]:  # warm up
        step(ranges, pose, goal)
    cycle.reset()
    times = []
    for ranges, pose in inputs:
        t0 = clock()
        step(ranges, pose, goal)
        times.append((clock() - t0) / 1000.0)
    return times


def report(label: str, times: list[float]) -> None:
    q = statistics.quantiles(times, n=10)
    print(f"{label:<34} median {statistics.median(times):6.1f} us   p10 {q[0]:6.1f}   p90 {q[-1]:6.1f}   "
          f"(n={len(times)})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20000)
    args = ap.parse_args()
    real = real_cycle()
    if real is not None:
        report("full cycle, rules/paper.yaml", bench(real, args.n))
    report("cycle with constant supervisor", bench(make_cycle(ConstantSupervisor()), args.n))


if __name__ == "__main__":
    main()
