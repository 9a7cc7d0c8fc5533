"""Bad input never crashes, hangs or lies (issue 16): one test group per
class of failure — bounded resources, interruptible work, finite-or-error
results, exception types, options that do not apply, round trips, output
files, metrics of faulted runs, CLI errors, the tool contour error's cost.

Each group failed on main before the fix (the docstrings say how)."""

import _thread
import json
import os
import resource
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader

import rps3

M = rps3.Machine.thesis()
P = np.array([[0.27, 0.0, 0.0], [0.28, 0.05, 0.0], [0.27, 0.0, 0.05]])


@pytest.fixture
def restore_limits():
    saved = {k: getattr(rps3.limits, k) for k in ("max_cycles", "max_samples", "max_grid_points")}
    yield rps3.limits
    for k, v in saved.items():
        setattr(rps3.limits, k, v)


def _valid_mcap(path):
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        assert reader.get_summary() is not None
        return sum(1 for _ in reader.iter_messages())


def _no_temp_files(directory):
    return [n for n in os.listdir(directory) if n.endswith(".tmp")]


# -- bounded resources (was: the interpreter aborted allocating 80 GB, 21 GB, 52 GiB) -------------


def test_workspace_grid_beyond_the_limit_is_refused_before_work():
    with pytest.raises(rps3.ResourceLimitError, match="max_grid_points"):
        M.workspace(np.zeros(100_000), np.zeros(100_000))


def test_simulation_beyond_max_cycles_is_refused(restore_limits):
    long = rps3.Trajectory.from_waypoints(P, 2e-6)  # ~5000 s
    assert 1e3 < long.duration < 1e6
    with pytest.raises(rps3.ResourceLimitError, match="max_cycles"):
        rps3.simulate(long, "ccpm", dt=1e-4, preset="trajectory2")
    # The limit is the user's to raise or lower.
    restore_limits.max_cycles = 100
    with pytest.raises(rps3.ResourceLimitError, match="max_cycles = 100"):
        rps3.simulate("trajectory2", "ccpm")
    with pytest.raises(TypeError):
        restore_limits.max_cycles = -1
    with pytest.raises(AttributeError):
        restore_limits.max_memory = 1


def test_limits_are_checked_against_available_memory(monkeypatch):
    import rps3._limits as lim

    monkeypatch.setattr(lim, "available_memory", lambda: 1_000_000)  # 1 MB
    with pytest.raises(rps3.ResourceLimitError, match="memory available"):
        rps3.simulate("trajectory2", "ccpm", dt=1e-3)
    with pytest.raises(rps3.ResourceLimitError, match="memory available"):
        rps3.trajectory("trajectory2").times(1e-5)


def test_sample_counts_beyond_the_limit_are_refused():
    t = rps3.trajectory("trajectory2")
    for dt in (1e-9, 5e-324):
        with pytest.raises(rps3.ResourceLimitError, match="max_samples"):
            t.times(dt)
    with pytest.raises(rps3.ResourceLimitError, match="max_samples"):
        t.check(dt=1e-10)
    with pytest.raises(rps3.ResourceLimitError, match="max_samples"):
        rps3.Trajectory.from_gcode("G1 Z271 F0.001", sample_period=1e-5)  # 600 s at 10 µs


# -- interruptible work (was: hangs Ctrl-C could not stop) -------------------------------------------


def _interrupted(call, after=0.3):
    timer = threading.Timer(after, _thread.interrupt_main)
    timer.start()
    t0 = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
    return time.monotonic() - t0


def test_an_interrupt_stops_a_long_simulation():
    # ~20 s uninterrupted (10 000 RK4 steps, ~30 ms, per period). Signals are
    # looked at every cycle: it stops within a cycle or two of the interrupt
    # (it looked every 256 cycles, ~8 s, before).
    elapsed = _interrupted(lambda: rps3.simulate("trajectory2", "fc", max_step=1e-6))
    assert elapsed < 3


def test_an_interrupt_stops_a_long_check(restore_limits):
    restore_limits.max_samples = 10**12
    elapsed = _interrupted(lambda: rps3.trajectory("trajectory2").check(dt=1e-9))  # 7e9 samples
    assert elapsed < 10


def test_an_interrupted_run_leaves_a_valid_log(tmp_path):
    path = tmp_path / "run.mcap"
    _interrupted(lambda: rps3.simulate("trajectory2", "fc", max_step=1e-6, mcap=str(path)), after=0.5)
    assert _valid_mcap(path) > 0
    assert not _no_temp_files(tmp_path)


def test_integrator_steps_per_period_are_bounded():
    with pytest.raises(rps3.ArgumentError, match="max_step"):
        rps3.Scenario("trajectory2", "fc", max_step=1e-300)


# -- finite or error (was: inf, NaN, zeros, α + 2π) ---------------------------------------------------

finite_or_huge = st.floats(allow_nan=False, allow_infinity=False, width=64)
triple = st.tuples(finite_or_huge, finite_or_huge, finite_or_huge)


def _finite_or_rps3_error(call):
    try:
        out = call()
    except rps3.Rps3Error:
        return
    if isinstance(out, rps3.ForwardSolution):
        out = (out.pose, out.residual)
    if isinstance(out, dict):
        out = tuple(out.values())
    for value in (out if isinstance(out, tuple) else (out,)):
        assert np.all(np.isfinite(np.asarray(value, dtype=float))), out


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(q=triple, qd=triple, x=triple)
def test_every_machine_call_is_finite_or_an_rps3_error(q, qd, x):
    q, qd, x = np.array(q), np.array(qd), np.array(x)
    _finite_or_rps3_error(lambda: M.inverse_kinematics(q, check=False))
    _finite_or_rps3_error(lambda: M.jacobian(q))
    _finite_or_rps3_error(lambda: M.energy(q, qd))
    _finite_or_rps3_error(lambda: M.forward_dynamics(q, qd, x))
    _finite_or_rps3_error(lambda: M.inverse_dynamics(q, qd, x))
    _finite_or_rps3_error(lambda: M.inverse_dynamics(q, qd, x, method="newton_euler"))
    _finite_or_rps3_error(lambda: M.dynamic_model(q, qd))
    _finite_or_rps3_error(lambda: M.full_pose(q))
    _finite_or_rps3_error(lambda: rps3.Machine.platform_points(np.r_[x, q], qd))
    _finite_or_rps3_error(lambda: M.forward_kinematics(np.abs(x), guess=q, check_stroke=False))


def test_scale_bounds_refuse_the_examples_up_front():
    for call in (lambda: M.energy([0.27, 0, 0], [1e200, 0, 0]),
                 lambda: M.energy([1e300, 0, 0], [0, 0, 0]),
                 lambda: M.forward_dynamics([0.27, 0, 0], [1e200, 0, 0], [0, 0, 0]),
                 lambda: M.forward_dynamics([0.27, 0, 0], [0, 0, 0], [1e308, 1e308, 0]),
                 lambda: M.jacobian([1e200, 0, 0])):
        with pytest.raises(rps3.ArgumentError, match="scale"):
            call()


@settings(max_examples=200, deadline=None)
@given(key=st.sampled_from(["base_radius", "platform_radius", "platform_mass", "upper_mass", "upper_inertia",
                             "lower_mass", "lower_inertia", "lower_com", "upper_com", "gravity"]),
       value=st.one_of(finite_or_huge, st.integers(min_value=-10**500, max_value=10**500)))
def test_machine_parameters_are_finite_or_refused(key, value):
    try:
        m = rps3.Machine(**{key: value})
    except rps3.ArgumentError:
        return
    for v in m.parameters().values():
        if isinstance(v, (int, float, tuple, list)):
            assert np.all(np.isfinite(np.asarray(v, dtype=float))), (key, value, m.parameters())


@settings(max_examples=100, deadline=None)
@given(feed=st.floats(min_value=0, max_value=1e300, exclude_min=True))
def test_waypoint_durations_are_finite_or_refused(feed):
    try:
        t = rps3.Trajectory.from_waypoints(P, feed)
    except rps3.ArgumentError:
        return
    assert 0 < t.duration <= 1e6


def test_forward_kinematics_returns_principal_angles():
    q = np.array([0.27, 0.1, -0.1])
    for shift in (2 * np.pi, -2 * np.pi, 4 * np.pi):
        sol = M.forward_kinematics(M.inverse_kinematics(q), guess=q + [0, shift, shift])
        assert sol.pose == pytest.approx(q, abs=1e-12)


# -- exception types (was: OverflowError, numpy's zero-size error, plain ValueError) ---------------


def test_exception_types_and_names():
    cases = [
        (lambda: M.forward_kinematics([0.25, 0.26, 0.27], max_iter=2**32), rps3.ArgumentError, "max_iter"),
        (lambda: rps3.Machine(base_radius=10**400), rps3.ArgumentError, "base_radius"),
        (lambda: rps3.Machine(stroke=(0.25, 10**400)), rps3.ArgumentError, "stroke"),
        (lambda: rps3.trajectory("trajectory2").times(5e-324), rps3.ResourceLimitError, "max_samples"),
        (lambda: M.inverse_kinematics([1, 2]), rps3.ArgumentError, "q must have shape"),
        (lambda: M.energy(np.zeros((2, 3)), np.zeros((3, 3))), rps3.ArgumentError, "same shape"),
        (lambda: M.inverse_dynamics(P, P, P, method="x"), rps3.ArgumentError, "method"),
        (lambda: rps3.simulate("trajectory2", "xx"), rps3.ArgumentError, "controller"),
        (lambda: rps3.trajectory("nope"), rps3.ArgumentError, "trajectory"),
        (lambda: rps3.simulate("trajectory2", "ccpm", gains={"kp": -1}), rps3.ArgumentError, "kp"),
        (lambda: rps3.simulate("trajectory2", "ccpm", dt=10**400), rps3.ArgumentError, "dt"),
        (lambda: rps3.simulate("trajectory2", "ccpm", quantization=10**400), rps3.ArgumentError, "quantization"),
        (lambda: rps3.Trajectory.from_samples([0, 1], P[:2], name="x").sample(np.nan), rps3.ArgumentError, "t"),
    ]
    for call, kind, text in cases:
        with pytest.raises(kind, match=text):
            call()
    # Every one is still a ValueError; an unknown name is also a TypeError.
    assert issubclass(rps3.ArgumentError, ValueError) and issubclass(rps3.ResourceLimitError, rps3.Rps3Error)
    with pytest.raises(rps3.UnknownOptionError) as e:
        rps3.simulate("trajectory2", "ccpm", record_every=2)
    assert isinstance(e.value, TypeError) and isinstance(e.value, rps3.Rps3Error)


# -- options that do not apply are refused, the ones accepted act --------------------------------------


@pytest.mark.parametrize("controller,option,value", [
    ("ccpm", "drive", "ideal"), ("ccpm", "payload_mass", 1.0), ("ccpm", "payload_inertia", 0.01),
    ("ccpm", "max_step", 1e-3), ("ccpm", "contact_stiffness", 1e3), ("pid", "stop_ramp", 0.1),
    ("fc", "leg_slowdown", [1, 1, 1]), ("fc", "precompensation", "pose"), ("fc", "max_command", 1.0),
    ("ccs", "projection", True), ("pid", "feedforward", False), ("ccpm", "jacobian", "thesis"),
])
def test_options_that_do_not_apply_are_refused_by_name(controller, option, value):
    with pytest.raises(rps3.ArgumentError, match=option):
        rps3.Scenario("trajectory2", controller, **{option: value})


@pytest.mark.parametrize("controller,options", [
    ("ccpm", dict(quantization=1e-5)), ("ccpm", dict(noise_std=1e-6)), ("ccpm", dict(delay=2)),
    ("ccpm", dict(read_period=0.02)), ("ccpm", dict(update_period=0.02)), ("ccpm", dict(leg_slowdown=[1.2, 1.0, 0.8])),
    ("ccpm", dict(max_command=0.1)), ("ccpm", dict(precompensation="leg_euler")), ("ccpm", dict(projection=False)),
    ("ccpm", dict(jacobian="thesis", precompensation="leg_euler")), ("ccs", dict(anti_windup=0.5, max_command=0.05)),
    ("fc_ccpm", dict(drive="motor")), ("fc_ccpm", dict(payload_mass=0.2)), ("fc_ccpm", dict(leg_friction=5.0)),
    ("fc_ccpm", dict(feedforward=False)), ("fc_ccpm", dict(max_force=5.0)), ("fc_ccpm", dict(payload_inertia=0.01)),
])
def test_accepted_options_change_the_run(controller, options):
    base = rps3.simulate("trajectory2", controller).iae()
    changed = rps3.simulate("trajectory2", controller, **options).iae()
    assert changed != base, options


# -- round trips ------------------------------------------------------------------------------------


def test_gains_round_trip():
    p = rps3.preset("trajectory2", "ccpm")
    run = rps3.simulate("trajectory2", "ccpm", gains=p)
    assert rps3.simulate("trajectory2", "ccpm", gains=run.gains).iae() == run.iae()


# -- output files (was: truncated on refusal, invalid JSON, unreadable after a disk error) ---------


def test_a_refused_run_leaves_an_existing_log_as_it_was(tmp_path):
    path = tmp_path / "keep.mcap"
    path.write_bytes(b"precious")
    refusals = [
        dict(trajectory="trajectory3"),  # starts outside the stroke
        dict(truth="bogus"),
        dict(metadata={"x": float("nan")}),
        dict(metadata={"x": object()}),
        dict(quantization=-1),
        dict(max_step=1e-3),  # does not apply to ccpm
    ]
    for kw in refusals:
        traj = kw.pop("trajectory", "trajectory2")
        with pytest.raises(rps3.Rps3Error):
            rps3.simulate(traj, "ccpm", mcap=str(path), **kw)
        assert path.read_bytes() == b"precious", kw
    assert not _no_temp_files(tmp_path)


def test_metadata_is_valid_json_in_the_log(tmp_path):
    path = tmp_path / "m.mcap"
    rps3.simulate("trajectory2", "ccs", mcap=str(path), metadata={"who": "test", "x": 1.5})
    with open(path, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert json.loads(meta["rps3"]["run"])["user"] == {"who": "test", "x": 1.5}


def test_a_faulted_run_writes_a_valid_log_atomically(tmp_path):
    path = tmp_path / "fault.mcap"
    path.write_bytes(b"old")
    run = rps3.simulate("trajectory2", "ccpm", noise_std=0.02, seed=1, mcap=str(path))
    assert run.fault is not None
    assert _valid_mcap(path) > 0
    assert not _no_temp_files(tmp_path)


def test_log_targets_that_are_not_files_are_refused(tmp_path):
    for target in (str(tmp_path), "/dev/full", str(tmp_path / "missing-dir" / "x.mcap")):
        with pytest.raises((rps3.Rps3Error, OSError), match=target.split("/")[-1] or "dir"):
            rps3.simulate("trajectory2", "ccs", mcap=target)
    assert os.path.exists("/dev/full")


_DISK_FULL = r"""
import os, resource, signal, sys
import rps3
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
path = sys.argv[1]
resource.setrlimit(resource.RLIMIT_FSIZE, (int(sys.argv[2]), resource.RLIM_INFINITY))
try:
    rps3.simulate("trajectory2", "ccs", dt=0.001, mcap=path)
except OSError as e:
    print("OSError", e)
    sys.exit(3)
print("no error")
"""


@pytest.mark.parametrize("room", [20_000, 300_000])
def test_a_disk_error_mid_run_names_the_path_and_never_leaves_a_broken_log(tmp_path, room):
    # RLIMIT_FSIZE makes writes past `room` bytes fail (EFBIG), as a full disk would.
    path = tmp_path / "full.mcap"
    path.write_bytes(b"old")
    r = subprocess.run([sys.executable, "-c", _DISK_FULL, str(path), str(room)], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 3, r.stdout + r.stderr
    assert str(path) in r.stdout
    data = path.read_bytes()
    assert data == b"old" or _valid_mcap(path) > 0  # the old file, or a valid log of what ran
    assert not _no_temp_files(tmp_path)


# -- metrics of faulted runs (was: IAE over zero-filled fault records; 0 for a cycle-0 fault) --------


def test_metrics_cover_only_the_cycles_that_ran():
    run = rps3.simulate("trajectory2", "ccpm", noise_std=0.02, seed=1)
    assert run.fault is not None and run.fault["index"] >= 1
    k = run.metric_cycles
    assert k == run.fault["index"]
    iae = run.iae()
    assert all(isinstance(v, float) and np.isfinite(v) for v in iae.values())
    # Independent of the accumulator: the mean over the cycles before the fault.
    assert iae["tracking_z"] == pytest.approx(np.mean(np.abs(run.tracking_error[:k, 0])), rel=1e-12)
    assert iae["leg_position"] == pytest.approx(np.abs(run.leg_position_error[:k]).mean(axis=0).sum(), rel=1e-12)


def test_a_run_that_faults_in_its_first_cycle_has_no_metrics():
    run = rps3.simulate("trajectory2", "ccpm", noise_std=0.05)
    assert run.fault is not None and run.metric_cycles == 0
    with pytest.raises(rps3.Rps3Error, match="no control cycle ran"):
        run.iae()
    with pytest.raises(rps3.Rps3Error, match="no control cycle ran"):
        run.tool_contour_error()


# -- the CLI: one line on stderr, exit 2 (was: tracebacks, exit 1) ------------------------------------


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rps3", *args], capture_output=True, text=True, timeout=300, cwd=cwd)


def test_cli_user_errors_are_one_line_and_exit_2(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    base = ["simulate", "--trajectory", "trajectory2", "--controller", "ccs"]
    cases = [
        base + ["--mcap", str(tmp_path)],
        base + ["--mcap", "/dev/full"],
        base + ["--out", str(tmp_path / "no-such-dir" / "x.png")],
        base + ["--out", str(tmp_path)],
        base + ["--out", str(tmp_path / "figure")],  # no format: was written as figure.png
        ["workspace", "--n", "-1"],
        ["workspace", "--n", "100000"],
        ["simulate", "--gcode", str(tmp_path / "missing.ngc"), "--controller", "ccs"],
    ]
    for args in cases:
        r = _cli(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert "Traceback" not in r.stderr, args
        assert len(r.stderr.strip().splitlines()) <= 3, (args, r.stderr)  # argparse adds its usage line
    assert os.listdir(tmp_path) == ["ro"]


# -- the tool contour error's cost (was O(N²): 4.3 s for 7001 cycles) ---------------------------------


def test_tool_contour_error_is_windowed_and_matches_the_global_search_where_the_path_does_not_cross():
    run = rps3.simulate("trajectory2", "ccpm")
    d = run.tool_contour_error()
    pts = run.tool_points()
    a, b = pts["desired"][:-1], pts["desired"][1:]
    ab = b - a
    p = pts["actual"][:, None, :]
    s = np.clip(np.einsum("nij,ij->ni", p - a[None], ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
    brute = np.linalg.norm(p - (a[None] + s[..., None] * ab[None]), axis=2).min(axis=1)
    assert d == pytest.approx(brute, abs=1e-15)
    # 10 kHz: 70 001 samples — about 400 s for the O(N²) search it replaced;
    # the windowed, box-pruned search takes a fraction of a second.
    fine = rps3.simulate("trajectory2", "ccpm", dt=1e-4)
    d = fine.tool_contour_error()
    assert d.shape == (70_001,) and np.all(np.isfinite(d))
    assert d.max() <= np.linalg.norm(fine.tool_points()["error"], axis=1).max() + 1e-15
