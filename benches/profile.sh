#!/usr/bin/env bash
# The wheel profile (fat LTO, one codegen unit, stripped) against the release
# profile: instructions per control cycle (callgrind, repeatable) and
# criterion medians of the same cycles (one run each, one after the other, on
# a shared machine). Prints a markdown section (make bench puts it into
# target/profile.md, which benches/report.py adds to REPORT.md).
set -euo pipefail
cd "$(dirname "$0")/.."
laws="pid ccs ccpm"
count() {
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$1" "$2" "$3" 2>&1 | awk '/Collected/ {print $4}'
}
per_cycle() {
  local a b n=20000
  a=$(count "$1" "$2" 0)
  b=$(count "$1" "$2" "$n")
  echo $(( (b - a) / n ))
}
median() { # criterion's median (the middle of its three numbers), ns
  awk '/time:/ {v=$5; u=$6; if (u=="µs") v*=1e3; else if (u=="ms") v*=1e6; else if (u=="ps") v/=1e3; print v}'
}
for p in release wheel; do
  cargo build --profile "$p" -q -p rps3-sim --example cycle_count
done
echo "## The wheel profile against the release profile"
echo
echo "One control cycle of each law (\`benches/profile.sh\`): instructions counted by callgrind, and criterion's"
echo "median of \`cycle/<law>\` built with each profile."
echo
echo "| law | instructions, release | instructions, wheel | ratio | criterion, release (ns) | criterion, wheel (ns) | ratio |"
echo "|---|---|---|---|---|---|---|"
for law in $laws; do
  r=$(per_cycle target/release/examples/cycle_count "$law")
  w=$(per_cycle target/wheel/examples/cycle_count "$law")
  cr=$(cargo bench -q -p rps3-benches --bench control -- "^cycle/$law\$" 2>/dev/null | median)
  cw=$(cargo bench -q --profile wheel -p rps3-benches --bench control -- "^cycle/$law\$" 2>/dev/null | median)
  awk -v l="$law" -v r="$r" -v w="$w" -v cr="$cr" -v cw="$cw" \
    'BEGIN {printf "| %s | %d | %d | %.3f | %.1f | %.1f | %.3f |\n", l, r, w, w / r, cr, cw, cw / cr}'
done
