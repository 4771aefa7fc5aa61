"""Sonar ray-casting speed on worlds/office.yaml: full 16-sonar rings per second (target >= 50,000).

Prints: the sonar model's setup (distance transform and surface orientations of the grid); rings/s
for one ring per call (what the simulation loop does, noise on), through the compiled march
(difnav_cli/sim/_ring.c, if built) and through the numpy path, and for a batch of poses per call
(``SonarModel.read_many``, compiled); the robot body's steps/s; peak memory (MB). Poses are drawn in
the corridor and hall free space. bench_maps.py measures the same model on building-size maps.
Usage: python benchmarks/bench_raycast.py [--world W] [--n N]
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from difnav_cli.geometry import Pose  # noqa: E402
from difnav_cli.params import RobotParams  # noqa: E402
from difnav_cli.sim.kinematics import RobotBody  # noqa: E402
from difnav_cli.sim.sonar_model import SonarModel  # noqa: E402
from difnav_cli.sim.world import load_world  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--world", default=str(ROOT / "worlds" / "office.yaml"))
    ap.add_argument("--n", type=int, default=20_000)
    args = ap.parse_args()
    world = load_world(args.world)
    g = world.grid
    t0 = time.perf_counter()
    sm = SonarModel(g, world.sonar, np.random.default_rng(0))  # the grid's EDT and normals are made here
    setup = time.perf_counter() - t0
    rng = np.random.default_rng(1)
    poses = []
    while len(poses) < args.n:
        x0, x1, y0, y1 = g.extent
        x, y = rng.uniform(x0 + 0.5, x1 - 0.5), rng.uniform(y0 + 0.5, y1 - 0.5)
        if g.clearance(x, y) >= 0.3:
            poses.append(Pose(x, y, rng.uniform(-np.pi, np.pi)))
    single = rings_per_s(sm.read_list, poses)
    numpy_path = SonarModel(g, world.sonar, np.random.default_rng(0), compiled=False)
    single_np = rings_per_s(numpy_path.read, poses[:500], passes=1)
    arr = np.array([[p.x, p.y, p.theta] for p in poses])
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for k in range(0, len(arr), 1000):
            sm.read_many(arr[k:k + 1000])
        best = min(best, time.perf_counter() - t0)
    batch = len(arr) / best
    body = RobotBody(Pose(0.0, 0.0, 0.0), RobotParams())
    cmds = rng.uniform([-0.3, -1.0], [0.3, 1.0], (20_000, 2))
    t0 = time.perf_counter()
    for v, w in cmds:
        body.step(v, w, 0.1)
    body_rate = len(cmds) / (time.perf_counter() - t0)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"  sonar model setup      {setup * 1e3:8.1f} ms  ({sm.describe()})")
    kind = "compiled march" if sm.compiled else "numpy: extension not built"
    print(f"  sonar rings, 1 per call {single:8.0f} rings/s ({1e6 / single:.1f} us per ring, noise on, {kind}; "
          f"target 50000)")
    print(f"  sonar rings, numpy path {single_np:8.0f} rings/s ({1e6 / single_np:.1f} us per ring, noise on)")
    print(f"  sonar rings, batched    {batch:8.0f} rings/s (read_many, 1000 poses per call, "
          f"{batch * 16 * world.sonar.rays / 1e6:.1f} M rays/s)")
    print(f"  robot body steps        {body_rate:8.0f} steps/s (0.1 s periods, 2 substeps when accelerating)")
    print(f"  peak memory             {peak:8.0f} MB")


def rings_per_s(read, poses, passes: int = 3) -> float:
    """Best of ``passes`` passes (the machine is shared); a pass reads the poses in random order, as drawn."""
    best = float("inf")
    for _ in range(passes):
        t0 = time.perf_counter()
        for p in poses:
            read(p)
        best = min(best, time.perf_counter() - t0)
    return len(poses) / best


if __name__ == "__main__":
    main()
