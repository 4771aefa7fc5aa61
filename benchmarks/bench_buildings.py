"""Buildings: success over seeds for every named goal of the building worlds (issue 10's acceptance set).

For each world and each of its named goals: episodes over seeds from the world's start (a map's home),
the share that reached the goal, collisions, timeouts, left-the-map, and for the successes the travelled
distance as a ratio to the shortest collision-free path (`difnav worlds check`'s length; target <= 1.3).
Extra ARIA maps (e.g. MobileRobots' AMROffice.map, which may not be shipped here) are named with --map.

Usage: python benchmarks/bench_buildings.py [--seeds N] [--jobs J] [--rules R] [--map FILE.map ...]
       [--world FILE ...] (default: the building set in worlds/, 1 seed)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from difnav_cli.compare import default_workers, make_jobs, run_jobs  # noqa: E402
from difnav_cli.sim.goals import check_goals  # noqa: E402
from difnav_cli.sim.world import load_world  # noqa: E402

BUILDINGS = ["door_room.yaml", "rooms.yaml", "dead_end.yaml", "t_junctions.yaml", "maze.yaml",
             "cluttered_hall.yaml", "floor.map", "warehouse.map"]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=default_workers())
    ap.add_argument("--rules", default=str(ROOT / "rules" / "paper.yaml"))
    ap.add_argument("--fusion", default="dif")
    ap.add_argument("--world", action="append", default=None, help="world files instead of the building set")
    ap.add_argument("--map", action="append", default=[], help="extra ARIA maps (all their named goals)")
    args = ap.parse_args()
    worlds = args.world or [str(ROOT / "worlds" / w) for w in BUILDINGS]
    worlds += args.map
    jobs, shortest = [], {}
    for w in worlds:
        world = load_world(w)
        for label, _p, diags, length in check_goals(world):
            if diags or length is None:
                print(f"  skipped {Path(w).name} goal '{label}': {diags[0].message if diags else 'no start'}")
                continue
            shortest[(w, label)] = length
            jobs += make_jobs([w], [args.fusion], args.seeds, args.rules, goal=label)
    t0 = time.perf_counter()
    results, _ = run_jobs(jobs, args.jobs)
    wall = time.perf_counter() - t0
    groups: dict[tuple[str, str], list] = {key: [] for key in shortest}
    for r in results:
        groups[(r.world, r.goal)].append(r)
    print(f"bench_buildings: {len(results)} runs ({len(shortest)} world goals x {args.seeds} seeds, {args.fusion}, "
          f"{Path(args.rules).name}) on {args.jobs} workers in {wall:.1f} s")
    print(f"  {'world':<16} {'goal':<14} {'shortest m':>10} {'goal':>7} {'coll':>5} {'t/o':>4} {'left':>5} "
          f"{'dist / shortest':>16}")
    total_ok = total = 0
    for (w, goal), rs in groups.items():
        ok = [r for r in rs if r.outcome == "goal"]
        total_ok += len(ok)
        total += len(rs)
        ratio = (sum(r.indexes["distance_m"] for r in ok) / len(ok) / shortest[(w, goal)]) if ok else float("nan")
        print(f"  {Path(w).stem:<16} {goal[:14]:<14} {shortest[(w, goal)]:>10.2f} {len(ok):>3}/{len(rs):<3} "
              f"{sum(r.outcome == 'collision' for r in rs):>5} {sum(r.outcome == 'timeout' for r in rs):>4} "
              f"{sum(r.outcome == 'left_map' for r in rs):>5} {ratio:>16.2f}")
    print(f"  reached            {total_ok:8d} of {total} runs   (target >= 95% per goal)")


if __name__ == "__main__":
    main()
