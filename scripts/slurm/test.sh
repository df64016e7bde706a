#!/usr/bin/env bash
# The Slurm test (docs/slurm.md): a single-node Slurm on this machine (munge, slurmctld and
# slurmd from Debian's packages, a generated slurm.conf for this host), a 4-task array and its
# merge for each kind of study, each merged report equal to a one-process run byte for byte,
# and a lost shard named by the merge and run again by submit.sh --resume.
# Only EMU_BRAKE_SKIP_SLURM=1 skips it, and it says so. It needs root (the daemons run as root,
# as ../shared/notes/slurm-on-this-machine.md checked) and stops every daemon it started.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ "${EMU_BRAKE_SKIP_SLURM:-}" = 1 ]; then
  echo "Slurm test SKIPPED: EMU_BRAKE_SKIP_SLURM=1"
  exit 0
fi
[ "$(id -u)" -eq 0 ] || { echo "slurm test: needs root to run munged, slurmctld and slurmd (or EMU_BRAKE_SKIP_SLURM=1 to skip it)" >&2; exit 1; }
bin=${EMU_BRAKE:-$PWD/target/release/emu-brake}
[ -x "$bin" ] || { echo "slurm test: no binary at $bin (cargo build --release)" >&2; exit 1; }
export EMU_BRAKE=$bin
tmp=$(mktemp -d /tmp/emu-slurm.XXXXXX)
trap 'scripts/slurm/local.sh down "$tmp"' EXIT
conf=$(scripts/slurm/local.sh up "$tmp") # an assignment, so that its failure ends the test
eval "$conf"

same() { # what, the merged file, the one-process file
  if cmp -s "$2" "$3"; then echo "ok: $1: the merge of 4 shards equals the one-process run byte for byte ($(wc -c < "$2") bytes)"
  else echo "FAIL: $1: the merge differs from the one-process run"; diff <(head -c 3000 "$2") <(head -c 3000 "$3") | head -20; exit 1; fi
}
# A report's figures: all but its name.
figures() { python3 -c 'import json, sys; r = json.load(open(sys.argv[1])); r.pop("study"); print(json.dumps(r, sort_keys=True, indent=1))' "$1"; }
r1=(--preset r1 --level 7N --v0 200 --study scripts/montecarlo-r1.toml)

# A Monte-Carlo study with an exceedance, in 4 shards.
mc=(montecarlo "${r1[@]}" --n 4000 --seed 11 --limit-m 1700 --limit-m 1950)
scripts/slurm/submit.sh montecarlo 4 "$tmp/mc" --wait -- "${mc[@]:1}"
"$bin" "${mc[@]}" --json > "$tmp/mc-one.json" 2>/dev/null
# The one process names itself; the merge names its files: compare the figures.
figures "$tmp/mc/report.json" > "$tmp/mc-merged.json"
figures "$tmp/mc-one.json" > "$tmp/mc-one-figures.json"
same "montecarlo" "$tmp/mc-merged.json" "$tmp/mc-one-figures.json"
[ -s "$tmp/mc/report.png" ] || { echo "FAIL: no report.png"; exit 1; }

# A shard lost: the merge names it; --resume runs it alone, and the report is the same again.
rm "$tmp/mc/shard-3-of-4.csv"
if "$bin" montecarlo merge "$tmp"/mc/shard-*.csv > /dev/null 2> "$tmp/missing.err"; then echo "FAIL: a merge without shard 3 passed"; exit 1; fi
grep -q "shard 3/4 missing" "$tmp/missing.err" || { echo "FAIL: the merge did not name shard 3/4:"; cat "$tmp/missing.err"; exit 1; }
echo "ok: the merge names the lost shard: $(cat "$tmp/missing.err")"
scripts/slurm/submit.sh --resume "$tmp/mc" --wait | tee "$tmp/resume.out"
grep -q "1 of 4 shards" "$tmp/resume.out" || { echo "FAIL: --resume did not run exactly the lost shard"; exit 1; }
figures "$tmp/mc/report.json" > "$tmp/mc-resumed.json"
same "montecarlo after --resume" "$tmp/mc-resumed.json" "$tmp/mc-one-figures.json"

# Subset simulation, 4 runs in 4 shards.
rare=("${r1[@]}" --limit-m 1950 --per-level 200 --runs 4 --seed 5)
scripts/slurm/submit.sh rare 4 "$tmp/rare" --wait -- "${rare[@]}"
"$bin" montecarlo rare "${rare[@]}" --json > "$tmp/rare-one.json" 2>/dev/null
same "montecarlo rare" "$tmp/rare/report.json" "$tmp/rare-one.json"

# A sweep's grid in 4 shards: the merged CSV is the one-process CSV.
sw=(--preset r1 --consists TM+MMT,TMM+M+M+MMT --levels 4N,7N,EB --v0 80:300:20)
scripts/slurm/submit.sh sweep 4 "$tmp/sweep" --wait -- "${sw[@]}"
"$bin" sweep "${sw[@]}" --out "$tmp/sweep-one.csv" 2>/dev/null
same "sweep" "$tmp/sweep/sweep.csv" "$tmp/sweep-one.csv"
echo "== Slurm test passed"
