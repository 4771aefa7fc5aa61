"""Benchmark: the fuzzy supervisor's four covariances per situation (rules/paper.yaml).

Targets (rule-base issue): scalar path <= 8 us for all four covariances of one situation; batch
path <= 1 us per situation at 10,000 situations. (Peers, for one output: simpful ~560 us,
pyfuzzylite ~1.6 ms.) Prints medians over repeated runs on random situations in the sonar's range.

    python benchmarks/bench_fuzzy.py [--n 10000] [--repeats 7]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from difnav_cli.config.rulebase import load_rulebase  # noqa: E402
from difnav_cli.fuzzy.supervisor import Supervisor  # noqa: E402


def situations(n: int, max_range: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    d_min, d_l, d_r = rng.uniform(0.1, max_range, size=(3, n))
    return d_min, d_l * d_r, np.minimum(d_l, d_r)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10_000, help="situations per run")
    ap.add_argument("--repeats", type=int, default=7, help="runs; the median is reported")
    args = ap.parse_args()

    rb = load_rulebase(ROOT / "rules" / "paper.yaml")
    sup = Supervisor(rb.fuzzy)
    d_min, sp, sm = situations(args.n, rb.sonar.max_range)
    rows = list(zip(d_min.tolist(), sp.tolist(), sm.tolist()))  # plain floats, as the control cycle passes

    def scalar_run(f) -> float:
        t0 = time.perf_counter()
        for x in rows:
            f(*x)
        return (time.perf_counter() - t0) / len(rows) * 1e6

    def batch_run() -> float:
        t0 = time.perf_counter()
        sup.covariances_batch(d_min, sp, sm)
        return (time.perf_counter() - t0) / args.n * 1e6

    scalar_run(sup.covariances)
    batch_run()  # warm-up
    scalar = statistics.median(scalar_run(sup.covariances) for _ in range(args.repeats))
    batch = statistics.median(batch_run() for _ in range(args.repeats))
    print(f"  scalar path (4 covariances)       {scalar:8.2f} us/situation   (target <= 8)")
    print(f"  batch path at n = {args.n:<6d}          {batch:8.3f} us/situation   (target <= 1)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
