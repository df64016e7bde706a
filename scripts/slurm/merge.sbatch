#!/usr/bin/env bash
# The merge after a study's array (submit.sh gives it --dependency=afterok:ARRAY), as
#   sbatch merge.sbatch KIND OUTDIR N [--limit-m D ...]
# It joins OUTDIR/shard-*-of-N.* into the report of one process: OUTDIR/report.txt and
# report.json (and for montecarlo the figure report.png; for a sweep OUTDIR/sweep.csv, the
# one-process CSV byte for byte). A missing shard makes it fail, naming the shard.
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
set -euo pipefail
kind=$1 out=$2 shards=$3
shift 3
bin=${EMU_BRAKE:-emu-brake}
files=()
for i in $(seq 1 "$shards"); do
  for f in "$out/shard-$i-of-$shards.csv" "$out/shard-$i-of-$shards.json"; do
    [ -e "$f" ] && files+=("$f")
  done
done
[ ${#files[@]} -gt 0 ] || { echo "merge: no shard files in $out" >&2; exit 1; }
case $kind in
  montecarlo)
    "$bin" montecarlo merge "${files[@]}" "$@" --plot "$out/report.png" > "$out/report.txt"
    "$bin" montecarlo merge "${files[@]}" "$@" --json > "$out/report.json" ;;
  rare)
    "$bin" montecarlo rare-merge "${files[@]}" > "$out/report.txt"
    "$bin" montecarlo rare-merge "${files[@]}" --json > "$out/report.json" ;;
  sweep) "$bin" sweep merge "${files[@]}" --out "$out/sweep.csv" ;;
  *) echo "merge.sbatch: KIND '$kind': expected montecarlo, rare or sweep" >&2; exit 2 ;;
esac
echo "merged ${#files[@]} shards into $out"
