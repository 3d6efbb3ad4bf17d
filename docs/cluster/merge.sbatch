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
SPEC=${SPEC:-data/sweeps/anymal_b_lf.toml}
# merge checks that the parts are of one spec and cover it exactly once;
# with the spec it also calibrates the grid boxes' error bounds (a few
# exact solves per box), as the unsplit sweep does.
"$FFP" merge "$PARTS" --out "$TABLE" --spec "$SPEC"
"$FFP" dump "$TABLE"
