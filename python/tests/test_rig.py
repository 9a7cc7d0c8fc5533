"""The rig drive model from Python (plant='rig'): the machine file's [rig]
group, the card's quantization and saturation seen in a run, the numbers in
the shipped file reproduced by the identification script, and the pure-lag
baseline's arithmetic. (Its agreement with the thesis is the report's job.)"""

import numpy as np
import pytest

import rps3
from rps3 import rig


def test_plant_rig_needs_a_rig_and_refuses_bad_files(tmp_path):
    with pytest.raises(rps3.Rps3Error, match="rig"):
        rps3.simulate("trajectory2", "open_loop", plant="rig")
    with pytest.raises(rps3.Rps3Error, match="plant"):
        rps3.simulate("trajectory2", "fc_ccs", plant="rig", machine=rig.machine())
    text = open(rps3.THESIS_MACHINE_FILE).read()
    for old, new, key in (("damping = [", "damping = [-0.5, ", "rig.damping"),
                          ("pulse = 1e-6", "pulse = 0.0", "rig.pulse"),
                          ("substep = 0.001", "substep = 0.001\nspeed = 3", "rig.speed")):
        p = tmp_path / "bad.toml"
        p.write_text(text.replace(old, new, 1))
        with pytest.raises(rps3.Rps3Error, match=key):
            rps3.Machine.from_file(p)


def test_a_rig_run_moves_the_legs_in_whole_pulses_read_in_whole_micrometres():
    m = rig.machine()
    run = rps3.simulate("trajectory2", "ccpm", dt=rig.DT, machine=m, **rig.OPTIONS)
    assert run.fault is None
    # The command is a leg target in pulses, the scale reads whole µm.
    steps = (run.lengths - run.lengths[0]) * 1e6
    np.testing.assert_allclose(steps, np.round(steps), atol=1e-6)
    # The card takes a new target only every 0.1 s: the commands the legs
    # follow change at those instants; between them the true lengths move
    # smoothly toward the last target.
    assert not run.saturated.any()


def test_a_command_beyond_the_cards_pulse_rate_sets_the_saturation_flag(tmp_path):
    # A card 1000× slower than the thesis's: trajectory 2 needs more than it can send.
    p = tmp_path / "slow.toml"
    p.write_text(open(rps3.THESIS_MACHINE_FILE).read().replace("max_pulse_rate = 2400000.0", "max_pulse_rate = 2400.0"))
    run = rps3.simulate("trajectory2", "open_loop", dt=rig.DT, machine=rps3.Machine.from_file(p), **rig.OPTIONS)
    assert run.saturated.any()
    # Saturated, the legs fall behind the fast card's run.
    fast = rps3.simulate("trajectory2", "open_loop", dt=rig.DT, machine=rig.machine(), **rig.OPTIONS)
    assert np.abs(run.leg_position_error).mean() > 2 * np.abs(fast.leg_position_error).mean()


def test_the_shipped_parameters_are_what_the_identification_finds():
    pytest.importorskip("scipy")
    fit = rig.fit()
    shipped = rig.machine().rig
    np.testing.assert_allclose(fit.delay, shipped["delay"], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(fit.frequency, shipped["frequency"], rtol=1e-6)
    np.testing.assert_allclose(fit.damping, shipped["damping"], rtol=1e-6)
    # The fit meets its main data: trajectory 2's open-loop leg IAEs within 15 %.
    legs = [model / measured for what, measured, model in fit.table if what.startswith("Table 4.2")]
    assert all(0.85 < r < 1.15 for r in legs), legs


def test_pure_lag_is_the_reference_shifted_by_its_lag():
    m = rps3.Machine.thesis()
    lag = rig._lagged(rps3.trajectory("line"), m)
    # The line is z = 255 + 0.5 t² mm: lagging 0.1 s the z error is ż·0.1 − 0.005 on average.
    t = np.arange(0.0, 7.0 + 1e-9, rig.DT)
    z = 0.5 * t ** 2
    expect = np.mean(np.abs(z - 0.5 * np.maximum(t - 0.1, 0) ** 2))
    assert lag["tracking_z"] == pytest.approx(expect, rel=1e-6)
    assert lag["contour_ab"] == 0.0


def test_score_counts_shares_and_directions():
    cells = [rig.Cell("4.8", "ccs", c, 1.0, 1.2, 1.0) for c in rig.CONTOUR_COLUMNS]
    cells += [rig.Cell("4.8", "ccpm", c, 0.5, 0.9, 1.0) for c in rig.CONTOUR_COLUMNS]
    for key in list(rig.CONTOUR_TABLES)[1:]:
        cells += [rig.Cell(key, r, c, 1.0, 3.0, 1.0) for r in ("ccs", "ccpm") for c in rig.CONTOUR_COLUMNS]
    sc = rig.score(cells)
    assert sc["cells"] == 40
    assert sc["model"]["within_1_5"] == pytest.approx(4 / 40)
    assert sc["model"]["within_2"] == pytest.approx(8 / 40)
    assert sc["direction"] == {"pairs": 20, "model": 4, "pure_lag": 0}


def test_the_rigs_ccpm_row_is_predicted_by_the_algorithm_the_rig_ran():
    p = rig.predict()
    rows = {(c.table, c.row): c.controller for c in p["cells"] if c.table in rig.CONTOUR_TABLES}
    assert {v for (t, r), v in rows.items() if r == "ccpm"} == {rig.RIG_CCPM} == {"ccpm_thesis"}
    assert {v for (t, r), v in rows.items() if r == "ccs"} == {"ccs"}
    assert len(p["cells"]) == 54
    # This project's CCPM fills the same cells, kept apart.
    assert {c.controller for c in p["other_ccpm"]} == {"ccpm"}
    assert {(c.table, c.column) for c in p["other_ccpm"]} == {(t, c) for t in rig.CONTOUR_TABLES for c in rig.CONTOUR_COLUMNS}


def test_feeding_ccpms_target_to_the_card_is_an_option_of_the_rig_plant_only():
    m = rig.machine()
    base = rps3.simulate("trajectory2", "ccpm", dt=rig.DT, machine=m, **rig.OPTIONS)
    fed = rps3.simulate("trajectory2", "ccpm", dt=rig.DT, machine=m, feed_precompensation=True, **rig.OPTIONS)
    # Fed at once, the precompensation's 0.1 s loop oscillates: the contour estimate grows.
    assert fed.iae("thesis")["contour_ab"] > 2 * base.iae("thesis")["contour_ab"]
    with pytest.raises(rps3.Rps3Error, match="feed_precompensation"):
        rps3.simulate("trajectory2", "ccs", dt=rig.DT, machine=m, feed_precompensation=True, **rig.OPTIONS)
    with pytest.raises(rps3.Rps3Error, match="feed_precompensation"):
        rps3.simulate("trajectory2", "ccpm", feed_precompensation=True)


def test_clear_directions_skip_the_pairs_the_rig_does_not_tell_apart():
    cells = []
    for key in rig.CONTOUR_TABLES:
        for col in rig.CONTOUR_COLUMNS:
            # The rig's CCPM 5 % below CCS in z (not told apart), 30 % below elsewhere; the model says lower everywhere.
            m = 0.95 if col == "tracking_z" else 0.7
            cells += [rig.Cell(key, "ccs", col, 1.0, 1.0, 1.0), rig.Cell(key, "ccpm", col, m, 0.9, 1.0)]
    assert rig.score(cells)["direction"] == {"pairs": 20, "model": 20, "pure_lag": 0}
    assert rig.clear_directions(cells) == {"pairs": 15, "model": 15, "pure_lag": 0}


def test_with_card_changes_the_card_and_keeps_the_drives():
    m = rig.machine()
    slow = rig.with_card(m, command_period=0.12)
    assert slow.rig["command_period"] == 0.12
    assert {k: v for k, v in slow.rig.items() if k != "command_period"} == {
        k: v for k, v in m.rig.items() if k != "command_period"}
    # The longer period shows in a run: the open-loop legs lag further behind.
    legs = lambda mm: rig.open_loop(mm, "trajectory2")["legs"]  # noqa: E731
    assert np.all(legs(slow) > 1.1 * legs(m))
    with pytest.raises(ValueError, match="speed"):
        rig.with_card(m, speed=1.0)
    with pytest.raises(ValueError, match="rig"):
        rig.with_card(rps3.Machine.thesis(), command_period=0.1)


def test_closed_loop_effects_leave_the_open_loop_cells_alone():
    base = rig.predict()["cells"]
    late = rig.predict(closed_loop={"delay": 2})["cells"]
    slow = rig.predict(closed_loop={"command_period": 0.12})["cells"]
    for effect in (late, slow):
        for a, b in zip(base, effect):
            assert (a.table, a.row, a.column) == (b.table, b.row, b.column)
            if b.controller == "open_loop":
                assert b.predicted == a.predicted
        # Every closed-loop cell is run anew, and reading later or commanding less often tracks worse.
        closed = [(a, b) for a, b in zip(base, effect) if b.controller != "open_loop"]
        assert len(closed) == 46 and all(b.predicted != a.predicted for a, b in closed)
        assert np.mean([b.predicted > a.predicted for a, b in closed if a.column == "leg_position"]) == 1.0
    with pytest.raises(rps3.Rps3Error, match="speed"):
        rig.predict(closed_loop={"speed": 1.0})


def test_calibration_equivalent_models_meet_the_calibration_data_and_the_identified_one_is_among_them():
    shipped = rig.machine().rig
    fitted = np.array(list(shipped["delay"]) + list(shipped["frequency"]) + list(shipped["damping"]))
    assert rig.calibration_equivalent(fitted)
    # Drives ten times slower lag far more than the rig did on trajectory 2.
    slow = fitted.copy()
    slow[3:6] /= 10
    assert not rig.calibration_equivalent(slow)
    models = rig.equivalent_models(n=150, seed=3)
    assert models, "no calibration-equivalent model among 150 draws"
    for p in models:
        r = rig.residuals(p)
        assert np.max(np.abs(r[:5])) <= rig.EQUIVALENT_TOLERANCE
        lo, hi = rig.EQUIVALENT_BOX["frequency"]
        assert np.all((p[3:6] >= lo) & (p[3:6] <= hi))
    # The same seed draws the same models.
    assert all(np.array_equal(a, b) for a, b in zip(models, rig.equivalent_models(n=150, seed=3)))


def test_missed_pairs_are_the_pairs_the_direction_count_does_not_count():
    p = rig.predict()
    missed = rig.missed_pairs(p["cells"])
    d = rig.score(p["cells"])["direction"]
    assert len(missed) == d["pairs"] - d["model"]
    assert all(m.split("/")[0] in rig.CONTOUR_TABLES and m.split("/")[1] in rig.CONTOUR_COLUMNS for m in missed)


def test_cli_robustness_prints_the_variants_and_the_pairs_they_all_miss(capsys):
    from rps3.cli import main

    assert main(["rig", "robustness", "--draws", "40", "--seed", "3"]) == 0
    out = capsys.readouterr().out
    assert "of 40 drawn parameter sets are calibration-equivalent" in out
    assert "command_period = 0.11" in out and "missed by every variant" in out


def test_a_bad_reading_parameter_set_or_ccpm_row_is_refused_by_name():
    with pytest.raises(rps3.ArgumentError, match="reading"):
        rig.machine(np.ones(9), reading="pulses")
    with pytest.raises(rps3.ArgumentError, match="params"):
        rig.machine(np.ones(8))
    with pytest.raises(rps3.ArgumentError, match="ccpm_row"):
        rig.predict(ccpm_row="pid")
    with pytest.raises(rps3.ArgumentError, match="no cells"):
        rig.score([])
