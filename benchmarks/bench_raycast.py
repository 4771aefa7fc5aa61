"""Sonar ray-casting speed on worlds/office.yaml: full 16-sonar rings per second (target >= 50,000).

Prints: the ray table's build time and size, and the time to open it from the disk cache
(``table_cache``; with DIFNAV_CACHE_DIR="" there is none); rings/s for one ring per call (what the simulation loop
does, noise on), through the compiled ring read (difnav_cli/sim/_ring.c, if built) and through the
numpy path, and for a batch of poses per call (``SonarModel.read_many``); the robot body's steps/s;
peak memory (MB). Poses are drawn in the corridor and hall free space.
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
from difnav_cli.sim import raycast, table_cache  # noqa: E402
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
    table = raycast.RayTable(g)  # built, whatever the caches hold
    build = time.perf_counter() - t0
    key = table_cache.table_key(g, table.n_bins, table.max_range)
    stored = table_cache.store(key, table.codes) is not None
    size = table.codes.size
    # One table alive at a time, as in a run (a build, or the cached copy): two would double the peak memory
    del table
    t0 = time.perf_counter()
    cached = table_cache.load(key, size) if stored else None
    opened = time.perf_counter() - t0
    have_cached = cached is not None
    del cached  # the model below opens its own
    sm = SonarModel(g, world.sonar, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    poses = []
    while len(poses) < args.n:
        x0, x1, y0, y1 = g.extent
        x, y = rng.uniform(x0 + 0.5, x1 - 0.5), rng.uniform(y0 + 0.5, y1 - 0.5)
        if g.clearance(x, y) >= 0.3:
            poses.append(Pose(x, y, rng.uniform(-np.pi, np.pi)))
    single = rings_per_s(sm.read_list, poses)
    numpy_path = SonarModel(g, world.sonar, np.random.default_rng(0), compiled=False)
    single_np = rings_per_s(numpy_path.read, poses)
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
    if have_cached:
        print(f"  ray table from disk    {opened * 1e3:8.1f} ms  (memory-mapped, CRC-32 of the contents checked)")
    else:
        print("  ray table from disk         -     (no disk cache: DIFNAV_CACHE_DIR is empty or not writable)")
    print(f"  ray table build        {build:8.2f} s   ({sm.table.nbytes / 1e6:.0f} MB, {sm.n_bins} angle bins, "
          f"{g.shape[1]} x {g.shape[0]} cells)")
    kind = "compiled ring read" if sm.compiled else "numpy: extension not built"
    print(f"  sonar rings, 1 per call {single:8.0f} rings/s ({1e6 / single:.1f} us per ring, noise on, {kind}; "
          f"target 50000)")
    print(f"  sonar rings, numpy path {single_np:8.0f} rings/s ({1e6 / single_np:.1f} us per ring, noise on)")
    print(f"  sonar rings, batched    {batch:8.0f} rings/s (read_many, 1000 poses per call, numpy)")
    print(f"  robot body steps        {body_rate:8.0f} steps/s (0.1 s periods, 2 substeps when accelerating)")
    print(f"  peak memory             {peak:8.0f} MB")


def rings_per_s(read, poses) -> float:
    """Best of 3 passes (the machine is shared); a pass reads the poses in random order, as drawn."""
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for p in poses:
            read(p)
        best = min(best, time.perf_counter() - t0)
    return len(poses) / best


if __name__ == "__main__":
    main()
