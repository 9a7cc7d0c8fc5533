#!/usr/bin/env bash
# Instructions per control cycle of every law (and per dynamics call), counted by callgrind: repeatable
# whatever else the machine runs (criterion's times are not, on a shared box).
# Usage: benches/instructions.sh [BIN [BASELINE_BIN]]
#   BIN defaults to this tree's rps3-sim example cycle_count (built here); with
#   BASELINE_BIN (the same example built on another commit) the table compares.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-}
base=${2:-}
if [ -z "$bin" ]; then
  cargo build --release -q -p rps3-sim --example cycle_count
  bin=target/release/examples/cycle_count
fi
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$1" "$2" "$3" 2>&1 |
    awk '/Collected/ {print $4}'
}
per_cycle() {
  local a b n=20000
  a=$(count "$1" "$2" 0)
  b=$(count "$1" "$2" "$n")
  echo $(( (b - a) / n ))
}
if [ -n "$base" ]; then
  echo "| cycle or call | baseline | this | ratio |"
  echo "|---|---|---|---|"
else
  echo "| cycle or call | instructions |"
  echo "|---|---|"
fi
# Control cycles of every law, then one call of each dynamics function.
for law in open_loop pid ccs ccpm fc_ccs fc_ccpm hybrid virtual_work newton_euler forward_dynamics; do
  this=$(per_cycle "$bin" "$law")
  if [ -n "$base" ]; then
    old=$(per_cycle "$base" "$law")
    echo "| $law | $old | $this | $(awk -v a="$this" -v b="$old" 'BEGIN {printf "%.3f", a / b}') |"
  else
    echo "| $law | $this |"
  fi
done
