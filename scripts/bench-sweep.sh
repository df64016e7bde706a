#!/usr/bin/env bash
# A report, not a test: 10 000 stops of a 16-car consist (R2, TM+MT ×4) at dt = 10 ms through
# `emu-brake sweep` on every core: 8 levels (1N..7N, EB) × 250 speeds (100..349 km/h) × 5 loads.
# Usage: scripts/bench-sweep.sh    Writes target/bench/sweep.md and prints it, and writes it into
# docs/bench/sweep.md under a header of the date, the host and the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bench-page.sh
cargo build --release -q
mkdir -p target/bench
out=target/bench/sweep.md
run() {
  local levels=$1
  local start end
  start=$(date +%s.%N)
  target/release/emu-brake sweep --preset r2 --consists TM+MT+TM+MT+TM+MT+TM+MT --levels "$levels" \
    --v0 100:349:1 --load AW0,AW1,AW2,AW3,5 --dt 0.01 --out target/bench/sweep.csv 2>/dev/null
  end=$(date +%s.%N)
  local rows
  rows=$(($(wc -l < target/bench/sweep.csv) - 1))
  python3 -c "import sys; r, s = int(sys.argv[1]), float(sys.argv[3]) - float(sys.argv[2]); print(f'| {sys.argv[4]} | {r} | {s:.2f} | {r / s:.0f} |')" "$rows" "$start" "$end" "$levels"
}
{
  echo "# sweep: 16-car consist, dt = 10 ms, $(nproc) cores ($(date -u +%F))"
  echo
  echo "| levels | stops | wall s | stops/s |"
  echo "| --- | --- | --- | --- |"
  run "1N..7N,EB"
  # Two levels × 250 speeds × 5 loads = 2500 stops; four of these make 10 000.
  run "7N,EB"
} | tee "$out"
bench_page sweep "\`sweep\` (\`scripts/bench-sweep.sh\`)" "$out" \
  "the sweep: [Plots, the EN 14531 cross-check, sweeps](../simulate.md#plots-the-en-14531-cross-check-sweeps)"
