#!/usr/bin/env bash
# Prepares the GPU check (issue 14: throughput and the tests on a desktop GPU) on this machine:
# builds the release binary and a set of test binaries, strips and compresses them into .gpu/
# (kept out of git through .git/info/exclude), with the Vulkan loader's package and the dense
# benchmark scene, for `benches/gpu/run.sh` on a machine that has a GPU but no Rust toolchain
# (the workplace's `device` tool: carry `.gpu`, run `bash benches/gpu/run.sh`).
#
#   bash benches/gpu/prepare.sh            # then, on the GPU machine: bash benches/gpu/run.sh
#
# PATHLAB_GPU_TESTS names the test binaries (tests/NAME.rs) to take along; the default is the
# set whose kernels a GPU's wider subgroups and flushed denormals could break, within the 64 MiB
# the device tool carries. The whole suite does not fit: each test binary is 13-16 MB stripped.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$PWD
mkdir -p .git/info
grep -qx '/.gpu/' .git/info/exclude 2>/dev/null || echo '/.gpu/' >>.git/info/exclude
rm -rf .gpu
mkdir -p .gpu/tests .gpu/debs .gpu/scenes

cargo build --release
cp target/release/pathlab .gpu/pathlab
strip .gpu/pathlab

tests=${PATHLAB_GPU_TESTS:-gpu_traversal brute_force estimators golden render adaptive bsdf_kernel sampler environment texture_render}
for t in $tests; do
    exe=$(cargo test --release --no-run --test "$t" --message-format=json 2>/dev/null |
        python3 -c 'import json, sys
for line in sys.stdin:
    m = json.loads(line)
    if m.get("reason") == "compiler-artifact" and m.get("executable") and "test" in m["target"]["kind"]:
        print(m["executable"])')
    [ -n "$exe" ] || { echo "prepare: no test binary for tests/$t.rs" >&2; exit 1; }
    cp "$exe" ".gpu/tests/$t"
    strip ".gpu/tests/$t"
done
# The test binaries find tests/data and scenes/ through the path they were built in.
echo "$root" >.gpu/manifest_dir

# The Vulkan loader (the GPU machine has the driver, not always the loader).
(cd .gpu/debs && apt-get download libvulkan1 >/dev/null)

# The dense benchmark scene of ../shared/bench (cornell_scene.py), when it has been made here.
dense=${PATHLAB_DENSE_SCENE:-$HOME/.cache/pathlab-bench/cornell-dense.gltf}
if [ -f "$dense" ]; then
    cp "$dense" "${dense%.gltf}.bin" .gpu/scenes/
else
    echo "prepare: no dense scene at $dense (../shared/bench/setup.sh makes it); run.sh skips it" >&2
fi

gzip -9 .gpu/pathlab .gpu/tests/* .gpu/scenes/*.bin 2>/dev/null || true
# The device tool carries the working tree and .gpu together, at most 64 MiB.
size=$((($(du -sb .gpu | cut -f1) + $(git ls-files -z | xargs -0 du -cb | tail -1 | cut -f1)) / 1048576))
echo "prepare: .gpu and the working tree: $size MiB"
[ "$size" -lt 62 ] || { echo "prepare: over the 64 MiB the device tool carries" >&2; exit 1; }
