"""The LinuxCNC configuration rps3 writes (no LinuxCNC needed): it comes
from the machine description file and nowhere else, its numbers read back
exactly, and the one in examples/linuxcnc is what `rps3 linuxcnc config`
writes for the thesis machine."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rps3
from rps3 import linuxcnc

ROOT = Path(__file__).resolve().parents[2]


def loadrt_args(text, module):
    line = next(l for l in text.splitlines() if l.startswith(f"loadrt {module} "))
    return dict(word.split("=", 1) for word in line.split()[2:])


def test_examples_config_is_what_config_writes(tmp_path):
    linuxcnc.write_config(tmp_path)
    for name in ("rps3.ini", "machine.hal", "drives.hal"):
        assert (tmp_path / name).read_text() == (ROOT / "examples" / "linuxcnc" / name).read_text(), name
    for name in ("rps3.hal", "driver.py"):
        assert (tmp_path / name).read_bytes() == (ROOT / "examples" / "linuxcnc" / name).read_bytes()


def test_module_parameters_read_back_exactly(tmp_path):
    # A machine unlike the thesis's: its numbers must reach the modules unchanged.
    text = (ROOT / "machines" / "thesis.toml").read_text()
    text = text.replace("[-0.1299038105676658, 0.07499999999999998, 0.0]",
                        "[-0.13012345678901234, 0.0751, 1e-3]")
    path = tmp_path / "other.toml"
    path.write_text(text)
    m = rps3.Machine.from_file(path, model="exact")
    linuxcnc.write_config(tmp_path / "cfg", m, controller="ccs")
    hal = (tmp_path / "cfg" / "machine.hal").read_text()
    kins, ccpm = loadrt_args(hal, "rps3kins"), loadrt_args(hal, "rps3ccpm")
    assert kins["model"] == "exact" and ccpm["law"] == "ccs"
    # The controllers are opened at load for the INI's servo period.
    assert ccpm["period"] == str(linuxcnc.SERVO_PERIOD_NS)
    assert f"SERVO_PERIOD = {linuxcnc.SERVO_PERIOD_NS}" in (tmp_path / "cfg" / "rps3.ini").read_text()
    assert ccpm["reference"] == "joint"
    assert ccpm["output"] == "control"
    assert {k: v for k, v in ccpm.items() if k not in ("law", "period", "reference", "output")} == kins
    base = np.array([float(x) for x in kins["base"].split(",")]).reshape(3, 3)
    assert base[2].tolist() == [-0.13012345678901234, 0.0751, 1e-3]
    # The simulated legs start at the home pose's lengths, and the joints home there.
    start = np.array([float(x) for x in loadrt_args(hal, "rps3leg")["start"].split(",")])
    np.testing.assert_array_equal(start * 1e3, linuxcnc.home_lengths_mm(m))
    ini = (tmp_path / "cfg" / "rps3.ini").read_text()
    assert f"HOME = {float(linuxcnc.home_lengths_mm(m)[2])!r}" in ini
    assert "MAX_LIMIT = 315.0" in ini and "MIN_LIMIT = 250.0" in ini


def test_bad_arguments_are_refused(tmp_path):
    with pytest.raises(rps3.ArgumentError, match="controller"):
        linuxcnc.write_config(tmp_path, controller="fc")
    with pytest.raises(FileNotFoundError):
        linuxcnc.run(tmp_path / "missing.ngc")
    proc = subprocess.run([sys.executable, "-m", "rps3", "linuxcnc", "run", str(tmp_path / "missing.ngc"),
                           "--out", str(tmp_path / "x.csv")], capture_output=True, text=True)
    assert proc.returncode == 2 and "missing.ngc" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_the_velocity_wiring_loads_velocity_output_and_drives(tmp_path):
    linuxcnc.write_config(tmp_path / "v", controller="ccs", drive="velocity")
    hal = (tmp_path / "v" / "machine.hal").read_text()
    assert loadrt_args(hal, "rps3ccpm")["output"] == "velocity"
    legs = loadrt_args(hal, "rps3leg")
    v = rps3.Machine.from_file(rps3.machine.THESIS_MACHINE_FILE).parameters()["velocity_drive"]
    assert legs["drive"] == "velocity" and float(legs["max_velocity"]) == v["max_velocity"]
    assert [float(x) for x in legs["time_constant"].split(",")] == v["time_constant"]
    # The law's gains, as HAL parameters per mm in (mm/s) per mm: the SI numbers.
    for name, value in linuxcnc.VELOCITY_GAINS["ccs"].items():
        assert f"setp rps3ccpm.0.{linuxcnc._HAL_GAIN[name]} {value!r}" in hal
    with pytest.raises(rps3.ArgumentError, match="velocity_drive"):
        linuxcnc.write_config(tmp_path / "w", rps3.Machine.thesis(), drive="velocity")
    with pytest.raises(rps3.ArgumentError, match="drive must be one of"):
        linuxcnc.write_config(tmp_path / "w", drive="torque")
    with pytest.raises(rps3.ArgumentError, match="rig"):
        linuxcnc.write_config(tmp_path / "w", rps3.Machine.thesis(), drive="stepgen")
    with pytest.raises(rps3.ArgumentError, match="rig"):
        linuxcnc.stepgen_speed_factor(rps3.Machine.thesis())


def test_readme_states_the_stepgen_wirings_numbers_as_the_module_has_them():
    # The README's description of the stepgen wiring quotes the module's
    # constants; a change to either shows here.
    import re

    text = " ".join((ROOT / "README.md").read_text().split())
    rate = re.search(r"`linuxcnc\.STEP_RATE` = ([\d ]+) steps/s", text)
    assert rate and float(rate.group(1).replace(" ", "")) == linuxcnc.STEP_RATE
    assert f"a {linuxcnc.BASE_PERIOD_NS // 1000} µs base thread" in text
    assert f"within {linuxcnc.STEP_RATE_MARGIN:.0%}".replace("%", " %") + " of the step rate" in text
    # The bounds the stepgen wiring's agreement test holds it to.
    from test_linuxcnc import STEPGEN_MEDIAN_MM

    step_mm = rps3.Machine.from_file(rps3.machine.THESIS_MACHINE_FILE).rig["pulse"] * 1e3
    assert STEPGEN_MEDIAN_MM == pytest.approx(step_mm / 2)
    assert "error within half a step in the median period" in text
