"""rps3 tune and rps3 robustness (issue 14, items 3 and 4): Optuna over the
true contour IAE with a tracking constraint, locally and on a real Dask
LocalCluster (DaskStorage), and the robustness maps."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import rps3
from rps3 import robustness, tune

pytest.importorskip("optuna")


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "rps3", *args], capture_output=True, text=True, timeout=600)


def test_tuned_gains_load_into_simulate_and_meet_the_constraint(tmp_path):
    r = tune.tune("trajectory2", "ccpm", trials=12, out=str(tmp_path), workers=2)
    with open(tmp_path / "best_gains.json") as f:
        gains = json.load(f)
    # Judged again, independently of the tuner's own bookkeeping.
    iae = rps3.simulate("trajectory2", "ccpm", gains=gains).iae()
    assert tune.objective(iae) == r.value
    assert tune.tracking(iae) <= r.max_tracking
    assert r.max_tracking == pytest.approx(1.05 * r.preset_tracking)
    preset_iae = rps3.simulate("trajectory2", "ccpm").iae()
    assert r.preset_value == tune.objective(preset_iae)
    lines = (tmp_path / "history.csv").read_text().strip().splitlines()
    assert len(lines) == 13 and lines[0].startswith("trial,value,tracking,feasible")
    # The history's best feasible trial is the result (the file and the result agree).
    rows = [dict(zip(lines[0].split(","), line.split(","))) for line in lines[1:]]
    feasible = [float(row["value"]) for row in rows if row["feasible"] in ("1", "True", "true")]
    assert min(feasible) == pytest.approx(r.value, rel=1e-12)
    assert (tmp_path / "tune.png").stat().st_size > 1000


def test_robust_tuning_takes_the_worst_tracking_over_the_plants():
    r = tune.tune("trajectory2", "ccs", trials=4, robust=3, workers=2)
    plant_set = tune.plants("ccs", 3, 0)
    runs = [rps3.simulate("trajectory2", "ccs", gains=r.gains, **p).iae() for p in plant_set]
    assert r.value == pytest.approx(np.mean([tune.objective(i) for i in runs]), rel=1e-12)
    assert r.tracking == max(tune.tracking(i) for i in runs)


def test_cli_tune_and_robustness_on_a_local_cluster(cluster, tmp_path):
    address = cluster.scheduler.address
    r = _cli("tune", "--trajectory", "trajectory2", "--controller", "ccpm", "--trials", "8", "--robust", "2",
             "--scheduler", address, "--out", str(tmp_path / "tune"), "--quiet")
    assert r.returncode == 0, r.stderr
    assert "true contour IAE at the tool" in r.stdout
    assert json.loads((tmp_path / "tune" / "best_gains.json").read_text())["kp"] > 0
    r = _cli("robustness", "--trajectory", "trajectory2", "--controller", "fc_ccpm", "--samples", "6", "--grid", "3",
             "--scheduler", address, "--out", str(tmp_path / "rob"))
    assert r.returncode == 0, r.stderr
    s = json.loads((tmp_path / "rob" / "summary.json").read_text())
    assert s["samples"] == 6 and 0 <= s["bounded"] <= 1 and s["map_gains"] == ["kv", "kp"]
    assert {"monte_carlo.csv", "gain_map.json", "robustness.png"} <= set(os.listdir(tmp_path / "rob"))


def test_cli_unreachable_scheduler_is_a_one_line_error(tmp_path):
    r = _cli("tune", "--trials", "2", "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path))
    assert r.returncode == 2 and "Traceback" not in r.stderr and "127.0.0.1:9" in r.stderr


def test_gain_map_cells_are_the_ratio_to_the_preset_run():
    gm = robustness.gain_map("trajectory2", "ccs", n=3, span=16)
    a, b = gm["gains"]
    clean = rps3.simulate("trajectory2", "ccs").iae()["path_distance_ab"]
    i, j = 0, 2
    run = rps3.simulate("trajectory2", "ccs", gains={a: gm[a][i], b: gm[b][j]})
    expected = run.iae()["path_distance_ab"] / clean if run.fault is None else math.inf
    assert gm["ratio"][i, j] == expected
    assert gm["ratio"][1, 1] == pytest.approx(1.0)  # the middle cell is the preset


def test_monte_carlo_draws_are_judged_like_the_margins():
    draws = robustness.monte_carlo("trajectory2", "ccpm", samples=5, seed=3)
    clean = rps3.simulate("trajectory2", "ccpm").iae()["path_distance_ab"]
    d = draws[0]
    kw = {k: d[k] for k in ("noise_std", "seed", "delay", "leg_slowdown")}
    run = rps3.simulate("trajectory2", "ccpm", **kw)
    assert d["bounded"] == (run.fault is None)
    if run.metric_cycles:
        assert d["path_distance_ab"] == run.iae()["path_distance_ab"]
        assert d["ratio"] == pytest.approx(d["path_distance_ab"] / clean)
