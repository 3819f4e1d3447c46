#!/usr/bin/env bash
# The merge job of deploy/slurm/submit.sh: every shard's state into one image and state.
#   merge.sbatch OUTDIR
set -euo pipefail
OUT="$1"
exec "${PATHLAB:-pathlab}" merge "$OUT"/shard-*.state \
    -o "$OUT/merged.exr" -o "$OUT/merged.png" -o "$OUT/merged.state"
