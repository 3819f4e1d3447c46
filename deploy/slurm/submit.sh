#!/usr/bin/env bash
# Renders one image as a Slurm job array: one array task per sample range (a shard, `pathlab
# render --samples A..B --spp TOTAL`), then a merge job that starts when every shard succeeded
# (`sbatch --dependency=afterok`).
#
#   deploy/slurm/submit.sh SHARDS TOTAL_SPP OUTDIR [pathlab render options…]
#   e.g. deploy/slurm/submit.sh 8 4096 /shared/box scene.glb --width 1920 --height 1080
#
# Shard i of N renders samples TOTAL·i/N .. TOTAL·(i+1)/N − 1 of every pixel into
# OUTDIR/shard-i.state; the merge job writes OUTDIR/merged.{exr,png,state}. OUTDIR must be on
# a file system every node sees. Prints the two job ids (array, merge). PATHLAB names the
# binary (default: `pathlab` on the PATH); sbatch passes the environment on (--export=ALL).
# Extra sbatch options go in SBATCH_SHARD_OPTS / SBATCH_MERGE_OPTS (e.g. "--gres=gpu:1
# --partition=gpu").
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: $0 SHARDS TOTAL_SPP OUTDIR [render options…]" >&2; exit 2; }
SHARDS="$1"; TOTAL="$2"; OUT="$3"; shift 3
HERE="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$OUT"
# shellcheck disable=SC2086
ARRAY=$(sbatch --parsable --array="0-$((SHARDS - 1))" --job-name=pathlab-shard \
    --output="$OUT/shard-%a.log" ${SBATCH_SHARD_OPTS:-} \
    "$HERE/shard.sbatch" "$SHARDS" "$TOTAL" "$OUT" "$@")
ARRAY="${ARRAY%%;*}"
# shellcheck disable=SC2086
MERGE=$(sbatch --parsable --dependency="afterok:$ARRAY" --kill-on-invalid-dep=yes \
    --job-name=pathlab-merge --output="$OUT/merge.log" ${SBATCH_MERGE_OPTS:-} \
    "$HERE/merge.sbatch" "$OUT")
MERGE="${MERGE%%;*}"
echo "$ARRAY $MERGE"
