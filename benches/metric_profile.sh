#!/usr/bin/env bash
# Where a run with the true contour metric spends its instructions: the
# criterion group run_7s_1khz's runs counted by callgrind (repeatable, unlike
# time), and callgrind's inclusive counts of the run's parts. Prints a
# markdown section (make bench puts it into target/metric_profile.md, which
# benches/report.py adds to REPORT.md).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p rps3-sim --example run_profile
bin=target/release/examples/run_profile
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
count() { # instructions of `run_profile MODE N`, callgrind's output kept as $out/MODE.N
  valgrind --tool=callgrind --callgrind-out-file="$out/$1.$2" "$bin" "$1" "$2" 2>&1 | awk '/Collected/ {print $4}'
}
runs=3
for mode in bare off metrics; do
  echo "$mode $(count "$mode" 1) $(count "$mode" $((runs + 1)))"
done > "$out/totals"
callgrind_annotate --inclusive=yes "$out/metrics.$((runs + 1))" > "$out/inclusive"
cycles=$("$bin" metrics 1)
python3 - "$out/totals" "$out/inclusive" "$runs" "$cycles" <<'EOF'
import re
import sys

totals_path, inclusive_path, runs, cycles = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
per_run = {}
for line in open(totals_path):
    mode, one, more = line.split()
    per_run[mode] = (int(more) - int(one)) / runs
# The parts: callgrind's inclusive count of each function (the largest of
# its lines: the function itself, not a line of another that inlines it).
parts = [
    ("the controller (`Servo::step_on_path`: the law, its forward kinematics of the readings)",
     r"Controller<T>>::step_on_path\b"),
    ("the true pose (`Simulator::true_pose`: the truth model's certified Newton step)",
     r"Simulator<K,C,P,T>::true_pose\b"),
    ("the nearest path point (`PathIndex::track`)", r"PathIndex::track\b"),
    ("the plant (`ArxPlant::step`)", r"ArxPlant as rps3_sim::sim::plant::Plant>::step\b"),
]
inclusive = [(int(m.group(1).replace(",", "")), m.group(2))
             for m in re.finditer(r"^\s*([\d,]+) \([ \d.]+%\)\s+(.*)$", open(inclusive_path).read(), re.M)]
run_total = max((n for n, name in inclusive if re.search(r"Scenario<T>::run\b", name)), default=0)
bare, off, metrics = per_run["bare"], per_run["off"], per_run["metrics"]
print("## Where a metrics run spends its instructions (`benches/metric_profile.sh`)")
print()
print(f"The runs of `run_7s_1khz` (trajectory 2, CCPM, the ARX legs, {cycles} cycles at 1 kHz), counted by "
      f"callgrind: the same binary and input give the same count whatever else the machine runs. Per run: "
      f"{runs + 1} runs less one, over {runs}. *off* is the metrics run's scenario with `path_metrics = false`.")
print()
print("| run | instructions per run | per cycle | against ccpm_arx |")
print("|---|---|---|---|")
for label, n in [("ccpm_arx (the simulator into the null sink)", bare),
                 ("the scenario, path_metrics = false", off),
                 ("ccpm_arx_metrics (the scenario into the IAE accumulator)", metrics)]:
    print(f"| {label} | {n / 1e6:.2f} M | {n / cycles:.0f} | {n / bare:.3f} |")
print()
print(f"The metrics run's parts ({runs + 1} runs; callgrind's inclusive counts, the functions each calls included):")
print()
print("| part | instructions per cycle | share of the run |")
print("|---|---|---|")
rest = run_total
for label, pattern in parts:
    n = max((c for c, name in inclusive if re.search(pattern, name)), default=0)
    rest -= n
    print(f"| {label} | {n / ((runs + 1) * cycles):.0f} | {n / run_total:.1%} |")
print(f"| the rest (the reference, the sensor, the loop and its record, the IAE sums, the path cells) "
      f"| {rest / ((runs + 1) * cycles):.0f} | {rest / run_total:.1%} |")
EOF
