#!/usr/bin/env bash
# A report, not a test: the node's tick wake latency at 1 ms and 10 ms, side by side with
# cyclictest (Debian's rt-tests) at the same period, *interleaved*: short alternating slices of
# each over the same minutes, so that both see the same host. Gives the ratio of the p99s, the max
# as seen by both, the node's missed ticks in ppm of all role ticks against the periods
# cyclictest skipped, the wakes later than a period by both, and the virtual clock's speed
# beside `simulate`'s.
# Usage: scripts/bench-tick.sh [SLICE_SECONDS] [ROUNDS]   (default 5 s × 6 rounds per period)
# VARIANTS="default;--phases aligned;--tick-source sync" runs each wake path in every round, in turn
# with cyclictest (default: the default alone).
# Writes target/bench/tick-latency.md and prints it, and writes it into docs/bench/tick.md under
# a header of the date, the host and the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bench-page.sh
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
# paper-tm-mmt's roles: staggered, each wakes the process once a period.
roles=8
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
    # Staggered, the roles wake the process $roles times a period, and a vCPU woken that
    # often is not put to sleep by its host between wakes: cyclictest at the same wake rate is
    # the like-for-like anchor for that wake path.
    if [[ "${VARIANTS:-default}" == *staggered* || "${VARIANTS:-default}" == *default* ]]; then
      cyclictest -m -p 80 -i "$((us / roles))" -D "$slice" -q -h 20000 > "target/bench/slices/rate-$ms-$r.txt" 2>/dev/null || true
    fi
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
  python3 - "$rounds" "${VARIANTS:-default}" "$roles" <<'PY'
import glob, json, sys
rounds = int(sys.argv[1])
variants = sys.argv[2].split(";")
roles = int(sys.argv[3])
def quant(hist, q):
    n = sum(hist.values())
    acc = 0
    for k in sorted(hist):
        acc += hist[k]
        if acc >= q * n:
            return k
    return float("nan")
# Two counts of lateness, each for both. A host stall of D at period P gives cyclictest one wake
# later than a period (it skips the periods it slept through) and the node D/P - 1 missed ticks
# at every role: the issue's comparison, missed ticks against late wakes, weighs the same stall
# D/P times over against the node. Like with like: ticks missed against the periods cyclictest
# skipped (each wake of latency L skipped floor(L/P)), and wakes past a period against wakes past
# a period.
print("| period | measure | wakes | p50 µs | p99 µs | max µs | missed ticks / skipped periods (ppm) | wakes > 1 period (ppm) | p50 ratio | p99 ratio |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
def cyclic(paths):
    """cyclictest's histogram over its slices, its max and its overflows (wakes past 20 ms)."""
    hist, top, over = {}, 0, 0
    for path in paths:
        for line in open(path):
            p = line.split()
            if len(p) == 2 and p[0].isdigit():
                hist[int(p[0])] = hist.get(int(p[0]), 0) + int(p[1])
            elif line.startswith("# Max Latencies:"):
                top = max(top, int(line.split(":")[1].split()[0]))
            elif line.startswith("# Histogram Overflows:"):
                over += int(line.split(":")[1].split()[0])
    return hist, top, over
for ms, (v, variant) in ((ms, v) for ms in (1, 10) for v in enumerate(variants)):
    node, nmax, missed, nticks, cpu, nwakes, npast = {}, 0.0, 0, 0, [], 0, 0
    for r in range(1, rounds + 1):
        j = json.load(open(f"target/bench/slices/node-{ms}-{r}-{v}.json"))
        cpu.append(j["cpu_ms_per_node_s"])
        for us, c in j["latency_hist_us"]:
            node[us] = node.get(us, 0) + c
        nmax = max(nmax, j["latency_us"]["max"])
        missed += j["missed_ticks"]
        nticks += j["missed_ticks"] + sum(x["ticks"] for x in j["roles"])
        nwakes += j["latency_us"]["ticks"]
        npast += j["latency_us"].get("wakes_past_period", 0)
    cyc, cmax, cover = cyclic(f"target/bench/slices/cyc-{ms}-{r}-{v}.txt" for r in range(1, rounds + 1))
    if not cyc:
        print(f"| {ms} ms | cyclictest | 0 | - | - | - | - | - | (cyclictest did not run: it needs root for -p 80 and -m) |")
        continue
    cn = sum(cyc.values()) + cover
    clate = sum(c for us, c in cyc.items() if us >= ms * 1000) + cover
    # A wake beyond the histogram (20 ms) skipped at least its range's periods.
    cskip = sum(c * (us // (ms * 1000)) for us, c in cyc.items()) + cover * (20000 // (ms * 1000))
    n50, n99, c50, c99 = quant(node, .5), quant(node, .99), quant(cyc, .5), quant(cyc, .99)
    cpu = sorted(cpu)[len(cpu) // 2]
    print(f"| {ms} ms | emu-brake `{variant}` ({cpu:.1f} ms CPU per node s) | {nticks} role ticks, {nwakes} wakes | {n50} | {n99} | {nmax:.0f} | {1e6 * missed / max(nticks, 1):.0f} (missed ticks) | {1e6 * npast / max(nwakes, 1):.0f} | {n50 / max(c50, 1):.2f} | {n99 / max(c99, 1):.2f} |")
    print(f"| {ms} ms | cyclictest | {cn} | {c50} | {c99} | {cmax} | {1e6 * cskip / (cn + cskip):.0f} (skipped periods) | {1e6 * clate / cn:.0f} | | |")
    rate, rmax, _ = cyclic(glob.glob(f"target/bench/slices/rate-{ms}-*.txt"))
    # The default is staggered (a timer a role, role i of n at i/n of the tick).
    staggered = "staggered" in variant or variant == "default"
    if staggered and rate:
        r50, r99 = quant(rate, .5), quant(rate, .99)
        print(f"| {ms} ms | cyclictest at {ms * 1000 // roles} µs, the staggered roles' wake rate | {sum(rate.values())} | {r50} | {r99} | {rmax} | | | {n50 / max(r50, 1):.2f} | {n99 / max(r99, 1):.2f} |")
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
bench_page tick "the tick's wake latency (\`scripts/bench-tick.sh\`)" "$out" \
  "what it measures: [Timing on this machine](../node.md#timing-on-this-machine)" \
  "Variants: ${VARIANTS:-default}; ${rounds} rounds of ${slice} s slices."
