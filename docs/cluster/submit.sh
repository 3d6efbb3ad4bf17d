#!/bin/bash
# Submit a sharded ffp sweep to SLURM: N array tasks, then the merge.
# Usage: N=16 SPEC=data/sweeps/anymal_b_lf.toml TABLE=anymal_b_lf.ffpt ./submit.sh
set -euo pipefail
N=${N:-16}
here=$(dirname "$0")
array=$(sbatch --parsable --export=ALL --array=0-$((N - 1)) "$here/sweep_array.sbatch")
sbatch --export=ALL --dependency=afterok:"$array" "$here/merge.sbatch"
