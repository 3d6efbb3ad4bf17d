#!/bin/bash
# One shard of an ffp sweep per SLURM array task (docs/cluster.md).
# Submit with submit.sh, or by hand: sbatch --array=0-15 sweep_array.sbatch
#SBATCH --job-name=ffp-sweep
#SBATCH --cpus-per-task=8
#SBATCH --time=01:00:00
#SBATCH --output=ffp-sweep-%A_%a.log
set -euo pipefail
FFP=${FFP:-ffp}                       # the ffp binary (cargo build --release)
SPEC=${SPEC:-data/sweeps/anymal_b_lf.toml}
PARTS=${PARTS:-parts}                 # a folder every node can write
mkdir -p "$PARTS"
# rayon uses the cores SLURM gave the task.
export RAYON_NUM_THREADS=${SLURM_CPUS_PER_TASK:-${RAYON_NUM_THREADS:-1}}
# --array must start at 0: the task id is the shard index.
"$FFP" sweep "$SPEC" --quiet \
  --shard-from-env SLURM_ARRAY_TASK_ID/SLURM_ARRAY_TASK_COUNT \
  --out "$PARTS/part-${SLURM_ARRAY_TASK_ID}.ffpp"
