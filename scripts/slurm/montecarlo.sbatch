#!/usr/bin/env bash
# One Slurm array task: one shard of a Monte-Carlo study. Submitted by scripts/slurm/submit.sh
# (which gives the array, the job name, the log files and the memory), as
#   sbatch --array=0-(N-1) montecarlo.sbatch KIND OUTDIR N [the study's options...]
# KIND is montecarlo (a draw CSV) or rare (`montecarlo rare`, a runs JSON).
# Task k writes OUTDIR/shard-(k+1)-of-N.{csv,json}, atomically (the CLI writes a temporary file
# and renames it), so a file that is there is whole: submit.sh --resume runs the ones that are not.
#SBATCH --cpus-per-task=1
#SBATCH --mem=500M
set -euo pipefail
kind=$1 out=$2 shards=$3
shift 3
i=$((SLURM_ARRAY_TASK_ID + 1))
bin=${EMU_BRAKE:-emu-brake}
# The studies run on every core they are given: on Slurm, the task's cores.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
case $kind in
  montecarlo) exec "$bin" montecarlo "$@" --shard "$i/$shards" --out "$out/shard-$i-of-$shards.csv" ;;
  rare) exec "$bin" montecarlo rare "$@" --shard "$i/$shards" --out "$out/shard-$i-of-$shards.json" ;;
  *) echo "montecarlo.sbatch: KIND '$kind': expected montecarlo or rare" >&2; exit 2 ;;
esac
