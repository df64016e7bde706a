#!/usr/bin/env bash
# A report, not a test: `montecarlo`'s stops per second on R1's study (7N from 200 km/h,
# scripts/montecarlo-r1.toml) on 1 core and on every core (RAYON_NUM_THREADS), interleaved
# round by round so that the host's noise falls on both alike, and the parallel efficiency
# (stops/s on C cores over C × stops/s on 1 core) of each round and overall.
# Usage: scripts/bench-montecarlo.sh [ROUNDS] [STOPS]   (default 5 rounds of 20 000 stops)
# Writes target/bench/montecarlo.md, prints it, and writes docs/bench/montecarlo.md under a
# header of the date, the host and the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bench-page.sh
rounds=${1:-5} n=${2:-20000} cores=$(nproc)
cargo build --release -q
mkdir -p target/bench
out=target/bench/montecarlo.md
one() { # threads seed -> stops/s
  local t0 t1
  t0=$(date +%s.%N)
  RAYON_NUM_THREADS=$1 target/release/emu-brake montecarlo --preset r1 --level 7N --v0 200 \
    --study scripts/montecarlo-r1.toml --n "$n" --seed "$2" > /dev/null 2>&1
  t1=$(date +%s.%N)
  python3 -c "import sys; print(f'{int(sys.argv[1]) / (float(sys.argv[3]) - float(sys.argv[2])):.1f}')" "$n" "$t0" "$t1"
}
rows=() s1=() sc=()
for r in $(seq 1 "$rounds"); do
  # Alternate which goes first, so that neither always runs on a cold or a warm host.
  if [ $((r % 2)) = 1 ]; then a=$(one 1 "$r"); b=$(one "$cores" "$r"); else b=$(one "$cores" "$r"); a=$(one 1 "$r"); fi
  s1+=("$a") sc+=("$b")
  rows+=("| $r | $a | $b | $(python3 -c "print(f'{$b / ($cores * $a):.2f}')") |")
  echo "round $r: 1 core $a stops/s, $cores cores $b stops/s" >&2
done
{
  echo "# montecarlo: stops per second, 1 and $cores cores, interleaved ($(date -u +%F))"
  echo
  echo "R1, 7N from 200 km/h, scripts/montecarlo-r1.toml, $n stops a run (a run is a process: its"
  echo "start and its report are in the time), seed = the round. Efficiency: stops/s on $cores cores"
  echo "over $cores × stops/s on 1 core."
  echo
  echo "| round | 1 core stops/s | $cores cores stops/s | efficiency |"
  echo "| --- | --- | --- | --- |"
  printf '%s\n' "${rows[@]}"
  python3 - "$cores" "${s1[*]}" "${sc[*]}" <<'PY'
import statistics as st, sys
c = int(sys.argv[1]); a = [float(x) for x in sys.argv[2].split()]; b = [float(x) for x in sys.argv[3].split()]
ma, mb = st.median(a), st.median(b)
print(f"| median | {ma:.1f} | {mb:.1f} | {mb / (c * ma):.2f} |")
print()
print(f"At the median, 1e6 stops take {1e6 / mb / 60:.1f} min on {c} cores; 1e8, brute force for P about 1e-6, {1e8 / mb / 3600:.1f} h.")
PY
} | tee "$out"
bench_page montecarlo "\`montecarlo\` (\`scripts/bench-montecarlo.sh\`)" "$out" \
  "the study: [Monte-Carlo](../montecarlo.md), on Slurm: [Slurm](../slurm.md)"
