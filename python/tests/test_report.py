import json
import os
import subprocess
import sys

import numpy as np
import pytest

import rps3
import rps3.rig
from rps3.cli import main
from rps3.report import run_report


def test_report_writes_every_promised_file(tmp_path):
    out = tmp_path / "study"
    lines = []
    tables = run_report(str(out), progress=lines.append)
    assert lines, "prints progress"
    assert (out / "report.md").exists() and (out / "tables.json").exists()
    data = json.loads((out / "tables.json").read_text())
    for key in ("2.2", "3.2", "3.4", "3.6", "3.8", "3.10"):
        assert key in data, key
    for key in ("3.2", "3.4", "3.6"):
        assert {"ccs", "ccpm"} <= set(data[key])
        assert data[key]["ccpm"]["contour_ab"] < data[key]["ccs"]["contour_ab"]
        assert {"tracking_z", "tracking_ab", "contour_z", "contour_ab", "leg_position", "leg_contour"} <= set(data[key]["ccs"])
    for key in ("3.8", "3.10"):
        assert {"fc_ccs", "fc_ccpm"} <= set(data[key])
    text = (out / "report.md").read_text()
    # The report speaks of the machine and the runs, not of how rps3 was made.
    from test_release import development_words

    assert not development_words(text), development_words(text)
    for key in ("2.2", "3.2", "3.4", "3.6", "3.8", "3.10", "4.6", "4.13", "Fig. 2.22", "Hybrid"):
        assert key in text
    assert "infeasible" in text
    figures = os.listdir(out / "figures")
    assert "fig_2_22_workspace.png" in figures and any(f.endswith("_path.png") for f in figures)
    assert len(os.listdir(out / "mcap")) >= 20
    assert tables["3.2"]["ccs"]["gains"]["table"] == "3.1"
    # Chapter 4 is the rig model's prediction, found by table, row and column.
    for key in ("4.8", "4.9", "4.10", "4.12", "4.13"):
        assert {"ccs", "ccpm"} <= set(data[key]) and "tracking_ab" in data[key]["ccpm"]
    # One chapter 4: the Rust study's runs (Table::T4_* on the shipped machine) give the report's numbers.
    shipped = rps3.rig.machine()
    thesis_units = ("tracking_z", "contour_z", "leg_", "path_distance_z")
    for key in ("4.6", "4.7", "4.8", "4.9", "4.10", "4.12", "4.13"):
        for c in rps3._rps3._thesis_tables()[[t["key"] for t in rps3._rps3._thesis_tables()].index(key)]["controllers"]:
            rust = rps3._rps3._table_run(key, c, shipped)
            for col in ("tracking_z", "tracking_ab", "contour_ab", "leg_position", "path_distance_ab"):
                scale = 1e3 if col.startswith(thesis_units) else 1.0
                assert data[key][c][col] == pytest.approx(rust[col] * scale, rel=1e-12), (key, c, col)
    # The rig model's open loop is a lag, independently of the code: the card
    # spreads each target over the next command period (a ramp then lags by
    # one period), each drive adds its delay τ and, as a second-order loop
    # on a ramp, 2ζ/ω. The open-loop leg IAE over the leg's mean speed is
    # that sum on the straight line and on trajectory 2, leg by leg.
    card = shipped.rig
    expected = card["command_period"] + np.array(card["delay"]) + 2 * np.array(card["damping"]) / np.array(card["frequency"])
    for key in ("4.6", "4.7"):
        traj = rps3.trajectory(next(t for t in rps3._rps3._thesis_tables() if t["key"] == key)["trajectory"])
        t = traj.times(rps3.rig.DT)
        legs = np.asarray(shipped.inverse_kinematics(traj.sample(t).q))
        speed = np.mean(np.abs(np.diff(legs, axis=0)), axis=0) / rps3.rig.DT
        lag = np.array([data[key]["open_loop"][f"leg{i}"] for i in (1, 2, 3)]) * 1e-3 / speed
        np.testing.assert_allclose(lag, expected, rtol=0.05, err_msg=key)
    rig = data["rig_model"]
    assert len(rig["cells"]) == 54 and rig["score"]["direction"]["pairs"] == 20
    cell = next(c for c in rig["cells"] if (c["table"], c["row"], c["column"]) == ("4.8", "ccs", "tracking_ab"))
    assert cell["model"] == pytest.approx(data["4.8"]["ccs"]["tracking_ab"], rel=1e-12)
    # The rig's CCPM row is the thesis's CCPM run (what the rig ran), found in the same table.
    cell = next(c for c in rig["cells"] if (c["table"], c["row"], c["column"]) == ("4.9", "ccpm", "leg_position"))
    assert cell["controller"] == rig["ccpm_row"] == "ccpm_thesis"
    assert cell["model"] == pytest.approx(data["4.9"]["ccpm_thesis"]["leg_position"], rel=1e-12)
    assert len(rig["other_ccpm"]) == 20 and len(rig["structures"]) >= 5 and len(rig["fit_starts"]) == 3
    assert "rig_prediction.png" in figures
    assert "The rig model" in text
    # Calibration: the table's cells are the study's numbers, and planned
    # poses calibrate the tool point below a tenth of the drawing's error.
    cal = data["calibration"]
    assert "calibration.png" in figures and "Kinematic calibration" in text
    med = lambda k: sorted(cal[k])[len(cal[k]) // 2]  # noqa: E731
    assert f"| calibrated, planned poses | {med('planned_rms') * 1e6:.2f}" in text
    assert med("planned_rms") < med("nominal_rms") / 10 and max(cal["planned_failed"]) == 0.0
    # The planner: short blocks at the programmed feed take the programmed
    # time within the allowance (1 % and a jerk-limited start and stop) and
    # keep every limit, jerk included; limit-bound, no faster than the
    # time-optimal bound; single moves within 5 % of ruckig's optimum.
    plan = data["planner"]
    assert "planner_limits.png" in figures
    for key in ("0.1", "0.05", "0.01"):
        assert plan[key]["programmed"] <= plan[key]["planned"] <= plan[key]["allowed"]
        assert max(v for k, v in plan[key].items() if k.startswith(("pose_", "legs_"))) <= 1.0 + 1e-6
        assert f"| {key} | {plan[key]['blocks']} | {plan[key]['planned']:.3f} |" in text
    for key, row in plan["limit_bound"].items():
        assert row["planned"] >= row["toppra"] * (1 - 2e-3), key
        if key.endswith("jerk-limited"):
            assert max(row["pose_jerk"], row["legs_jerk"]) <= 1.0 + 1e-6, key
        else:
            # Without the jerk limit the look-ahead is within 10 % of the jerk-free bound.
            assert row["ratio"] <= 1.10, key
    assert all(0.99 <= r["ratio"] <= 1.05 for r in plan["single_moves"].values())
    # In the loop: the table's cells are the closed-loop study's, and the
    # calibrated controller cuts the built machine's contour near its own model's.
    loop = data["calibration_closed_loop"]
    assert "calibration_closed_loop.png" in figures
    lmed = lambda k: float(np.median(loop[k]))  # noqa: E731
    assert f"| CCPM | calibrated | {lmed('ccpm_calibrated_z') * 1e6:.2f} ({max(loop['ccpm_calibrated_z']) * 1e6:.2f})" in text
    for law in ("ccs", "ccpm"):
        assert lmed(f"{law}_calibrated_tool") < lmed(f"{law}_nominal_tool") / 10
        assert lmed(f"{law}_calibrated_tool") < 1.5 * lmed(f"{law}_known_tool")
    # How firmly it stands: every unsized effect at every value tried, and the pairs every variant misses
    # among those the identified model misses.
    firm = rig["robustness"]
    assert len(firm["effects"]) == sum(len(v) for _, _, v in rps3.rig.EFFECTS)
    assert set(firm["missed_always"]) <= set(firm["missed"]) and "How firmly the prediction stands" in text


def test_cli_simulate_and_workspace(tmp_path, capsys):
    png = tmp_path / "e.png"
    assert main(["simulate", "--trajectory", "trajectory2", "--controller", "ccpm", "--out", str(png)]) == 0
    assert png.exists() and "contour_ab" in capsys.readouterr().out
    assert main(["workspace", "--n", "5"]) == 0
    assert "z range" in capsys.readouterr().out


def test_cli_report_refuses_an_unwritable_folder(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["report", "--out", str(blocker / "sub")]) == 2


def test_console_script_is_installed():
    r = subprocess.run([sys.executable, "-m", "rps3.cli", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "report" in r.stdout
