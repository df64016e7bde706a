#!/usr/bin/env bash
# A report, not a test: the node's tick wake latency at 1 ms and 10 ms, side by side with
# cyclictest (Debian's rt-tests) at the same period for the same time, and the virtual clock's
# speed. Usage: scripts/bench-tick.sh [SECONDS]   (default 10 s per measurement)
# Writes target/bench/tick-latency.md and prints it.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-10}
if ! command -v cyclictest >/dev/null 2>&1; then
  echo "bench-tick: installing rt-tests (cyclictest)" >&2
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq rt-tests >/dev/null
fi
cargo build --release -q
bin=target/release/emu-brake
mkdir -p target/bench
out=target/bench/tick-latency.md
{
  echo "# Tick wake latency ($(date -u +%F), $(nproc) cores, kernel $(uname -r))"
  echo
  echo "Each row: ${secs} s. emu-brake: every role's tick (real clock, virtual bus, paper-tm-mmt:"
  echo "driver, CCU, 2 EBCUs, 3 TCUs, vehicle on 2 tokio workers; --rt-priority 80: SCHED_FIFO 80, mlockall)."
  echo "cyclictest:"
  echo "\`cyclictest -m -p 80 -i PERIOD -D ${secs}\` (one thread, SCHED_FIFO 80, mlockall)."
  echo
  echo "| period | measure | ticks | p50 µs | p99 µs | max µs | missed |"
  echo "| --- | --- | --- | --- | --- | --- | --- |"
  for ms in 1 10; do
    us=$((ms * 1000))
    j=$(RUST_LOG=error "$bin" run --bus virtual --clock real --tick-ms "$ms" --preset paper-tm-mmt --level 1N \
        --v0 300 --t-max "$secs" --rt-priority 80 --json)
    python3 - "$ms" "$j" <<'PY'
import json, sys
ms, j = sys.argv[1], json.loads(sys.argv[2])
l = j["latency_us"]
print(f"| {ms} ms | emu-brake | {l['ticks']} | {l['p50']:.0f} | {l['p99']:.0f} | {l['max']:.0f} | {j['missed_ticks']} |")
PY
    hist=$(mktemp)
    cyclictest -m -p 80 -i "$us" -D "$secs" -q -h 20000 > "$hist" 2>/dev/null || true
    python3 - "$ms" "$hist" <<'PY'
import sys
ms, path = sys.argv[1], sys.argv[2]
counts, mx = {}, None
for line in open(path):
    parts = line.split()
    if len(parts) == 2 and parts[0].isdigit():
        counts[int(parts[0])] = int(parts[1])
    elif line.startswith("# Max Latencies:"):
        mx = int(line.split(":")[1].split()[0])
n = sum(counts.values())
def q(p):
    acc, target = 0, p * n
    for k in sorted(counts):
        acc += counts[k]
        if acc >= target:
            return k
    return float("nan")
if n == 0:
    print(f"| {ms} ms | cyclictest | 0 | - | - | - | (cyclictest did not run: needs root for -p 80 and -m) |")
else:
    print(f"| {ms} ms | cyclictest | {n} | {q(0.5)} | {q(0.99)} | {mx} | |")
PY
    rm -f "$hist"
  done
  echo
  speed=$("$bin" demo --out-dir target/bench/demo --json | python3 -c '
import json, sys
d = json.load(sys.stdin)
x, t, w = d["virtual_speedup"], d["node"]["stop_time_s"], d["node"]["wall_s"]
print(f"{x:.0f}x ({t:.1f} s of train time in {w:.3f} s of wall time)")
')
  echo "Virtual clock (\`emu-brake demo\`: all roles, EB from 300 km/h): ${speed}."
} | tee "$out"
