#!/usr/bin/env python3
"""Python-side benchmarks, each measured in one process: the sweep's
throughput (the Rust-only run of a scenario, metrics only, against
`rps3.sweep` rows on 1 and 2 workers), `simulate`'s overhead over the Rust
run recording every cycle, and vectorized inverse kinematics against a
vectorized NumPy implementation of the same formula. Prints markdown
sections (benches/report.py puts them into REPORT.md). Medians of several
repeats; the machine is shared and noisy, so read ratios, not absolute times.
`make bench` runs it on the installed manylinux wheel (its venv), the build a
user of `pip install rps3` runs."""

from __future__ import annotations

import os
import statistics
import sys
import time

import numpy as np

import rps3
from rps3 import _rps3

SCENARIO = dict(trajectory="trajectory2", controller="ccpm", dt=1e-3)
RUNS = 16
REPEATS = 5


def per_run_sweep(workers: int) -> float:
    t0 = time.perf_counter()
    rows = rps3.sweep([SCENARIO] * RUNS, workers=workers)
    assert all(r.error is None for r in rows)
    return (time.perf_counter() - t0) / RUNS


def main() -> int:
    s = rps3.Scenario(SCENARIO["trajectory"], SCENARIO["controller"], dt=SCENARIO["dt"])
    # Interleaved, so that a slow spell of the shared machine hits all three alike.
    rust_t, one_t, two_t = [], [], []
    for _ in range(REPEATS):
        rust_t.append(_rps3._time_run(s.machine, s.trajectory._native, s._settings, RUNS))
        one_t.append(per_run_sweep(1))
        two_t.append(per_run_sweep(2))
    rust, one, two = (statistics.median(x) for x in (rust_t, one_t, two_t))
    cores = os.cpu_count() or 1
    lines = [
        "## Sweep throughput (rps3.sweep)",
        "",
        f"`rps3.sweep` of {RUNS} copies of `simulate(\"trajectory2\", \"ccpm\", dt=1e-3)` (7 001 cycles each, "
        f"metrics with the true path distance), median of {REPEATS} sweeps, against the same scenario run in Rust "
        f"alone (`_rps3._time_run`, median of {RUNS} runs; the work of `run_7s_1khz/ccpm_arx_metrics`), the three "
        f"interleaved in one process; {cores} cores; rps3 from {_build()}.",
        "",
        "| measurement | per run | ratio |",
        "|---|---|---|",
        f"| Rust only, metrics | {rust * 1e3:.3f} ms | 1 |",
        f"| sweep, 1 worker | {one * 1e3:.3f} ms | {one / rust:.3f} × Rust only (target ≤ 1.10) |",
        f"| sweep, 2 workers | {two * 1e3:.3f} ms | throughput {one / two:.2f} × 1 worker (target ≥ 1.8) |",
        "",
    ]
    lines += overhead() + ik_vs_numpy()
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


def _build() -> str:
    """Which rps3 is measured: the wheel's venv or another install."""
    here = os.path.abspath(rps3.__file__)
    return "the manylinux wheel (target/wheel-venv)" if "wheel-venv" in here else f"`{os.path.dirname(here)}`"


def _median(f, n: int = 9) -> float:
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def overhead() -> list:
    s = rps3.Scenario(SCENARIO["trajectory"], SCENARIO["controller"], dt=SCENARIO["dt"])
    rec = _rps3._time_run(s.machine, s.trajectory._native, s._settings, 9, True)
    sim = _median(lambda: rps3.simulate(SCENARIO["trajectory"], SCENARIO["controller"], dt=SCENARIO["dt"]))
    cycles = len(rps3.simulate(SCENARIO["trajectory"], SCENARIO["controller"], dt=SCENARIO["dt"]))
    return ["## simulate overhead", "",
            "`rps3.simulate(\"trajectory2\", \"ccpm\", dt=1e-3)` (checks, the run, numpy arrays, the true full "
            "poses, the `Run`) against the same run in Rust writing every cycle into the arrays' columns "
            "(`_rps3._time_run(..., record=True)`), medians of 9, one process.", "",
            "| measurement | time | ratio |", "|---|---|---|",
            f"| Rust run recording every cycle | {rec * 1e3:.2f} ms | 1 |",
            f"| rps3.simulate | {sim * 1e3:.2f} ms | {sim / rec:.3f} (target ≤ 1.15) |", "",
            f"End to end, arrays included: {cycles / sim / 1e6:.3f} M control cycles per second "
            f"({cycles} cycles; target ≥ 1 M).", ""]


def ik_numpy(m: rps3.Machine, q: np.ndarray) -> np.ndarray:
    """The thesis's inverse kinematics (2.5)–(2.6) vectorized in NumPy:
    rotation matrices by broadcasting, one einsum, norm."""
    al, be = q[:, 1], q[:, 2]
    ca, sa, cb, sb = np.cos(al), np.sin(al), np.cos(be), np.sin(be)
    zero = np.zeros_like(al)
    rot = np.stack([np.stack([cb, sb * sa, sb * ca], -1), np.stack([zero, ca, -sa], -1),
                    np.stack([-sb, cb * sa, cb * ca], -1)], -2)  # R_y(beta) R_x(alpha)
    centre = np.stack([zero, zero, q[:, 0]], -1)
    legs = np.einsum("nij,kj->nki", rot, m.platform_joints) + centre[:, None, :] - m.base_joints[None]
    return np.linalg.norm(legs, axis=2)


def ik_vs_numpy() -> list:
    m = rps3.Machine.thesis()
    rng = np.random.default_rng(0)
    n = 100_000
    q = np.column_stack([rng.uniform(0.25, 0.30, n), rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n)])
    assert np.allclose(ik_numpy(m, q), m.inverse_kinematics(q, check=False), rtol=0, atol=1e-12)
    tn = _median(lambda: ik_numpy(m, q))
    tr = _median(lambda: m.inverse_kinematics(q, check=False))
    return ["## vectorized inverse kinematics", "",
            f"{n:,} poses, `Machine.inverse_kinematics(q, check=False)` against the same formula in NumPy "
            "(`benches/sweep.py: ik_numpy`: broadcast rotation matrices, one `einsum`, `norm`), medians of 9, "
            "one process.", "",
            "| implementation | time | per pose | ratio |", "|---|---|---|---|",
            f"| NumPy | {tn * 1e3:.2f} ms | {tn / n * 1e9:.0f} ns | 1 |",
            f"| rps3 | {tr * 1e3:.2f} ms | {tr / n * 1e9:.0f} ns | {tn / tr:.1f}× faster (target ≥ 10×) |", ""]


if __name__ == "__main__":
    sys.exit(main())
