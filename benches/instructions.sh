#!/usr/bin/env bash
# Instructions per control cycle of every law, counted by callgrind: repeatable
# whatever else the machine runs (criterion's times are not, on a shared box).
# Usage: benches/instructions.sh [path/to/cycle_count]   (default: build it here)
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-}
if [ -z "$bin" ]; then
  cargo build --release -q -p rps3-core --example cycle_count
  bin=target/release/examples/cycle_count
fi
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" "$2" 2>&1 |
    awk '/Collected/ {print $4}'
}
n=20000
echo "| law | instructions per cycle |"
echo "|---|---|"
for law in open_loop pid ccs ccpm fc_ccs fc_ccpm hybrid; do
  a=$(count "$law" 0)
  b=$(count "$law" "$n")
  echo "| $law | $(( (b - a) / n )) |"
done
