#!/bin/bash
# A vrcsim parameter sweep as a Slurm array job: task I of N runs the I-th of N contiguous slices of the
# runs (`vrcsim sweep --shard I/N`); only shard 1 writes the CSV header, so the shards' files
# concatenated in order are the whole sweep, byte for byte (with --no-timing) what one machine writes.
#
#   sbatch --array=1-8 examples/slurm/sweep.sbatch    # 8 shards
#   cat sweep-shard-*.csv > sweep.csv                 # once all have finished (the names are
#                                                     # zero-padded, so the glob keeps their order)
#
# The binary is the release build of this repository (`cargo build --release --no-default-features`);
# set VRCSIM to its path if it is not on PATH.
#SBATCH --job-name=vrcsim-sweep
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=sweep-%A_%a.log

set -euo pipefail
VRCSIM=${VRCSIM:-vrcsim}
"$VRCSIM" sweep -s paper-fig11 \
    --grid formation.a=0.6:1.4:9 --grid formation.method=vrc,l-psi,consensus --seeds 4 \
    --threads "${SLURM_CPUS_PER_TASK:-1}" --no-timing \
    --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
    --csv "sweep-shard-$(printf %04d "$SLURM_ARRAY_TASK_ID").csv"
