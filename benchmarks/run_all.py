"""Run every benchmark script in benchmarks/ and print one table of their headline figures.

Usage: python benchmarks/run_all.py
Each bench_*.py prints lines of the form "  <label>  <number> <unit> ..."; this collects them.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main() -> int:
    scripts = sorted(HERE.glob("bench_*.py"))
    failed = 0
    rows: list[tuple[str, str]] = []
    for script in scripts:
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
        took = time.perf_counter() - t0
        if proc.returncode != 0:
            failed += 1
            rows.append((script.stem, f"FAILED (exit {proc.returncode}): {proc.stderr.strip().splitlines()[-1:]}"))
            continue
        for line in proc.stdout.splitlines():
            if line.strip():
                rows.append((script.stem, line.rstrip()))
        rows.append((script.stem, f"  (script took {took:.1f} s)"))
    width = max(len(r[0]) for r in rows) if rows else 10
    print(f"{'benchmark'.ljust(width)}  figure")
    for name, line in rows:
        print(f"{name.ljust(width)}  {line}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
