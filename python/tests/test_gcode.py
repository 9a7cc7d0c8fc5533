"""G-code in and out: round trips, feeds, leg-space limits on every sample,
and bad programs raising GcodeError with line and column."""

import math
import os
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import rps3
from rps3.simulation import _distance_to_polyline as polyline_distance

M = rps3.Machine.thesis()
LIMITS = M.motion
TOOL = 0.1


def _distance_to_polyline(points, path):
    """Distance of each point (N, 3) to the polyline `path` (K, 3), in the
    tool-point metric (z, d·alpha, d·beta)."""
    w = np.array([1.0, TOOL, TOOL])
    return polyline_distance(points * w, path * w)


@pytest.mark.parametrize("name", ["trajectory2", "trajectory4", "corner"])
def test_round_trip_lies_within_the_tolerance(name):
    original = rps3.trajectory(name)
    step, tol_mm = 0.05, 0.01
    text = original.to_gcode(step=step, tolerance=tol_mm)
    assert text.count("G1 ") == math.ceil(original.duration / step)
    planned = rps3.Trajectory.from_gcode(text, start=original.sample(0.0).q)
    q = planned.sample(planned.times(0.002)).q
    dense = original.sample(original.times(0.001)).q
    # Blending within P, plus the sag of the curve against one block's chord.
    blocks = original.sample(np.append(original.times(step), original.duration)).q
    sag = _distance_to_polyline(dense, blocks).max()
    dev = _distance_to_polyline(q, dense).max()
    assert dev <= tol_mm * 1e-3 + sag + 1e-9, (dev, sag)
    assert planned.sample(planned.duration).q == pytest.approx(original.sample(original.duration).q, abs=2e-8)  # 6 decimals in mm and degrees


def test_moves_take_their_programmed_feed():
    start = (0.270, 0.0, 0.0)
    cases = [
        ("G21 G90 G94 G1 Z271 F6", 1e-3 / 10.0, 0),  # 1 mm at 6 mm/min
        ("G21 G91 G94 G1 Z1 F6", 1e-3 / 10.0, 0),  # incremental, the same move
        ("G20 G90 G94 G1 Z10.669291 F0.2", 0.2 * 25.4e-3 / 60, 0),  # inch per minute
        ("G93 G1 Z271 F6", 1e-3 / 10.0, 0),  # 1/6 min for 1 mm
        ("G94 G1 A1 F6", math.radians(1) / 10.0, 1),  # pure tilt: degrees per minute
    ]
    for text, rate, axis in cases:
        tr = rps3.Trajectory.from_gcode(text, start=start, exact_stop=True)
        qd = tr.sample(tr.times(0.001)).qd[:, axis]
        assert np.max(np.abs(qd)) == pytest.approx(rate, rel=1e-9), text
        distance = abs(tr.sample(tr.duration).q[axis] - start[axis])
        # Trapezoid: cruise time plus one acceleration time.
        assert distance / rate <= tr.duration <= distance / rate + 0.05, text


def _leg_rates(tr):
    t = tr.times(0.001)
    s = tr.sample(t)
    j = M.jacobian(s.q)
    return np.einsum("nij,nj->ni", j, s.qd), t


@settings(max_examples=25, deadline=None)
@given(
    st.lists(st.tuples(st.floats(0.262, 0.285), st.floats(-8.0, 8.0), st.floats(-8.0, 8.0),
                       st.sampled_from(["G0", "G1"])), min_size=1, max_size=6),
    st.sampled_from(["G61", "G64", "G64 P0.02", "G93"]),
    st.floats(50.0, 5e4),
)
def test_leg_speed_limits_hold_on_every_sample(moves, mode, feed):
    lines = [mode if mode != "G93" else "G64 P0.01 G93"]
    for z, a, b, g in moves:
        f = f" F{feed:.3f}" if g == "G1" else ""
        lines.append(f"{g} Z{z * 1e3:.4f} A{a:.4f} B{b:.4f}{f}")
    try:
        tr = rps3.Trajectory.from_gcode("\n".join(lines))
    except rps3.GcodeError as exc:
        # Only the limits may refuse a well-formed program.
        assert "limits" in str(exc), str(exc)
        return
    rates, _ = _leg_rates(tr)
    assert np.max(np.abs(rates)) <= LIMITS["leg_speed"] * (1 + 1e-6)
    s = tr.sample(tr.times(0.001))
    assert np.max(np.abs(s.qd[:, 0])) <= LIMITS["z_speed"] * (1 + 1e-9)
    assert np.max(np.abs(s.qd[:, 1:])) <= LIMITS["tilt_speed"] * (1 + 1e-9)
    assert tr.check() is None


@pytest.mark.parametrize(
    "text, line, column, words",
    [
        ("G1 Z280 F100\nG1 X5\n", 2, 4, "unsupported word X"),
        ("G0 Z270\nY2\n", 2, 1, "unsupported word Y"),
        ("G2 Z280 A1\n", 1, 1, "unsupported code G2"),
        ("G93\nG1 Z275\n", 2, 1, "expected F"),
        ("G1 Z270 F10\nG1 Z400\n", 2, 1, "workspace"),
        ("G1 Z255 F10\nG1 A15\n", 2, 1, "stroke"),
        ("G1 A80 F10\n", 1, 1, "limits"),
        ("G1 Z#5 F10\n", 1, 4, None),
        ("G1.23 Z280\n", 1, 1, "number"),
        ("", 1, 1, "empty program"),
        ("(nothing)\n", 2, 1, "empty program"),
    ],
)
def test_bad_programs_raise_gcode_error(text, line, column, words):
    with pytest.raises(rps3.GcodeError) as info:
        rps3.Trajectory.from_gcode(text)
    e = info.value
    assert isinstance(e, rps3.Rps3Error) and isinstance(e, ValueError)
    assert (e.line, e.column) == (line, column), str(e)
    assert f"line {line}, column {column}" in str(e)
    if words:
        assert words in str(e)


def test_infeasible_trajectory_is_refused():
    with pytest.raises(rps3.LimitError, match="stroke"):
        rps3.trajectory("trajectory3").to_gcode()


def test_cli_runs_a_program_through_ccpm_with_mcap(tmp_path):
    prog = tmp_path / "prog.ngc"
    out = subprocess.run([sys.executable, "-m", "rps3", "gcode", "trajectory2", "--step", "0.1"],
                         check=True, capture_output=True, text=True).stdout
    prog.write_text(out)
    mcap = tmp_path / "run.mcap"
    r = subprocess.run([sys.executable, "-m", "rps3", "simulate", "--gcode", str(prog), "--controller", "ccpm",
                        "--preset", "trajectory2", "--mcap", str(mcap)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert mcap.stat().st_size > 10_000
    bad = tmp_path / "bad.ngc"
    bad.write_text("G1 X1\n")
    r = subprocess.run([sys.executable, "-m", "rps3", "simulate", "--gcode", str(bad), "--controller", "ccpm"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "line 1, column 4" in r.stderr


def _readme_table(title_row):
    """Rows (program, rps3's message, LinuxCNC's column) of the README table
    whose header starts with ``title_row``; a program's lines are code spans
    joined by " / "."""
    import re
    from pathlib import Path

    lines = (Path(__file__).resolve().parents[2] / "README.md").read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(title_row))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        program, ours, theirs = [c.strip() for c in line.strip("|").split("|")]
        rows.append(("\n".join(re.findall(r"`([^`]*)`", program)), ours, theirs))
    assert rows
    return rows


def _rs274(program, tmp_path):
    """What LinuxCNC's standalone interpreter prints for ``program`` (after
    ``G21 G90``, before ``M2``)."""
    import shutil

    if shutil.which("rs274") is None:
        if os.environ.get("RPS3_REQUIRE_LINUXCNC") == "1":
            raise RuntimeError("RPS3_REQUIRE_LINUXCNC=1 but LinuxCNC's rs274 is not installed")
        pytest.skip("LINUXCNC'S rs274 NOT FOUND (apt-get install linuxcnc-uspace): LinuxCNC's messages unchecked")
    path = tmp_path / "program.ngc"
    path.write_text(f"G21 G90\n{program}\nM2\n")
    out = subprocess.run(["rs274", "-g", str(path)], capture_output=True, text=True, timeout=30)
    return out.stdout + out.stderr  # its messages go to stderr, the canonical calls to stdout


README_REFUSALS = _readme_table("| program (lines) | rps3's message | LinuxCNC 2.9's message |")
README_STRICTER = _readme_table("| program (lines) | rps3's message | LinuxCNC 2.9 |")


@pytest.mark.parametrize("program,ours,theirs", README_REFUSALS)
def test_each_refusal_in_the_readme_is_rps3s_and_linuxcncs(program, ours, theirs, tmp_path):
    # rps3 refuses the program with its message, at a line and column, and
    # LinuxCNC's own interpreter refuses it with the message quoted beside.
    with pytest.raises(rps3.GcodeError) as info:
        rps3.Trajectory.from_gcode(program)
    assert ours in str(info.value)
    assert info.value.line >= 1 and info.value.column >= 1
    assert theirs in _rs274(program, tmp_path)


@pytest.mark.parametrize("program,ours,theirs", README_STRICTER)
def test_where_rps3_is_stricter_linuxcnc_runs_the_program(program, ours, theirs, tmp_path):
    with pytest.raises(rps3.GcodeError) as info:
        rps3.Trajectory.from_gcode(program)
    assert ours in str(info.value)
    # LinuxCNC's interpreter runs it to its end.
    assert "PROGRAM_END" in _rs274(program, tmp_path)
