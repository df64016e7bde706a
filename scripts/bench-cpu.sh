#!/usr/bin/env bash
# A report, not a test: the node's CPU per second of node time, and the frames each role
# receives per tick, for three trains at a 10 ms tick, natively on the virtual bus: on the
# virtual clock (the whole run as fast as it goes) and on the real clock (what a rig's host pays).
# With OLD=path/to/an/earlier/emu-brake the two builds run interleaved, run for run, and the
# report gives the ratio; NEW_ARGS are given to the new build's runs (e.g. "--workers 2").
# Usage: [OLD=…] [NEW_ARGS=…] scripts/bench-cpu.sh [REAL_SECONDS] [REPEATS]
# Writes target/bench/cpu.md and prints it, and writes it into docs/bench/cpu.md under a header
# of the date, the host and the commit.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/bench-page.sh
real_s=${1:-10}
repeats=${2:-3}
cargo build --release -q
new=target/release/emu-brake
mkdir -p target/bench
python3 - "$new" "${OLD:-}" "$real_s" "$repeats" "${NEW_ARGS:-}" <<'PY' | tee target/bench/cpu.md
import json, os, resource, subprocess, sys
new, old, real_s, repeats = sys.argv[1], sys.argv[2], float(sys.argv[3]), int(sys.argv[4])
new_args = sys.argv[5].split()
trains = [
    ("paper-tm-mmt, EB from 120 km/h", ["--preset", "paper-tm-mmt", "--level", "EB", "--v0", "120"]),
    ("validation-4m4t, 7N from 100 km/h", ["--preset", "validation-4m4t", "--level", "7N", "--v0", "100"]),
    ("TMM+MMT ×4 (24 cars), EB from 120 km/h", ["--preset", "paper-tm-mmt", "--consist", "TMM+MMT+TMM+MMT+TMM+MMT+TMM+MMT", "--level", "EB", "--v0", "120"]),
]
def run(binary, args):
    if binary == new and "--clock" in args:
        args = args + new_args
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    out = subprocess.run([binary, "run", "--json"] + args, capture_output=True, text=True,
                         env=dict(os.environ, RUST_LOG="error"), check=True).stdout
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    j = json.loads(out)
    node_s = j["node_time_s"]
    per_tick = {r["name"]: r["port"]["received"] / max(r["ticks"], 1) for r in j["roles"]}
    return cpu / max(node_s, 1e-9), per_tick, j["frames"]["received"]
bins = [("new", new)] + ([("old", old)] if old else [])
def interleaved(args):
    """Each build's median run (by CPU) of `args`, the builds taking turns run for run."""
    results = {label: [] for label, _ in bins}
    for _ in range(repeats):
        for label, b in bins:
            results[label].append(run(b, args))
    return {label: sorted(rs, key=lambda r: r[0])[len(rs) // 2] for label, rs in results.items()}
print("# CPU per second of node time, and frames received per role per tick")
print()
print(f"`emu-brake run --bus virtual`, 10 ms tick; each figure the median of {repeats} runs"
      + (", the two builds interleaved run for run." if old else "."))
print(f"Real clock: {real_s:.0f} s of node time (`--t-max`). CPU = user + sys of the process."
      + (f" The new build's real-clock runs with `{' '.join(new_args)}`." if new_args else ""))
print()
print("| train | clock | build | CPU ms per node s | ratio new/old | received per role per tick (min–max) | received |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for name, args in trains:
    for clock, extra in (("virtual", []), ("real", ["--clock", "real", "--t-max", str(real_s)])):
        med = interleaved(args + extra)
        for label, _ in bins:
            cpu, per_tick, received = med[label]
            ratio = f"{med['new'][0] / med['old'][0]:.2f}" if old and label == "new" else ""
            lo, hi = min(per_tick.values()), max(per_tick.values())
            print(f"| {name} | {clock} | {label} | {cpu * 1000:.1f} | {ratio} | {lo:.1f}–{hi:.1f} | {received} |")
# Where a real-clock tick's CPU goes: the same run with fewer of its roles (those left out are
# expected on the bus, so the ones here run on as their timeouts make them). On a VM a wake costs
# far more than its instructions, and this shows how much of it a process pays with one role.
print()
print("Real clock, paper-tm-mmt, with some roles only (the new build; median of the same runs):")
print()
print("| roles | CPU ms per node s | per tick, µs |")
print("| --- | --- | --- |")
paper = trains[0][1] + ["--clock", "real", "--t-max", str(real_s)]
for roles in ("driver", "driver,ccu", "driver,ccu,ebcu", "all"):
    extra = [] if roles == "all" else ["--roles", roles]
    cpus = sorted(run(new, paper + extra)[0] for _ in range(repeats))
    cpu = cpus[len(cpus) // 2]
    print(f"| {roles} | {cpu * 1000:.1f} | {cpu * 1e6 / 100:.0f} |")
# The same work at a tenth of the sleep: the longer a process sleeps on a VM, the colder its
# wake, and at 10 ms that cost, not the roles' work, is most of a tick's CPU. At 1 ms the ratio
# between the builds is the work's.
print()
print("Real clock, paper-tm-mmt, per tick at a 1 ms and a 10 ms tick (builds interleaved as above):")
print()
print("| tick | build | CPU ms per node s | per tick, µs | ratio new/old |")
print("| --- | --- | --- | --- | --- |")
for ms in (1, 10):
    med = {label: r[0] for label, r in interleaved(paper + ["--tick-ms", str(ms)]).items()}
    for label, _ in bins:
        ratio = f"{med['new'] / med['old']:.2f}" if old and label == "new" else ""
        print(f"| {ms} ms | {label} | {med[label] * 1000:.1f} | {med[label] * 1e3 * ms:.0f} | {ratio} |")
PY
note=
[ -n "${OLD:-}" ] && note="The old build: \`$OLD\`. "
[ -n "${NEW_ARGS:-}" ] && note+="The new build's real-clock runs: \`$NEW_ARGS\`."
bench_page cpu "CPU per node second (\`scripts/bench-cpu.sh\`)" target/bench/cpu.md \
  "what it measures: [Timing on this machine](../node.md#timing-on-this-machine)" "$note"
