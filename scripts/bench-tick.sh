#!/usr/bin/env bash
# A report, not a test: the node's tick wake latency at 1 ms and 10 ms, side by side with
# cyclictest (Debian's rt-tests) at the same period, *interleaved*: short alternating slices of
# each over the same minutes, so that both see the same host. Gives the ratio of the p99s, the max
# as seen by both, the node's missed ticks in ppm of all role ticks against cyclictest's wakes
# later than one period, and the virtual clock's speed beside `simulate`'s.
# Usage: scripts/bench-tick.sh [SLICE_SECONDS] [ROUNDS]   (default 5 s × 6 rounds per period)
# VARIANTS="default;--phases staggered;--workers 2" runs each wake path in every round, in turn
# with cyclictest (default: the default alone).
# Writes target/bench/tick-latency.md and prints it.
set -euo pipefail
cd "$(dirname "$0")/.."
slice=${1:-5}
rounds=${2:-6}
if ! command -v cyclictest >/dev/null 2>&1; then
  echo "bench-tick: installing rt-tests (cyclictest)" >&2
  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq rt-tests >/dev/null
fi
cargo build --release -q
bin=target/release/emu-brake
mkdir -p target/bench/slices
out=target/bench/tick-latency.md
rm -f target/bench/slices/*
IFS=';' read -r -a variants <<< "${VARIANTS:-default}"
for ms in 1 10; do
  us=$((ms * 1000))
  for r in $(seq 1 "$rounds"); do
    echo "bench-tick: ${ms} ms, round $r of $rounds" >&2
    for v in "${!variants[@]}"; do
      args=${variants[$v]}
      [ "$args" = default ] && args=
      # shellcheck disable=SC2086
      RUST_LOG=error "$bin" run --bus virtual --clock real --tick-ms "$ms" --preset paper-tm-mmt --level 1N \
        --v0 300 --t-max "$slice" --rt-priority 80 $args --json > "target/bench/slices/node-$ms-$r-$v.json"
      cyclictest -m -p 80 -i "$us" -D "$slice" -q -h 20000 > "target/bench/slices/cyc-$ms-$r-$v.txt" 2>/dev/null || true
    done
  done
done
{
  echo "# Tick wake latency, interleaved ($(date -u +%F), $(nproc) cores, kernel $(uname -r))"
  echo
  echo "Per period: ${rounds} rounds of a ${slice} s node run, then a ${slice} s cyclictest run, alternating."
  echo "emu-brake: every role's tick (real clock, virtual bus, paper-tm-mmt: driver, CCU, 2 EBCUs,"
  echo "3 TCUs, vehicle; --rt-priority 80: SCHED_FIFO 80, mlockall). cyclictest: \`cyclictest -m -p 80"
  echo "-i PERIOD\` (one thread, SCHED_FIFO 80, mlockall)."
  echo
  python3 - "$rounds" "${VARIANTS:-default}" <<'PY'
import glob, json, sys
rounds = int(sys.argv[1])
variants = sys.argv[2].split(";")
def quant(hist, q):
    n = sum(hist.values())
    acc = 0
    for k in sorted(hist):
        acc += hist[k]
        if acc >= q * n:
            return k
    return float("nan")
print("| period | measure | wakes | p50 µs | p99 µs | max µs | late > 1 period (ppm) | p50 ratio | p99 ratio |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for ms, (v, variant) in ((ms, v) for ms in (1, 10) for v in enumerate(variants)):
    node, cyc, nmax, cmax, missed, nticks, cpu = {}, {}, 0.0, 0, 0, 0, []
    for r in range(1, rounds + 1):
        j = json.load(open(f"target/bench/slices/node-{ms}-{r}-{v}.json"))
        cpu.append(j["cpu_ms_per_node_s"])
        for us, c in j["latency_hist_us"]:
            node[us] = node.get(us, 0) + c
        nmax = max(nmax, j["latency_us"]["max"])
        missed += j["missed_ticks"]
        nticks += j["missed_ticks"] + sum(x["ticks"] for x in j["roles"])
        for line in open(f"target/bench/slices/cyc-{ms}-{r}-{v}.txt"):
            p = line.split()
            if len(p) == 2 and p[0].isdigit():
                cyc[int(p[0])] = cyc.get(int(p[0]), 0) + int(p[1])
            elif line.startswith("# Max Latencies:"):
                cmax = max(cmax, int(line.split(":")[1].split()[0]))
    if not cyc:
        print(f"| {ms} ms | cyclictest | 0 | - | - | - | - | - | (cyclictest did not run: it needs root for -p 80 and -m) |")
        continue
    cn = sum(cyc.values())
    clate = sum(c for us, c in cyc.items() if us >= ms * 1000)
    n50, n99, c50, c99 = quant(node, .5), quant(node, .99), quant(cyc, .5), quant(cyc, .99)
    cpu = sorted(cpu)[len(cpu) // 2]
    print(f"| {ms} ms | emu-brake `{variant}` ({cpu:.1f} ms CPU per node s) | {nticks} | {n50} | {n99} | {nmax:.0f} | {1e6 * missed / max(nticks, 1):.0f} (missed ticks) | {n50 / max(c50, 1):.2f} | {n99 / max(c99, 1):.2f} |")
    print(f"| {ms} ms | cyclictest | {cn} | {c50} | {c99} | {cmax} | {1e6 * clate / cn:.0f} | | |")
PY
  echo
  # The virtual clock beside `simulate`, for the same stop, run for run (the process's start is
  # in both: it is most of `simulate`'s time). Unpinned, and pinned to one core: unpinned, part of
  # a process's start and end runs on the other core beside it, which shortens `simulate`'s short
  # wall far more than `run`'s, so the two measures differ by half on this host.
  python3 - "$bin" <<'PY'
import os, resource, statistics, subprocess, sys, time
b, args = sys.argv[1], ["--preset", "paper-tm-mmt", "--level", "EB", "--v0", "120", "--json"]
last = max(os.sched_getaffinity(0))
def once(cmd, pin):
    pre = (lambda: os.sched_setaffinity(0, {last})) if pin else None
    r0, t0 = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True, preexec_fn=pre)
    wall, r1 = time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
rounds = {False: [], True: []}
for _ in range(20):
    for pin in (False, True):
        rounds[pin].append((once([b, "run", "--bus", "virtual", *args], pin), once([b, "simulate", *args], pin)))
med = lambda xs: statistics.median(xs)
for pin, pairs in rounds.items():
    rw, rc = med([p[0][0] for p in pairs]), med([p[0][1] for p in pairs])
    sw, sc = med([p[1][0] for p in pairs]), med([p[1][1] for p in pairs])
    # Each round's own ratio too: this host speeds up and slows down for minutes at a time, and
    # a round's two runs see the same phase of it.
    rr = med([p[0][0] / p[1][0] for p in pairs])
    how = f"pinned to CPU {last}" if pin else "unpinned"
    print(f"Virtual clock, {how}: `run --bus virtual` of paper-tm-mmt, EB from 120 km/h, against `simulate` of the "
          f"same stop, 20 runs each, interleaved (medians): wall {rw * 1e3:.1f} against {sw * 1e3:.1f} ms "
          f"({rw / sw:.1f}×; the median of the rounds' own ratios {rr:.1f}×), CPU {rc * 1e3:.1f} "
          f"against {sc * 1e3:.1f} ms ({rc / sc:.1f}×).")
PY
} | tee "$out"
