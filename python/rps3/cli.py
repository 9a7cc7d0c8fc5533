"""The ``rps3`` command line: ``rps3 report``, ``rps3 simulate``, ``rps3 plan``, ``rps3 gcode``, ``rps3 workspace``,
``rps3 tune``, ``rps3 robustness``, ``rps3 rig``, ``rps3 calibrate``, ``rps3 linuxcnc``."""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any, Dict, List, Optional

from . import CONTROLLERS, TRAJECTORIES, Machine, Rps3Error, __version__, simulate
from .linuxcnc import LinuxCNCError


def _report(args: argparse.Namespace) -> int:
    from .report import run_report

    try:
        os.makedirs(args.out, exist_ok=True)
        probe = os.path.join(args.out, ".rps3-write-test")
        with open(probe, "w") as f:
            f.write("")
        os.remove(probe)
    except OSError as exc:
        print(f"rps3 report: cannot write to {args.out!r}: {exc}", file=sys.stderr)
        return 2
    if args.calibration_draws < 1:
        print(f"rps3 report: --calibration-draws must be at least 1, got {args.calibration_draws}", file=sys.stderr)
        return 2
    run_report(args.out, mcap=not args.no_mcap, calibration_draws=args.calibration_draws)
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from ._io import figure_path, output_path
    from .trajectory import Trajectory

    # Output paths are checked before the run: a bad one costs no work.
    if args.out:
        figure_path(args.out)
    if args.mcap:
        output_path(args.mcap, "--mcap")
    from . import _rps3
    from .simulation import Scenario

    traj = Trajectory.from_gcode_file(args.gcode) if args.gcode else args.trajectory
    # One set of names: the scenario file, then --set, then the flags.
    settings = _rps3.Settings({})
    if args.scenario:
        with open(args.scenario, encoding="utf-8") as f:
            settings = _rps3.Settings.from_toml(f.read())
    settings = settings.merged(_rps3.Settings.from_assignments(args.set or []))
    flags = {k: v for k, v in (("controller", args.controller), ("dt", args.dt), ("preset", args.preset))
             if v is not None}
    settings = settings.merged(_rps3.Settings(flags)).to_dict()
    if args.gcode:
        settings.pop("trajectory", None)
    machine = Machine.from_file(args.machine) if args.machine else None
    changes: Dict[str, Any] = {"mcap": args.mcap} if args.mcap else {}
    if args.true_machine:
        changes["true_machine"] = Machine.from_file(args.true_machine)
    scenario = Scenario._from_settings(settings, traj, machine, changes)
    if args.save_scenario:
        scenario.to_file(args.save_scenario)
    run = scenario.run()
    print(f"{run!r}")
    if run.metric_cycles:
        iae = run.iae("thesis")
        print(json.dumps({k: iae[k] for k in ("tracking_z", "tracking_ab", "contour_z", "contour_ab",
                                              "leg_position", "leg_contour")}, indent=1))
    if run.fault is not None:
        print(f"fault: {run.fault['message']} at t = {run.fault['time']:.3f} s")
    if args.out:
        from . import plots

        plots.plot_errors(run, path=args.out)
        print(f"wrote {args.out}")
    return 0 if run.fault is None else 1


def _plan(args: argparse.Namespace) -> int:
    from .planning import _exact, plan_report
    from .trajectory import Trajectory

    # Planned and measured through the exact model: the limits the plan keeps are the ones measured.
    machine = _exact(Machine.from_file(args.machine) if args.machine else Machine.thesis())
    traj = Trajectory.from_gcode_file(args.program, machine=machine, sample_period=args.sample_period,
                                      jerk_limit=not args.trapezoids)
    summary = plan_report(traj, args.out, machine=machine, dt=args.sample_period)
    print(f"{traj.name}: planned {summary['duration']:.4f} s, TOPP-RA's time-optimal {summary['toppra_time']:.4f} s "
          f"({summary['ratio_to_toppra']:.3f}x); worst share of each limit: "
          + ", ".join(f"{k} {v:.3f}" for k, v in summary["worst_share_of_limit"].items() if v == v))
    print(f"written to {args.out}: limits.png, summary.json, summary.md")
    return 0


def _gcode(args: argparse.Namespace) -> int:
    from .trajectory import trajectory

    sys.stdout.write(trajectory(args.name).to_gcode(step=args.step, tolerance=args.tolerance))
    return 0


def _workspace(args: argparse.Namespace) -> int:
    import numpy as np

    from ._io import figure_path

    if args.out:
        figure_path(args.out)
    m = Machine.thesis()
    a = np.linspace(*m.alpha_range, args.n)
    zmin, zmax = m.workspace(a, a)
    print("z range (mm) over alpha (rows) and beta (columns), rad")
    print("        " + " ".join(f"{b:+11.2f}" for b in a))
    for i, al in enumerate(a):
        cells = [("    --     " if np.isnan(zmin[i, j]) else f"{zmin[i, j] * 1e3:5.1f}-{zmax[i, j] * 1e3:5.1f}")
                 for j in range(len(a))]
        print(f"{al:+7.2f} " + " ".join(cells))
    if args.out:
        from . import plots

        plots.plot_workspace(m, path=args.out)
        print(f"wrote {args.out}")
    return 0


def _tune(args: argparse.Namespace) -> int:
    from .tune import progress_bar, tune

    r = tune(args.trajectory, args.controller, args.trials, dt=args.dt, robust=args.robust,
             max_tracking_ratio=args.max_tracking_ratio, seed=args.seed, client=args.scheduler, out=args.out,
             progress=None if args.quiet else progress_bar)
    print(f"tuned {args.controller} on {args.trajectory}: true contour IAE at the tool {r.value * 1e6:.4g} µm "
          f"(preset {r.preset_value * 1e6:.4g} µm, ×{r.value / r.preset_value:.3f}); tracking {r.tracking * 1e6:.4g} µm "
          f"(bound {r.max_tracking * 1e6:.4g} µm)")
    for k in r.gains:
        ratio = f"  (×{r.gains[k] / r.preset[k]:.3g})" if r.preset[k] else "  (not tuned)"
        print(f"  {k:12s} {r.preset[k]:12.5g} -> {r.gains[k]:12.5g}{ratio}")
    print(f"wrote {os.path.join(args.out, 'best_gains.json')}, history.csv, tune.png")
    return 0


def _robustness(args: argparse.Namespace) -> int:
    from .robustness import run

    s = run(args.trajectory, args.controller, args.out, samples=args.samples, grid=args.grid, dt=args.dt,
            seed=args.seed, client=args.scheduler)
    print(json.dumps(s, indent=1))
    print(f"wrote {args.out}/monte_carlo.csv, gain_map.json, summary.json, robustness.png")
    return 0


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {n}")
    return n


def _calibrate(args: argparse.Namespace) -> int:
    from . import calibration

    nominal = Machine.from_file(args.machine, model="exact") if args.machine else Machine.thesis(model="exact")
    if args.plan is not None:
        if args.measurements:
            print("rps3 calibrate: --plan writes poses; give no measurement file", file=sys.stderr)
            return 2
        import numpy as np

        poses, planned, random = calibration.plan_poses(args.plan, nominal, kind=args.kind,
                                                         rng=np.random.default_rng(args.seed))
        with open(args.out, "w") as f:
            f.write(calibration.plan_gcode(poses))
        print(f"{len(poses)} poses written to {args.out}")
        for name, o in (("planned", planned), (f"{len(poses)} random", random)):
            print(f"  {name}: condition {o.condition:.4g}, O1 {o.o1:.4g}, O4 {o.o4:.4g}")
        return 0
    if not args.measurements:
        print("rps3 calibrate: give a measurement file, or --plan N", file=sys.stderr)
        return 2
    data = calibration.read_measurements(args.measurements)
    cal = calibration.calibrate(data, nominal, loss=args.loss)
    cal.machine.to_file(args.out)
    print(f"{len(data)} {'tracker points' if data.kind == 'point' else 'probe poses'}: residual RMS "
          f"{cal.rms(nominal=True) * 1e6:.2f} µm with the drawing, {cal.rms() * 1e6:.3f} µm calibrated; "
          f"condition {cal.condition:.4g}; {len(cal.unobservable)} combinations fixed by convention")
    print(f"calibrated machine written to {args.out}")
    if args.report:
        calibration.write_report(cal, args.report)
        print(f"report written to {args.report}")
    return 0


def main(argv: Optional[List[str]] = None) -> int:
    """Entry point of the ``rps3`` console script: runs the command in
    ``argv`` (default ``sys.argv[1:]``) and returns its exit status: 0, 2
    for a refused input or an unwritable path (its message on stderr), 130
    on Ctrl-C. Raises SystemExit (argparse's) for ``--help``, ``--version``
    and a malformed command line.
    """
    p = argparse.ArgumentParser(prog="rps3", description="3RPS contour control: the thesis's study and single runs.")
    p.add_argument("--version", action="version", version=f"rps3 {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("report", help="run the reproduced study into a folder")
    r.add_argument("--out", required=True, help="output folder (created)")
    r.add_argument("--no-mcap", action="store_true", help="skip the MCAP logs")
    r.add_argument("--calibration-draws", type=int, default=10, metavar="N",
                   help="built machines the calibration study draws (default 10, about 6 s each)")
    r.set_defaults(func=_report)
    s = sub.add_parser("simulate", help="one closed-loop run")
    which = s.add_mutually_exclusive_group()
    which.add_argument("--trajectory", choices=TRAJECTORIES)
    which.add_argument("--gcode", metavar="PROGRAM", help="plan this G-code file (Z A B F) and run it")
    s.add_argument("--controller", choices=CONTROLLERS, help="the controller (or the scenario file's)")
    s.add_argument("--dt", type=float, help="control period, s (default: the scenario file's, else 0.01)")
    s.add_argument("--scenario", metavar="FILE", help="a scenario file (TOML, the settings' names, format = 1)")
    s.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="one setting (repeatable; the names of rps3.Scenario.names(), gains as gains.kp=…)")
    s.add_argument("--preset", choices=TRAJECTORIES,
                   help="start from this thesis trajectory's table of gains (needed for --gcode without gains)")
    s.add_argument("--machine", metavar="FILE", help="a machine description file (machines/thesis.toml)")
    s.add_argument("--true-machine", metavar="FILE",
                   help="the machine as built (a machine file): the plant and the true pose are its, "
                        "the controller keeps --machine")
    s.add_argument("--save-scenario", metavar="FILE", help="write the run's scenario file")
    s.add_argument("--out", help="write the error figure to this PNG")
    s.add_argument("--mcap", help="write the run to this MCAP file")
    s.set_defaults(func=_simulate)
    pl = sub.add_parser("plan", help="plan a G-code program and measure it against the limits and TOPP-RA")
    pl.add_argument("program", help="the G-code file")
    pl.add_argument("--out", required=True, help="output folder: limits.png, summary.json, summary.md")
    pl.add_argument("--machine", metavar="FILE", help="a machine description file (default: the thesis machine)")
    pl.add_argument("--sample-period", type=float, default=1e-3, help="sample period, s (default 0.001)")
    pl.add_argument("--trapezoids", action="store_true",
                    help="plan without the jerk limit (trapezoidal profiles, unbounded jerk)")
    pl.set_defaults(func=_plan)
    g = sub.add_parser("gcode", help="write a built-in trajectory as a G93 G-code program to stdout")
    g.add_argument("name", choices=TRAJECTORIES)
    g.add_argument("--step", type=float, default=0.05, help="seconds per block")
    g.add_argument("--tolerance", type=float, default=0.01, help="G64 P blending tolerance, mm")
    g.set_defaults(func=_gcode)
    w = sub.add_parser("workspace", help="print the workspace table (Fig. 2.22)")
    w.add_argument("--n", type=_grid_size, default=9, help="grid points per axis (1 … 2000)")
    w.add_argument("--out", help="write the workspace figure to this PNG")
    w.set_defaults(func=_workspace)
    t = sub.add_parser("tune", help="tune a controller's gains with Optuna (true contour IAE, tracking constraint)")
    t.add_argument("--trajectory", default="trajectory2", choices=TRAJECTORIES)
    t.add_argument("--controller", default="ccpm", choices=CONTROLLERS)
    t.add_argument("--trials", type=_positive_int, default=200)
    t.add_argument("--dt", type=float, default=0.01, help="control period, s")
    t.add_argument("--robust", type=int, default=0, metavar="N", help="tune over N perturbed plants")
    t.add_argument("--max-tracking-ratio", type=float, default=1.05, help="tracking IAE bound, × the preset's")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--scheduler", help="Dask scheduler address (tcp://host:port): trials run on the cluster")
    t.add_argument("--out", required=True, help="output folder: best_gains.json, history.csv, tune.png")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.set_defaults(func=_tune)
    b = sub.add_parser("robustness", help="Monte Carlo over delay, noise, leg model (payload) and a gain map")
    b.add_argument("--trajectory", default="trajectory2", choices=TRAJECTORIES)
    b.add_argument("--controller", default="ccpm", choices=CONTROLLERS)
    b.add_argument("--samples", type=_positive_int, default=100, help="Monte Carlo draws")
    b.add_argument("--grid", type=_positive_int, default=9, help="gain-map points per axis")
    b.add_argument("--dt", type=float, default=0.01, help="control period, s")
    b.add_argument("--seed", type=int, default=0)
    b.add_argument("--scheduler", help="Dask scheduler address (tcp://host:port)")
    b.add_argument("--out", required=True, help="output folder")
    b.set_defaults(func=_robustness)
    g4 = sub.add_parser("rig", help="the rig's drive model: identify it (Table 4.1, open loop), predict chapter 4")
    from . import rig

    rig.add_arguments(g4)
    g4.set_defaults(func=rig.command)
    c = sub.add_parser("calibrate", help="identify the built machine's geometry from measurements, or plan poses")
    c.add_argument("measurements", nargs="?", metavar="MEAS.csv",
                   help="leg readings with tracker points (l1,l2,l3,x,y,z) or probe poses (+rx,ry,rz)")
    c.add_argument("--out", required=True, help="the calibrated machine file (or, with --plan, the G-code)")
    c.add_argument("--machine", metavar="FILE", help="the nominal machine file (default: the thesis machine)")
    c.add_argument("--report", metavar="DIR", help="write the parameters and residuals here")
    c.add_argument("--loss", default="soft_l1", choices=("linear", "soft_l1", "huber", "cauchy"),
                   help="robust loss (default soft_l1)")
    c.add_argument("--plan", type=int, metavar="N", help="choose N measurement poses and write them as G-code")
    c.add_argument("--kind", default="point", choices=("point", "pose"),
                   help="what will be measured at the planned poses (tracker points or probe poses)")
    c.add_argument("--seed", type=int, default=0, help="seed of the candidate poses")
    c.set_defaults(func=_calibrate)
    x = sub.add_parser("linuxcnc", help="the LinuxCNC sim config (rps3kins, rps3ccpm, rps3leg): write it, run G-code")
    from . import linuxcnc

    linuxcnc.add_arguments(x)
    x.set_defaults(func=linuxcnc.command)
    args = p.parse_args(argv)
    try:
        return int(args.func(args))
    except (Rps3Error, TypeError, OSError, LinuxCNCError) as exc:
        # A user error (bad input, an unwritable path, a full disk): one line,
        # exit code 2 — as argparse does for bad arguments.
        print(f"rps3 {args.command}: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"rps3 {args.command}: interrupted", file=sys.stderr)
        return 130


def _one_line(exc: BaseException) -> str:
    text = str(exc) if not isinstance(exc, OSError) or not exc.filename else f"{exc.strerror}: {exc.filename}"
    return " ".join(text.split()) or type(exc).__name__


def _grid_size(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 1 <= n <= 2000:
        raise argparse.ArgumentTypeError(f"must lie in 1 … 2000, got {n}")
    return n


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
