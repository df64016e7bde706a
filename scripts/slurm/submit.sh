#!/usr/bin/env bash
# Runs a study on Slurm: a job array of N shards and a merge that waits for it (docs/slurm.md).
#   scripts/slurm/submit.sh KIND N OUTDIR [options] -- STUDY OPTIONS...
#   scripts/slurm/submit.sh --resume OUTDIR [options]
# KIND: montecarlo, rare (`montecarlo rare`) or sweep. The study's options are the command's own
# (without --shard and --out, which each task gets). Options:
#   --wait        return when the merge has ended, with its exit status
#   --mem M       memory per task (default 500M; docs/slurm.md gives what a shard needs)
#   --cpus C      cores per task (default 1)
#   --max-running K  at most K tasks at once (the array's %K)
# --resume reads OUTDIR/submitted (what the first submission wrote) and submits only the shards
# whose file is not there, and the merge again.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
usage() { echo "usage: submit.sh KIND N OUTDIR [--wait] [--mem M] [--cpus C] [--max-running K] -- STUDY OPTIONS... | submit.sh --resume OUTDIR [--wait]" >&2; exit 2; }
resume=0
if [ "${1:-}" = --resume ]; then
  resume=1 out=${2:-}
  [ -n "$out" ] && [ -f "$out/submitted" ] || { echo "submit.sh --resume: '$out/submitted' not found: expected the OUTDIR of an earlier submission" >&2; exit 2; }
  shift 2
  wait=0
  [ "${1:-}" = --wait ] && wait=1
  # The first submission's kind, shards, resources and study options, as it quoted them.
  source "$out/submitted"
else
  [ $# -ge 3 ] || usage
  kind=$1 shards=$2 out=$3
  shift 3
  case $kind in montecarlo | rare | sweep) ;; *) echo "submit.sh: KIND '$kind': expected montecarlo, rare or sweep" >&2; exit 2 ;; esac
  [[ $shards =~ ^[1-9][0-9]*$ ]] && [ "$shards" -le 100000 ] || { echo "submit.sh: N '$shards': expected 1 to 100000 shards" >&2; exit 2; }
  wait=0 mem=500M cpus=1 max_running=""
  while [ $# -gt 0 ] && [ "$1" != -- ]; do
    case $1 in
      --wait) wait=1 ;;
      --mem) mem=${2:?--mem needs a value}; shift ;;
      --cpus) cpus=${2:?--cpus needs a value}; shift ;;
      --max-running) max_running=${2:?--max-running needs a value}; shift ;;
      *) echo "submit.sh: option '$1': expected --wait, --mem, --cpus, --max-running or --" >&2; exit 2 ;;
    esac
    shift
  done
  [ "${1:-}" = -- ] || usage
  shift
  study=("$@")
  mkdir -p "$out/logs"
  out=$(cd "$out" && pwd)
  { declare -p kind shards mem cpus max_running study; } > "$out/submitted"
fi
bin=${EMU_BRAKE:-$(command -v emu-brake || echo "$here/../../target/release/emu-brake")}
[ -x "$bin" ] || { echo "submit.sh: no emu-brake binary at '$bin' (cargo build --release, or set EMU_BRAKE)" >&2; exit 2; }
export EMU_BRAKE=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")

# The tasks to run: all of them, or on --resume the ones whose file is missing.
todo=()
for k in $(seq 0 $((shards - 1))); do
  i=$((k + 1))
  if [ $resume = 1 ] && { [ -e "$out/shard-$i-of-$shards.csv" ] || [ -e "$out/shard-$i-of-$shards.json" ]; }; then continue; fi
  todo+=("$k")
done
# The merge takes the study's limits (a montecarlo report's exceedances).
limits=()
for ((j = 0; j < ${#study[@]}; j++)); do
  if [ "${study[j]}" = --limit-m ] && [ $kind = montecarlo ]; then limits+=(--limit-m "${study[j + 1]}"); fi
done
deps=""
script=montecarlo.sbatch
[ $kind = sweep ] && script=sweep.sbatch
if [ ${#todo[@]} -gt 0 ]; then
  list=$(IFS=,; echo "${todo[*]}")
  [ -n "$max_running" ] && list="$list%$max_running"
  array=$(sbatch --parsable --job-name="emu-$kind" --array="$list" --mem="$mem" --cpus-per-task="$cpus" \
    --output="$out/logs/shard-%a.log" --export=ALL "$here/$script" "$kind" "$out" "$shards" "${study[@]}")
  array=${array%%;*}
  deps="--dependency=afterok:$array"
  echo "submitted array $array: ${#todo[@]} of $shards shards of $kind into $out"
else
  echo "every shard's file is in $out: only the merge"
fi
w=()
[ $wait = 1 ] && w=(--wait)
merge=$(sbatch --parsable --job-name="emu-$kind-merge" $deps --kill-on-invalid-dep=yes "${w[@]}" \
  --output="$out/logs/merge.log" --export=ALL "$here/merge.sbatch" "$kind" "$out" "$shards" "${limits[@]}") || {
  rc=$?; echo "the merge failed (exit $rc): $out/logs/merge.log" >&2; cat "$out/logs/merge.log" >&2 || true; exit $rc; }
echo "submitted merge ${merge%%;*} (after the array): the report goes to $out/report.txt"
