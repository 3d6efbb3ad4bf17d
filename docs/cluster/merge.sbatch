#!/bin/bash
# Merge the parts of an ffp sweep into the table, after the array job
# (submit.sh makes it depend on the array with afterok).
#SBATCH --job-name=ffp-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:20:00
#SBATCH --output=ffp-merge-%j.log
set -euo pipefail
FFP=${FFP:-ffp}
PARTS=${PARTS:-parts}
TABLE=${TABLE:-anymal_b_lf.ffpt}
# merge checks that the parts are of one spec and cover it exactly once.
"$FFP" merge "$PARTS" --out "$TABLE"
"$FFP" dump "$TABLE"
