#!/usr/bin/env bash
# One Slurm array task: one shard of a sweep's grid. Submitted by scripts/slurm/submit.sh, as
#   sbatch --array=0-(N-1) sweep.sbatch sweep OUTDIR N [the sweep's options...]
# Task k writes OUTDIR/shard-(k+1)-of-N.csv atomically (a temporary file renamed), so a file
# that is there is whole: submit.sh --resume runs the ones that are not.
#SBATCH --cpus-per-task=1
#SBATCH --mem=500M
set -euo pipefail
out=$2 shards=$3
shift 3
i=$((SLURM_ARRAY_TASK_ID + 1))
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
exec "${EMU_BRAKE:-emu-brake}" sweep "$@" --shard "$i/$shards" --out "$out/shard-$i-of-$shards.csv"
