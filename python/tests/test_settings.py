"""One set of names for every front end: Python keywords, scenario files and
the command line give the same typed settings and bit-identical runs;
unknown names are refused with the closest known one; a user trajectory
needs gains or a named preset; every run carries its scenario."""

import json

import numpy as np
import pytest

import rps3
from rps3 import cli
from rps3.simulation import Scenario

KWARGS = dict(dt=0.005, quantization=1e-6, noise_std=2e-7, seed=3, delay=1, gains={"contour_kp": 900.0})


def _same_runs(a, b):
    for name, x in a.arrays().items():
        y = b.arrays()[name]
        assert x.shape == y.shape and np.array_equal(x, y), name


def test_keywords_a_file_and_the_command_line_give_bit_identical_runs(tmp_path):
    by_keywords = Scenario("trajectory4", "ccpm", **KWARGS)
    # A scenario file written from it, and read back.
    path = tmp_path / "run.toml"
    by_keywords.to_file(path)
    text = path.read_text()
    assert text.startswith("format = 1") or "format = 1" in text
    assert 'trajectory = "trajectory4"' in text and "contour_kp = 900.0" in text
    by_file = Scenario.from_file(path)
    assert by_file == by_keywords
    # The command line: the same settings as --set assignments and flags,
    # the scenario it ran saved and read back.
    saved = tmp_path / "cli.toml"
    argv = ["simulate", "--trajectory", "trajectory4", "--controller", "ccpm", "--dt", "0.005",
            "--set", "quantization=1e-6", "--set", "noise_std=2e-7", "--set", "seed=3", "--set", "delay=1",
            "--set", "gains.contour_kp=900", "--save-scenario", str(saved)]
    assert cli.main(argv) == 0
    by_cli = Scenario.from_file(saved)
    assert by_cli == by_keywords
    # And a file given to the command line with --set over it.
    over = tmp_path / "over.toml"
    assert cli.main(["simulate", "--scenario", str(path), "--set", "seed=4", "--save-scenario", str(over)]) == 0
    assert Scenario.from_file(over) == by_keywords.replace(seed=4)
    reference = by_keywords.run()
    for s in (by_file, by_cli):
        _same_runs(s.run(), reference)


def test_settings_are_parsed_once_and_kept_typed():
    s = Scenario("trajectory2", "ccpm", quantization=np.float64(1e-6), seed=np.int64(3), leg_slowdown=np.array([1, 2, 1]))
    assert s.settings() == {"controller": "ccpm", "dt": 0.01, "quantization": 1e-6, "seed": 3,
                            "leg_slowdown": [1.0, 2.0, 1.0]}
    assert "quantization" in Scenario.names() and "kp" in Scenario.gain_names()
    # simulate's arguments are settings too, by the same names.
    import inspect

    args = set(inspect.signature(rps3.simulate).parameters) - {"options", "machine", "true_machine", "trajectory"}
    assert args <= set(Scenario.names())
    r = s.replace(seed=5, quantization=None)
    assert r.settings()["seed"] == 5 and "quantization" not in r.settings()
    assert s.settings()["seed"] == 3, "replace leaves the original as it was"


def test_unknown_names_come_with_the_closest_known_one():
    with pytest.raises(rps3.UnknownOptionError, match="did you mean 'quantization'"):
        Scenario("trajectory2", "ccpm", quantisation=1e-6)
    with pytest.raises(rps3.UnknownOptionError, match="did you mean 'contour_kp'"):
        Scenario("trajectory2", "ccpm", gains={"contour_kpp": 1.0})
    with pytest.raises(rps3.ArgumentError, match="did you mean 'leg_euler'"):
        Scenario("trajectory2", "ccpm", precompensation="leg_eular")
    with pytest.raises(TypeError, match="quantization"):
        Scenario("trajectory2", "ccpm", quantization="fine")


def test_settings_do_not_depend_on_the_order_they_are_given_in():
    a = Scenario("trajectory2", "ccpm", read_period=0.02, dt=0.002)
    b = Scenario("trajectory2", "ccpm", dt=0.002, read_period=0.02)
    assert a == b
    _same_runs(a.run(), b.run())
    slow = Scenario("trajectory2", "ccpm", leg_slowdown=[1, 2, 1], plant="arx")
    fast = Scenario("trajectory2", "ccpm", plant="arx")
    assert not np.array_equal(slow.run().lengths_true, fast.run().lengths_true), "the slowdown is kept"


def test_a_user_trajectory_needs_gains_or_a_named_preset(tmp_path):
    t2 = rps3.trajectory("trajectory2")
    ts = t2.times(0.01)
    smp = t2.sample(ts)
    user = rps3.Trajectory.from_samples(ts, smp.q, smp.qd, smp.qdd, name="user")
    with pytest.raises(rps3.ArgumentError, match="gains=.*preset="):
        rps3.simulate(user, "ccpm")
    with pytest.raises(rps3.ArgumentError, match="no table"):
        rps3.preset(user, "ccpm")
    run = rps3.simulate(user, "ccpm", preset="trajectory2")
    assert run.gains["table"] == rps3.preset("trajectory2", "ccpm")["table"]
    thesis = rps3.simulate("trajectory2", "ccpm")
    assert abs(run.iae()["contour_ab"] - thesis.iae()["contour_ab"]) < 1e-3 * thesis.iae()["contour_ab"]
    given = rps3.simulate(user, "pid", gains={"kp": 5e4})
    assert given.gains["table"] == "given" and given.gains["ki"] == 0.0 and given.gains["kp"] == 5e4


def test_every_run_carries_its_scenario_into_its_log(tmp_path):
    log = tmp_path / "run.mcap"
    s = Scenario("trajectory2", "ccs", quantization=1e-6, mcap=str(log))
    run = s.run()
    assert run.scenario is s and run.scenario.settings()["quantization"] == 1e-6
    from mcap.reader import make_reader

    with open(log, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    stored = [json.loads(v) for m in meta.values() for k, v in m.items() if k in ("run", "run_json")]
    if not stored:
        stored = [json.loads(v) for m in meta.values() for v in m.values() if v.startswith("{")]
    assert any(d.get("scenario", {}).get("quantization") == 1e-6 for d in stored), meta


def test_a_machine_gains_and_loses_its_drive_chain_by_the_file_s_names():
    import rps3.rig

    shipped = rps3.rig.machine()
    bare = rps3.Machine.thesis()
    assert bare.rig is None
    with pytest.raises(rps3.ArgumentError, match=r"\[rig\]"):
        rps3.simulate("trajectory2", "ccpm", machine=bare, plant="rig")
    rigged = bare.with_rig(shipped.rig)
    # The shipped file's machine, but for its velocity drives.
    assert rigged.rig == shipped.rig
    assert rigged.parameters() == {**shipped.parameters(), "velocity_drive": None}
    _same_runs(rps3.simulate("trajectory2", "ccs", machine=rigged, plant="rig"),
               rps3.simulate("trajectory2", "ccs", machine=shipped, plant="rig"))
    slow = shipped.with_rig({"command_period": 0.2})
    assert slow.rig["command_period"] == 0.2 and slow.rig["delay"] == shipped.rig["delay"]
    assert shipped.with_rig(None).rig is None
    with pytest.raises(rps3.ArgumentError, match="rig.typo"):
        shipped.with_rig({"typo": 1.0})
    with pytest.raises(rps3.ArgumentError, match="rig"):
        bare.with_rig({"command_period": 0.1})
    np.testing.assert_allclose(bare.home_pose(), [0.5 * sum(bare.z_range), 0.0, 0.0])


def test_path_metrics_off_leaves_the_run_as_it_was_without_its_truth_metric(tmp_path):
    on = rps3.simulate("trajectory4", "ccpm", dt=0.005, quantization=1e-6)
    off = rps3.simulate("trajectory4", "ccpm", dt=0.005, quantization=1e-6, path_metrics=False,
                        mcap=tmp_path / "off.mcap")
    # The metric observes the run: the control is bit-identical without it.
    for name, x in off.arrays().items():
        assert np.array_equal(x, on.arrays()[name]), name
    assert off.path_distance is None and off.pose_true is None and off.pose_true_valid is None
    assert "path_distance_ab" not in off.iae() and "path_distance_z_max" not in off.iae("thesis")
    assert {k: v for k, v in on.iae().items() if not k.startswith("path_")} == off.iae()
    with pytest.raises(rps3.Rps3Error, match="path_metrics"):
        off.tool_points()
    rows = rps3.sweep([dict(trajectory="trajectory4", controller="ccpm", dt=0.005, path_metrics=flag)
                       for flag in (True, False)])
    assert "path_distance_ab" in rows[0].iae and "path_distance_ab" not in rows[1].iae


def test_zero_quantization_is_the_ideal_sensor_and_a_negative_one_is_refused():
    ideal = rps3.simulate("trajectory2", "ccpm", dt=0.01)
    for q in (0, 0.0, None):
        run = rps3.simulate("trajectory2", "ccpm", dt=0.01, quantization=q)
        np.testing.assert_array_equal(run.lengths, ideal.lengths)
        np.testing.assert_array_equal(run.command, ideal.command)
    quantized = rps3.simulate("trajectory2", "ccpm", dt=0.01, quantization=1e-5)
    assert np.abs(quantized.lengths - ideal.lengths).max() > 1e-7  # the scale's steps are visible
    rows = rps3.sweep([dict(trajectory="trajectory2", controller="ccpm", quantization=q) for q in (0, 1e-6)])
    assert all(r.error is None for r in rows)
    with pytest.raises(rps3.ArgumentError, match="quantization"):
        rps3.simulate("trajectory2", "ccpm", quantization=-1e-6)
