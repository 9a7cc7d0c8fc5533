#!/usr/bin/python3
"""Headless DISPLAY for rps3's LinuxCNC sim config.

LinuxCNC starts this as its DISPLAY (``DISPLAY = ./driver.py`` in the INI,
called with ``-ini PATH``) and shuts down when it exits. It runs under
Debian's /usr/bin/python3, where the ``linuxcnc`` module lives, and does not
need rps3: the job comes as JSON named by ``[RPS3]JOB`` in the INI:

* ``{"mode": "program", "program": PATH}``: estop reset, machine on, home,
  then the program in AUTO; the servo-thread samples go to ``samples``
  (halsampler, sampler.0 enabled from just before the start until the
  motion is done).
* ``{"mode": "poses", "poses": [[z, a, b], ...]}``: MDI ``G1`` to each pose
  and read back the commanded world position, the joint commands, the
  joint feedback and LinuxCNC's world position of the feedback (what
  ``rps3kins`` computes both ways).
* ``"inject": {"after": s, "halcmd": [[...], ...]}`` (program mode): halcmd
  commands run that long after the start — a failure to provoke (a broken
  feedback wire, say).
* ``"setup": [[...], ...]``: halcmd commands run once LinuxCNC is up (its
  threads running), before the machine is turned on.

It writes ``result`` (JSON): the LinuxCNC errors seen, whether the machine
was still on, the poses' readings, the servo-thread times of rps3ccpm, and
how many servo periods the sampler's FIFO had no room for.
"""
import json
import os
import subprocess
import sys
import time

import linuxcnc


def ini_value(path, section, key):
    inifile = linuxcnc.ini(path)
    return inifile.find(section, key)


class Machine:
    def __init__(self, timeout):
        self.s = linuxcnc.stat()
        self.c = linuxcnc.command()
        self.e = linuxcnc.error_channel()
        self.errors = []
        self.inject = None
        self.started = 0.0
        self.deadline = time.monotonic() + timeout

    def poll(self):
        self.s.poll()
        while True:
            err = self.e.poll()
            if not err:
                break
            kind, text = err
            if kind in (linuxcnc.NML_ERROR, linuxcnc.OPERATOR_ERROR):
                self.errors.append(text)
        return self.s

    def wait(self, condition, what, limit=30.0):
        end = min(self.deadline, time.monotonic() + limit)
        while time.monotonic() < end:
            if condition(self.poll()):
                return True
            time.sleep(0.01)
        raise TimeoutError(f"timed out waiting for {what}")

    def mode(self, m):
        self.c.mode(m)
        self.c.wait_complete()
        self.wait(lambda s: s.task_mode == m, f"mode {m}")

    def start(self, setup=()):
        self.wait(lambda s: s.task_state is not None, "task", 60)
        for args in setup:
            halcmd(*args)
        self.c.state(linuxcnc.STATE_ESTOP_RESET)
        self.c.wait_complete()
        self.c.state(linuxcnc.STATE_ON)
        self.c.wait_complete()
        self.wait(lambda s: s.task_state == linuxcnc.STATE_ON, "machine on")
        self.mode(linuxcnc.MODE_MANUAL)
        self.c.home(-1)
        self.c.wait_complete()
        self.wait(lambda s: all(s.homed[i] for i in range(s.joints)), "homing")
        # Homed: coordinated (world) mode.
        self.c.teleop_enable(1)
        self.c.wait_complete()

    def idle(self, s):
        return s.interp_state == linuxcnc.INTERP_IDLE and s.queue == 0 and s.inpos

    def run_program(self, path, program_timeout, before_start):
        self.mode(linuxcnc.MODE_AUTO)
        self.c.program_open(path)
        self.c.wait_complete()
        # Coordinated mode: from here motion's world command (axis.L.pos-cmd)
        # is the planner's; in free mode it is not kept.
        self.wait(lambda s: s.motion_mode == linuxcnc.TRAJ_MODE_COORD, "coordinated mode")
        time.sleep(0.05)
        before_start()
        self.c.auto(linuxcnc.AUTO_RUN, 0)
        self.started = time.monotonic()
        # The run has begun once the interpreter leaves idle (or errors out).
        try:
            self.wait(lambda s: s.interp_state != linuxcnc.INTERP_IDLE or self.errors, "program start", 10)
        except TimeoutError:
            pass
        self.wait(lambda s: self.injected() and (self.idle(s) or s.task_state != linuxcnc.STATE_ON),
                  "program end", program_timeout)

    def injected(self):
        """Run the job's injected halcmd commands once their time has come."""
        if self.inject and time.monotonic() - self.started >= self.inject["after"]:
            for args in self.inject["halcmd"]:
                halcmd(*args)
            self.inject = None
        return self.inject is None

    def go(self, pose):
        z, a, b = pose
        self.c.mdi(f"G90 G1 F100000 Z{z!r} A{a!r} B{b!r}")
        self.c.wait_complete()
        time.sleep(0.02)
        self.wait(self.idle, f"move to {pose}")
        s = self.poll()
        return {
            "world_cmd": [s.position[2], s.position[3], s.position[4]],
            "world_fb": [s.actual_position[2], s.actual_position[3], s.actual_position[4]],
            "joint_cmd": [s.joint[i]["output"] for i in range(3)],
            "joint_fb": [s.joint[i]["input"] for i in range(3)],
        }


def halcmd(*args):
    return subprocess.run(["halcmd", *args], check=True, capture_output=True, text=True).stdout


def main():
    ini = sys.argv[sys.argv.index("-ini") + 1]
    path = ini_value(ini, "RPS3", "JOB")
    if not path or not os.path.exists(path):
        print(f"driver.py: no job file {path!r} ([RPS3]JOB): write one (see the docstring) "
              "or use `rps3 linuxcnc run`", file=sys.stderr)
        return
    with open(path) as f:
        job = json.load(f)
    result = {"errors": [], "machine_on": None, "poses": [], "servo_time": {}, "failure": None}
    machine = Machine(job.get("timeout", 300.0))
    machine.inject = job.get("inject")
    sampler = None
    try:
        machine.start(job.get("setup", ()))
        if job["mode"] == "poses":
            machine.mode(linuxcnc.MODE_MDI)
            for pose in job["poses"]:
                result["poses"].append(machine.go(pose))
        else:
            sampler = subprocess.Popen(["halsampler", "-t", "-c", "0", job["samples"]])
            time.sleep(0.3)  # halsampler attached before sampling starts
            machine.run_program(job["program"], job.get("timeout", 300.0),
                                lambda: halcmd("setp", "sampler.0.enable", "1"))
            time.sleep(0.05)  # a few periods at rest after the last move
            halcmd("setp", "sampler.0.enable", "0")
            # halsampler drains the FIFO before it is stopped; samples the
            # FIFO had no room for are counted here (halsampler's own sample
            # numbers do not show them).
            deadline = time.monotonic() + 30
            while int(halcmd("-s", "getp", "sampler.0.curr-depth").split()[0]) > 0 and time.monotonic() < deadline:
                time.sleep(0.05)
            result["sampler_overruns"] = int(halcmd("-s", "getp", "sampler.0.overruns").split()[0])
        for pin in ("time", "tmax"):
            name = f"rps3ccpm.0.update.{pin}"
            result["servo_time"][pin] = int(halcmd("-s", "getp", name).split()[0])
        result["servo_time"]["period_tmax"] = int(halcmd("-s", "getp", "servo-thread.tmax").split()[0])
    except Exception as exc:  # reported to the caller, LinuxCNC shuts down cleanly
        result["failure"] = f"{type(exc).__name__}: {exc}"
    finally:
        if sampler is not None:
            time.sleep(0.2)
            sampler.terminate()
            sampler.wait(10)
        try:
            s = machine.poll()
            result["machine_on"] = s.task_state == linuxcnc.STATE_ON
        except Exception:
            pass
        result["errors"] = machine.errors
        with open(job["result"], "w") as f:
            json.dump(result, f)


if __name__ == "__main__":
    main()
