#!/usr/bin/env bash
# One array task of deploy/slurm/submit.sh: shard $SLURM_ARRAY_TASK_ID of SHARDS.
#   shard.sbatch SHARDS TOTAL_SPP OUTDIR [render options…]
# A requeued or preempted task (Slurm sends SIGTERM first: pathlab writes its state and exits)
# resumes from the state it left.
#SBATCH --requeue
#SBATCH --signal=TERM@60
set -euo pipefail
SHARDS="$1"; TOTAL="$2"; OUT="$3"; shift 3
i="${SLURM_ARRAY_TASK_ID:?run by sbatch --array}"
A=$(( TOTAL * i / SHARDS ))
B=$(( TOTAL * (i + 1) / SHARDS ))
STATE="$OUT/shard-$i.state"
RESUME=()
[ -s "$STATE" ] && RESUME=(--resume "$STATE")
echo "shard $i of $SHARDS on $(hostname): samples $A..$B of $TOTAL"
exec "${PATHLAB:-pathlab}" render "$@" --spp "$TOTAL" --samples "$A..$B" \
    --checkpoint "$STATE" "${RESUME[@]}"
