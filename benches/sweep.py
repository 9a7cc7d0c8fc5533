#!/usr/bin/env python3
"""Sweep throughput, measured in one process: the Rust-only run of a
scenario (metrics only, `_rps3._time_run`) against `rps3.sweep` rows of the
same scenario on 1 and 2 workers. Prints a markdown section (benches/report.py
puts it into REPORT.md). Medians of several repeats; the machine is shared
and noisy, so read ratios, not absolute times."""

from __future__ import annotations

import os
import statistics
import sys
import time

import rps3
from rps3 import _rps3

SCENARIO = dict(trajectory="trajectory2", controller="ccpm", dt=1e-3)
RUNS = 16
REPEATS = 5


def per_run_sweep(workers: int) -> float:
    items = [SCENARIO] * RUNS
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        rows = rps3.sweep(items, workers=workers)
        times.append((time.perf_counter() - t0) / RUNS)
        assert all(r.error is None for r in rows)
    return statistics.median(times)


def main() -> int:
    s = rps3.Scenario(SCENARIO["trajectory"], SCENARIO["controller"], dt=SCENARIO["dt"])
    rust = _rps3._time_run(s.machine, s.trajectory._native, s.controller, s.dt, None, {}, 2 * REPEATS + 1)
    one = per_run_sweep(1)
    two = per_run_sweep(2)
    cores = os.cpu_count() or 1
    lines = [
        "## Sweep throughput (rps3.sweep)",
        "",
        f"`rps3.sweep` of {RUNS} copies of `simulate(\"trajectory2\", \"ccpm\", dt=1e-3)` (7 001 cycles each, "
        f"metrics with the true path distance), median of {REPEATS} sweeps, against the same scenario run in Rust "
        f"alone (`_rps3._time_run`, the work of `run_7s_1khz/ccpm_arx_metrics`), all in one process; {cores} cores.",
        "",
        "| measurement | per run | ratio |",
        "|---|---|---|",
        f"| Rust only, metrics | {rust * 1e3:.3f} ms | 1 |",
        f"| sweep, 1 worker | {one * 1e3:.3f} ms | {one / rust:.3f} × Rust only (target ≤ 1.10) |",
        f"| sweep, 2 workers | {two * 1e3:.3f} ms | throughput {one / two:.2f} × 1 worker (target ≥ 1.8) |",
        "",
    ]
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
