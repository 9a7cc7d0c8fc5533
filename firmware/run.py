#!/usr/bin/env python3
"""Run rps3-core on QEMU's emulated servo MCUs and check it against the host.

Builds the harness in `firmware/` for the host and for each core, runs the
core's build on its MPS2 board under `-icount shift=0` (virtual time counts
instructions), compares every result value with the host's, and writes the
instruction, stack and code-size table to `target/firmware/budgets.md`
(and `budgets.json`, which `benches/report.py` reads).

Exit status: 0 when every core ran and every value matched; 1 otherwise.
Usage: firmware/run.py [--qemu-timeout SECONDS]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FIRMWARE = ROOT / "firmware"
TARGET = "thumbv7em-none-eabihf"

# name, QEMU board, QEMU CPU, rustc flags. The M4F build is the target's
# default (fpv4-sp-d16: single-precision FPU, f64 in software); the M7's
# `target-cpu=cortex-m7` turns on its FPv5 double-precision unit
# (fp-armv8d16, +fp64) — without it the M7 runs f64 in software too.
CORES = [
    ("cortex-m4f", "mps2-an386", "cortex-m4", "-C target-cpu=cortex-m4"),
    ("cortex-m7", "mps2-an500", "cortex-m7", "-C target-cpu=cortex-m7"),
]


def build(target_dir: Path, rustflags: str | None, target: str | None,
          binary: str = "rps3-firmware", features: str | None = None) -> Path:
    cmd = ["cargo", "build", "--release", "-q", "--target-dir", str(target_dir), "--bin", binary]
    if features:
        cmd += ["--features", features]
    env = dict(os.environ)
    env.pop("RUSTFLAGS", None)
    if target:
        cmd += ["--target", target]
    if rustflags:
        env["RUSTFLAGS"] = rustflags
    subprocess.run(cmd, cwd=FIRMWARE, env=env, check=True)
    sub = Path(target) / "release" if target else Path("release")
    return target_dir / sub / binary


def panic_paths(target_dir: Path, rustflags: str) -> list[str]:
    """The functions that call into core::panicking in the panic_never
    binary built with a plain panic handler (what the proof's link refuses)."""
    elf = build(target_dir, rustflags, TARGET, "panic_never", "find-panics")
    listing = subprocess.run(["llvm-objdump", "-d", "--demangle", "--no-show-raw-insn", str(elf)],
                             capture_output=True, text=True, check=True).stdout
    callers, fn = set(), ""
    for line in listing.splitlines():
        head = re.match(r"^[0-9a-f]+ <([^$].*)>:$", line)
        if head:
            fn = head.group(1)
        elif "\tbl" in line and "core::panicking" in line and not fn.startswith("core::"):
            callers.add(fn)
    return sorted(callers)


def parse(text: str) -> dict:
    out = {"value": {}, "count": {}, "stack": {}, "done": False, "errors": []}
    for line in text.splitlines():
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "value" and len(parts) == 4:
            out["value"][(parts[1], int(parts[2]))] = parts[3]
        elif parts[0] in ("count", "stack") and len(parts) == 3:
            out[parts[0]][parts[1]] = float(parts[2])
        elif parts[0] == "calibration":
            out["calibration"] = float(parts[1])
        elif parts[0] == "done":
            out["done"] = True
        elif parts[0] == "error":
            out["errors"].append(line)
    return out


def text_size(elf: Path) -> int:
    """Bytes of .text in the ELF (section header table, read with readelf)."""
    listing = subprocess.run(
        ["readelf", "-S", "-W", str(elf)], capture_output=True, text=True, check=True
    ).stdout
    for line in listing.splitlines():
        m = re.search(r"\]\s+\.text\s+\S+\s+[0-9a-f]+\s+[0-9a-f]+\s+([0-9a-f]+)", line)
        if m:
            return int(m.group(1), 16)
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--qemu-timeout", type=float, default=600.0)
    ap.add_argument("--find-panics", action="store_true",
                    help="list the functions whose panic paths keep panic_never from linking")
    args = ap.parse_args()
    if args.find_panics:
        for name, _, _, flags in CORES:
            for fn in panic_paths(ROOT / "target" / f"firmware-find-{name}", flags):
                print(f"{name}: {fn}")
        return 0
    if shutil.which("qemu-system-arm") is None:
        print("firmware: qemu-system-arm not found (apt-get install qemu-system-arm)", file=sys.stderr)
        return 1
    out_dir = ROOT / "target" / "firmware"
    out_dir.mkdir(parents=True, exist_ok=True)

    host_bin = build(ROOT / "target" / "firmware-host", None, None)
    host = parse(subprocess.run([str(host_bin)], capture_output=True, text=True, check=True).stdout)
    if not host["done"] or not host["value"]:
        print("firmware: the host run produced no values", file=sys.stderr)
        return 1

    ok = True
    runs = {}
    for name, board, cpu, flags in CORES:
        # The no-panic proof: panic_never links only if no panic path of the
        # per-cycle calls survives optimisation.
        proof: Path | None = None
        try:
            proof = build(ROOT / "target" / f"firmware-{name}", flags, TARGET, "panic_never")
            print(f"firmware: {name}: panic_never links (no panic path in the per-cycle calls)")
        except subprocess.CalledProcessError:
            print(f"firmware: {name}: panic_never does not link: a panic path survives "
                  "(firmware/run.py --find-panics lists where)", file=sys.stderr)
            ok = False
        elf = build(ROOT / "target" / f"firmware-{name}", flags, TARGET)
        cmd = [
            "qemu-system-arm", "-machine", board, "-cpu", cpu, "-nographic",
            "-monitor", "none", "-serial", "none",
            "-icount", "shift=0",
            "-semihosting-config", "enable=on,target=native",
            "-kernel", str(elf),
        ]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=args.qemu_timeout,
                                  stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            print(f"firmware: {name}: QEMU did not finish in {args.qemu_timeout} s", file=sys.stderr)
            ok = False
            continue
        (out_dir / f"{name}.txt").write_text(proc.stdout)
        run = parse(proc.stdout)
        run["text"] = text_size(elf)
        run["text_calls"] = text_size(proof) if proof else 0
        runs[name] = run
        if proc.returncode != 0 or not run["done"] or run["errors"]:
            print(f"firmware: {name}: exit {proc.returncode}; {run['errors']}", file=sys.stderr)
            ok = False
        mismatched = [k for k, v in host["value"].items() if run["value"].get(k) != v]
        if mismatched:
            ok = False
            for k in mismatched:
                print(f"firmware: {name}: {k[0]}[{k[1]}] = {run['value'].get(k)} on the MCU, "
                      f"{host['value'][k]} on the host", file=sys.stderr)
        else:
            print(f"firmware: {name}: {len(host['value'])} values bit-identical to the host")

    cases = list(dict.fromkeys(k for k, _ in host["value"]))
    lines = [
        "| call | " + " | ".join(f"{n} instructions | {n} stack (B)" for n in runs) + " |",
        "|---|" + "---|---|" * len(runs),
    ]
    for case in cases:
        cells = []
        for run in runs.values():
            cells.append(f"{run['count'].get(case, float('nan')):,.0f}".replace(",", " "))
            cells.append(f"{run['stack'].get(case, float('nan')):.0f}")
        lines.append(f"| {case} | " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("| binary | " + " | ".join(runs) + " |")
    lines.append("|---|" + "---|" * len(runs))
    lines.append("| .text of the harness (B) | " + " | ".join(str(r["text"]) for r in runs.values()) + " |")
    lines.append("| .text of every law and model in f32 and f64 (panic_never, B) | "
                 + " | ".join(str(r["text_calls"]) for r in runs.values()) + " |")
    table = "\n".join(lines) + "\n"
    (out_dir / "budgets.md").write_text(table)
    (out_dir / "budgets.json").write_text(json.dumps({
        name: {"count": run["count"], "stack": run["stack"], "text": run["text"],
               "text_calls": run["text_calls"], "calibration": run.get("calibration")}
        for name, run in runs.items()
    }, indent=1))
    print(table)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
