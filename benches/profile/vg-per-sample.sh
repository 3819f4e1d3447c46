#!/bin/bash
# Instructions per sample of a render kernel, independent of the machine's load: callgrind
# counts of two renders (8 and VG_SPP spp at 16×16, default 24) differenced over the extra
# samples (4,096 by default; cheap kernels want more, e.g. VG_SPP=136). A
# first run under valgrind fills its own Mesa cache (LLVM JITs the AVX2 path there), so each
# count is of a warm run. Counts include lavapipe's worker threads (about ±0.3% between runs).
#
# usage: benches/profile/vg-per-sample.sh BINARY [SCENE] [render options...]
#   e.g. benches/profile/vg-per-sample.sh target/release/pathlab \
#          ~/.cache/pathlab-bench/cornell-dense.gltf --bsdf lambert
set -euo pipefail
bin=$(realpath "$1"); shift
scene=()
if [ $# -gt 0 ]; then scene=("$1"); shift; fi
out=$(mktemp -d)
export MESA_SHADER_CACHE_DIR=${VG_MESA_CACHE:-$HOME/.cache/pathlab-vg-mesa}
count() {
  local spp=$1; shift
  valgrind --tool=callgrind --smc-check=all-non-file --callgrind-out-file="$out/cg" \
    "$bin" render "${scene[@]}" --width 16 --height 16 --spp "$spp" "$@" -o "$out/x.png" 2>&1 >/dev/null \
    | grep -o 'refs: *[0-9,]*' | tr -d ', ' | cut -d: -f2
}
count 8 "$@" >/dev/null  # fills the cache
spp=${VG_SPP:-24}
a=$(count 8 "$@")
b=$(count "$spp" "$@")
echo "$(( (b - a) / (256 * (spp - 8)) )) instructions per sample ($a at 8 spp, $b at $spp spp)"
rm -rf "$out"
