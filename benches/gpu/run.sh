#!/usr/bin/env bash
# The GPU check of issue 14, on a machine with a GPU (after benches/gpu/prepare.sh here): the
# adapter, `pathlab bench` on the Cornell box (and its glTF-materials twin), the dense benchmark
# scene and the million-triangle MetalRoughSpheresNoTextures, and the prepared test binaries on
# that adapter. Writes device.txt, bench.txt and tests.txt under $OUT (the device tool's output
# folder; /tmp/pathlab-gpu elsewhere) and exits non-zero if a test binary failed.
#
#   PATHLAB_ADAPTER=NVIDIA bash benches/gpu/run.sh     # the default adapter name: NVIDIA
#   PATHLAB_GPU_SPP=64 PATHLAB_ADAPTER=llvmpipe bash benches/gpu/run.sh   # a dry run on lavapipe
set -uo pipefail
cd "$(dirname "$0")/../.."
out=${OUT:-/tmp/pathlab-gpu}
mkdir -p "$out"
[ -d .gpu ] || { echo "run.sh: no .gpu/ (run benches/gpu/prepare.sh first)" >&2; exit 2; }

if ! ldconfig -p | grep -q libvulkan.so.1; then
    for f in .gpu/debs/*.deb; do dpkg -x "$f" /; done
    ldconfig
fi
icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
[ -f "$icd" ] && export VK_DRIVER_FILES=${VK_DRIVER_FILES:-$icd}
export PATHLAB_ADAPTER=${PATHLAB_ADAPTER:-NVIDIA}
spp=${PATHLAB_GPU_SPP:-1024}

work=$(mktemp -d)
for f in .gpu/pathlab.gz .gpu/tests/*.gz .gpu/scenes/*; do
    [ -f "$f" ] || continue
    rel=${f#.gpu/}
    mkdir -p "$work/$(dirname "$rel")"
    case $f in
    *.gz) gunzip -c "$f" >"$work/${rel%.gz}" ;;
    *) cp "$f" "$work/$rel" ;;
    esac
done
chmod +x "$work/pathlab" "$work"/tests/* 2>/dev/null
# The test binaries read tests/data and scenes/ under the path they were built in.
built=$(cat .gpu/manifest_dir)
if [ "$built" != "$PWD" ] && [ ! -e "$built" ]; then
    mkdir -p "$(dirname "$built")" && ln -s "$PWD" "$built"
fi
pl=$work/pathlab

{
    date -u
    nvidia-smi -L 2>/dev/null
    echo "PATHLAB_ADAPTER=$PATHLAB_ADAPTER"
    "$pl" info 2>&1
} >"$out/device.txt"

{
    echo "== pathlab bench --spp $spp (Cornell box and its glTF-materials twin)"
    "$pl" bench --spp "$spp" 2>&1
    if [ -f "$work/scenes/cornell-dense.gltf" ]; then
        echo "== pathlab bench cornell-dense.gltf --spp $spp --bsdf lambert"
        "$pl" bench "$work/scenes/cornell-dense.gltf" --spp "$spp" --bsdf lambert 2>&1
    fi
    echo "== pathlab bench MetalRoughSpheresNoTextures.glb --spp $((spp / 4))"
    "$pl" bench tests/data/MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb \
        --spp $((spp / 4)) 2>&1
} >"$out/bench.txt"

status=0
: >"$out/tests.txt"
for t in "$work"/tests/*; do
    name=$(basename "$t")
    start=$(date +%s)
    timeout 400 "$t" --test-threads 4 >"$work/$name.log" 2>&1
    rc=$?
    echo "== tests/$name.rs: exit $rc in $(($(date +%s) - start)) s" >>"$out/tests.txt"
    grep -E "^test |test result|panicked|assert" "$work/$name.log" >>"$out/tests.txt"
    [ "$rc" -eq 0 ] || status=1
done
cat "$out/tests.txt" | grep -E "^== |test result"
rm -rf "$work"
exit $status
