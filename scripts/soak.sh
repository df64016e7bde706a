#!/usr/bin/env bash
# The soak (issue 15): the node on the real clock at a 1 ms tick, one 7N stop from 100 km/h
# (validation-4m4t) after another for MINUTES (default 60), timeouts of 30 ms, each with a seeded babbler at
# 1 000 frames/s on one of the five safety IDs in turn and a log of bad frames injected. A
# report, not a test: it prints, for each application, the stop against the first, the missed
# and late ticks, the E2E classes, the forged frames acted on and the process's memory at the
# start and the end of the run; and in all, the panics (there must be none).
#
#   scripts/soak.sh [MINUTES]        (SOAK_OUT: where the runs' reports go; target/soak)
#
# It exits 1 on a panic, a failed run or a forged frame acted on; missed ticks are reported.
set -euo pipefail
minutes=${1:-60}
case $minutes in '' | *[!0-9.]*) echo "soak: MINUTES '$minutes' is not a number" >&2; exit 2 ;; esac
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
out=${SOAK_OUT:-$top/target/soak}
mkdir -p "$out"
rm -f "$out"/run-*.json "$out"/run-*.err
# SOAK_BUILT=1: the binary is built already (the full suite, whose clippy holds cargo's lock).
[ "${SOAK_BUILT:-}" = 1 ] || cargo build --release --locked -q
# Its own copy: a rebuild during a long soak does not change the binary under test.
cp "$top/target/release/emu-brake" "$out/emu-brake"
emu=$out/emu-brake

# Bad frames every few seconds: a corrupted BrakeCommand, a replayed DriverCommand, an unknown
# ID, a 29-bit frame and an error frame (bus-off).
inject=$out/inject.log
: > "$inject"
for s in 2 7 12 17 22; do
  printf '(%d.000000) vcan0 181#FF0108\n(%d.100000) vcan0 201#000000\n(%d.200000) vcan0 7AB#DEADBEEF\n(%d.300000) vcan0 00000080#00\n(%d.400000) vcan0 20000040#0000000000000000\n' \
    "$s" "$s" "$s" "$s" "$s" >> "$inject"
done

ids=(BrakeCommand DriverCommand UnitBrakeCommand_02 ElectricBrakeFeedback_02 VehicleMotion)
end=$(python3 -c "import time; print(time.time() + $minutes * 60)")
i=0
failed=0
while :; do
  now=$(date +%s.%N)
  if [ "$i" -gt 0 ] && python3 -c "import sys; sys.exit(0 if $now >= $end else 1)"; then break; fi
  i=$((i + 1))
  id=${ids[$(((i - 1) % ${#ids[@]}))]}
  # Timeouts of 30 ms, as the default 10 ms tick's 3 cycles: 3 ticks of 1 ms is shorter than a
  # time-sharing host's stalls (a rig would set it in ms).
  if ! "$emu" run --clock real --tick-ms 1 --timeout-ticks 30 --preset validation-4m4t --v0 100 --level 7N \
      --babble "$id:1000@1" --babble-seed "$i" --inject "$inject" --json \
      > "$out/run-$i.json" 2> "$out/run-$i.err"; then
    failed=$((failed + 1))
  fi
  echo "soak: application $i ($id babbling) done" >&2
done

python3 - "$out" "$i" "$minutes" <<'PY'
import glob, json, os, sys
out, n, minutes = sys.argv[1], int(sys.argv[2]), sys.argv[3]
rows, panics, forged, bad = [], 0, 0, 0
for k in range(1, n + 1):
    err = open(os.path.join(out, f"run-{k}.err"), errors="replace").read()
    panics += err.count("panicked")
    try:
        j = json.load(open(os.path.join(out, f"run-{k}.json")))
    except Exception:
        bad += 1
        continue
    forged += j["forged_acted"]
    rows.append((k, j))
if not rows:
    print("soak: no run finished"); sys.exit(1)
x0 = rows[0][1]["stop_distance_m"]
print(f"soak: {len(rows)} applications in {minutes} min, real clock, 1 ms tick, 30 ms timeouts, validation-4m4t 7N from 100 km/h")
print("| # | babbler on | stop, m | vs first, % | missed ticks | late ticks | E2E rejected | timeouts | forged acted | RSS start → end, kB |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
ids = ["BrakeCommand", "DriverCommand", "UnitBrakeCommand_02", "ElectricBrakeFeedback_02", "VehicleMotion"]
for k, j in rows:
    e = j["e2e_rejections"]
    rej = sum(v for c, v in e.items() if c not in ("timed_out", "lost_frames"))
    x = j["stop_distance_m"]
    print(f"| {k} | {ids[(k - 1) % 5]} | {x:.1f} | {100 * (x - x0) / x0:+.2f} | {j['missed_ticks']} | {j['late_ticks']} | {rej} | {e['timed_out']} | {j['forged_acted']} | {j['rss_kb']['start']} → {j['rss_kb']['end']} |")
xs = [j["stop_distance_m"] for _, j in rows]
print(f"stops: {min(xs):.1f} to {max(xs):.1f} m (first {x0:.1f} m); missed ticks in all {sum(j['missed_ticks'] for _, j in rows)}; "
      f"RSS at the end of the first run {rows[0][1]['rss_kb']['end']} kB, of the last {rows[-1][1]['rss_kb']['end']} kB")
print(f"panics: {panics}; runs without a report: {bad}; forged frames acted on: {forged}")
sys.exit(1 if panics or bad or forged else 0)
PY
rc=$?
[ "$failed" -eq 0 ] || { echo "soak: $failed runs failed (see $out/run-*.err)" >&2; exit 1; }
exit $rc
