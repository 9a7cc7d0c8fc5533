"""The controller inside LinuxCNC: servo-thread time of rps3ccpm and the
agreement of the closed loop with rps3.simulate, for the benchmark report.

Runs `rps3 gcode trajectory2` in LinuxCNC's sim configuration once per law
(pid, ccs, ccpm; rps3ccpm + rps3leg at LinuxCNC's 1 ms servo period) and
prints a Markdown section (make bench writes it to target/linuxcnc.md) —
for each of the drive wirings (control, velocity, stepgen):
HAL's per-period run time of the rps3ccpm.0.update function (sampled every
period; LinuxCNC 2.9 counts CPU clocks, converted at the clock rate of
/proc/cpuinfo), and each law's leg and contour IAE beside rps3.simulate fed
the reference LinuxCNC produced. Needs LinuxCNC and `make linuxcnc`.
"""

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import rps3
from rps3 import linuxcnc


def cpu_mhz() -> float:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("cpu MHz"):
            return float(line.split(":")[1])
    return float("nan")


def instance_times(names: list) -> dict:
    """HAL's run time (CPU clocks) of each rps3ccpm instance's update in one
    1 ms servo thread, 3000 periods sampled by halsampler: the instances
    (CCPM, joint-fed) follow the same moving leg commands (siggen sines)
    on a fixed feedback."""
    lines = ["loadrt threads name1=servo period1=1000000", "loadrt siggen names=c0,c1,c2",
             f"loadrt rps3ccpm names={','.join(names)} law=ccpm period=1000000",
             f"loadrt sampler depth=4096 cfg={'s' * len(names)}"]
    for i, base in enumerate((270.0, 272.0, 268.5)):
        lines += [f"addf c{i}.update servo", f"setp c{i}.offset {base!r}", f"setp c{i}.amplitude 2.0",
                  f"setp c{i}.frequency 0.5"]
    for k, n in enumerate(names):
        lines += [f"addf {n}.update servo", f"setp {n}.enable 1", f"net t{k} {n}.update.time => sampler.0.pin.{k}"]
    for i, fb in enumerate((270.4, 271.3, 268.5)):
        lines += [f"net cmd{i} c{i}.sine => " + " ".join(f"{n}.joint.{i}.pos-cmd" for n in names),
                  f"net fb{i} => " + " ".join(f"{n}.joint.{i}.pos-fb" for n in names), f"sets fb{i} {fb!r}"]
    lines += ["addf sampler.0 servo", "start", "loadusr -w halsampler -n 3000", "stop"]
    out = linuxcnc.halrun("\n".join(lines) + "\n")
    rows = [r.split() for r in out.splitlines()]
    data = np.array([[float(x) for x in r] for r in rows if len(r) == len(names) and all(x.lstrip("-").isdigit() for x in r)])
    return {n: data[:, k] for k, n in enumerate(names)}


def main() -> int:
    reason = linuxcnc.unavailable()
    if reason:
        print(f"benches/linuxcnc.py: skipped: {reason}", file=sys.stderr)
        return 1
    mhz = cpu_mhz()
    with tempfile.TemporaryDirectory() as d:
        prog = Path(d) / "trajectory2.ngc"
        prog.write_text(subprocess.run([sys.executable, "-m", "rps3", "gcode", "trajectory2"], check=True,
                                       capture_output=True, text=True).stdout)
        # The same path as 5 ms blocks: 1 400 short blocks, as CAM output is.
        short = Path(d) / "short_blocks.ngc"
        short.write_text(subprocess.run([sys.executable, "-m", "rps3", "gcode", "trajectory2", "--step", "0.005"],
                                        check=True, capture_output=True, text=True).stdout)
        rows, timing = [], []
        machine = rps3.Machine.thesis()
        wirings = [("joint", "control"), ("world", "control"), ("joint", "velocity"), ("joint", "stepgen")]
        runs = [(law, reference, drive, prog, "trajectory 2") for law in linuxcnc.CONTROLLERS
                for reference, drive in wirings]
        runs += [("ccpm", reference, drive, short, "short blocks") for reference, drive in wirings]
        for law, reference, drive, program, name in runs:
            r = linuxcnc.run(program, controller=law, reference=reference, drive=drive)
            if r.errors or not r.machine_on:
                print(f"{law}, {reference}, {drive}: LinuxCNC errors {r.errors}", file=sys.stderr)
                return 1
            clocks = r.controller_clocks[1:]
            p50, p95, p99 = np.percentile(clocks, [50, 95, 99])
            us = lambda c: c / mhz  # noqa: E731  clocks / (clocks per µs)
            timing.append(f"| {name} | {law} | {reference} | {drive} | {len(clocks)} | {p50:.0f} ({us(p50):.2f} µs) "
                          f"| {p95:.0f} ({us(p95):.2f} µs) | {p99:.0f} ({us(p99):.2f} µs) "
                          f"| {clocks.max():.0f} ({us(clocks.max()):.1f} µs) |")
            c = linuxcnc.compare_with_simulate(r, law, interpolated=reference == "joint")
            lc, ours = c["linuxcnc"], c["rps3"]
            legs = np.array(lc["leg_iae_mm"]) / np.array(ours["leg_iae_mm"]) - 1
            # Period by period: the median difference of the two loops' leg errors, µm.
            per_period = float(np.median(np.abs(lc["leg_error_mm"] - ours["leg_error_mm"]))) * 1e3
            # Both wirings measured against the same path: the planner's world command.
            s_ = r.samples
            world = np.column_stack([s_[:, 1] * 1e-3, np.radians(s_[:, 2]), np.radians(s_[:, 3])])
            true = machine.forward_kinematics(s_[:, 7:10] * 1e-3, check_stroke=False).pose
            to_world = linuxcnc.contour_metrics(s_[:, 0], world, true, s_[:, 7:10] * 1e-3,
                                                s_[:, 7:10] * 1e-3)["tool_contour_mm"]
            # How far the legs are from the planner's legs at the same instant;
            # the largest following error (what FERROR checks) from what the run followed.
            following = float(np.mean(np.abs(s_[:, 4:7] - s_[:, 7:10])))
            largest = float(np.max(np.abs(r.followed_legs - s_[:, 7:10])))
            rows.append(f"| {name} | {law} | {reference} | {drive} | "
                        + ", ".join(f"{x:.4f}" for x in lc["leg_iae_mm"])
                        + f" | {largest:.4f} | {following:.4f} | {to_world:.5f} | {lc['tool_contour_mm']:.5f} "
                        f"| {ours['tool_contour_mm']:.5f} "
                        f"| {np.max(np.abs(legs)):.1e} | {per_period:.2g} "
                        f"| {abs(lc['contour_ab_rad'] / ours['contour_ab_rad'] - 1):.1e} |")
    print("## rps3 in LinuxCNC (`benches/linuxcnc.py`)\n")
    print("Trajectory 2 as G-code (`rps3 gcode trajectory2`, G93 blocks of 50 ms, G64 P0.01; and as 1 400 short "
          "blocks of 5 ms, `--step 0.005`) run by LinuxCNC 2.9 "
          "(uspace, POSIX non-realtime on this shared VM) with rps3kins, rps3ccpm and rps3leg at a 1 ms "
          "servo period; gains: Table 3.1 (pid: its leg PID).\n")
    print(f"HAL's run time of `rps3ccpm.0.update` in each servo period (CPU clocks; µs at {mhz:.0f} MHz). One "
          "period's work: the reference (*joint*: forward kinematics of the joint commands; *world*: the "
          "planner's pose itself), its differences, the law's cycle (forward kinematics of the feedback, "
          "errors, command). Criterion's "
          "`ffi_joint_fed_1khz/ccpm` times the same call hot in cache; here it runs once per millisecond "
          "among motion's functions, with cold caches and no realtime kernel.\n")
    print("| program | law | reference | drives | periods | median | p95 | p99 | max |\n"
          "|---|---|---|---|---|---|---|---|---|")
    print("\n".join(timing))
    one, two = instance_times(["a"]), instance_times(["a", "b"])
    print("\nSeveral instances (`names=`) in one servo thread: HAL's run time of each instance's update "
          "(CPU clocks; µs at the same rate), 3000 periods by halsampler, every instance CCPM following the "
          "same moving leg commands (siggen sines, 2 mm at 0.5 Hz) on a fixed feedback.\n")
    print("| instances | instance | median | p99 |\n|---|---|---|---|")
    for count, times in ((1, one), (2, two)):
        for n, t in times.items():
            p50, p99 = np.percentile(t, [50, 99])
            print(f"| {count} | {n} | {p50:.0f} ({p50 / mhz:.2f} µs) | {p99:.0f} ({p99 / mhz:.2f} µs) |")
    print("\nThe closed loop with each reference rps3ccpm can follow (`reference=`): *joint* — the joint "
          "commands after motion's cubic interpolator, their pose two periods behind the planner; *world* — "
          "the planner's `axis.L.pos-cmd` itself, rate by backward difference; and each simulated drive "
          "chain (`--drive`): *control* — the identified legs (3.26) in control units (Table 3.1's gains); "
          "*velocity* — rps3ccpm's velocity output (the planned leg rate plus the correction, mm/s) into "
          "velocity-mode drives (the machine file's `[velocity_drive]`: 5 ms loops), with "
          "`linuxcnc.VELOCITY_GAINS`; *stepgen* — rps3ccpm's position output (the planned leg plus the "
          "correction, mm) into LinuxCNC's own `stepgen` in position mode (1 µm steps, a "
          f"{linuxcnc.BASE_PERIOD_NS // 1000} µs base thread, at most {linuxcnc.STEP_RATE:.0f} steps/s) "
          "and from its step counts into the position-mode drives of the machine file's `[rig]`, with "
          "`linuxcnc.POSITION_GAINS`. Each run beside `rps3.simulate` of the same law and drives "
          "(`plant='velocity'`; for stepgen `plant='rig'`, the card taking a target every servo period "
          "at the same step-rate limit) fed that reference as LinuxCNC produced it. Leg IAE "
          "(mm, mean |command − feedback| against the reference the run followed) of the LinuxCNC run; its "
          "largest following error (mm, max over legs and periods of the same); its "
          "legs' mean distance from the planner's legs at the same instant (mm, |IK(world) − feedback| over "
          "the three legs); tool-tip contour error (mm, true distance 0.1 m below the platform) to the "
          "planner's world path, and to the reference the run followed, of LinuxCNC and rps3; the largest "
          "relative difference of the leg IAEs, the median over periods and legs of the difference of "
          "the two loops' leg errors (µm), and the largest relative difference of the α+β contour error. "
          "The stepgen rows differ from rps3.simulate by the step generator's own position loop (it aims "
          "1.5 periods behind its command, the simulated step train reaches it within the period) and, "
          "where their largest following error stands above the other stepgen rows', by a stall of the "
          "base thread on this non-realtime machine, which the leg IAEs (means of sub-step errors) feel "
          "and the per-period median does not.\n")
    print("| program | law | reference | drives | leg IAE (LinuxCNC) | largest following error | legs from the planner "
          "| tool contour to the world path | tool contour LinuxCNC | tool contour rps3 | max leg Δ "
          "| median per-period leg Δ (µm) | α+β contour Δ |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
