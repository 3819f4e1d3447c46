#!/usr/bin/env bash
# Renders the README's gallery of glTF sample models (tests/data, Khronos glTF-Sample-Assets;
# licences in tests/data/LICENSES.md) into docs/gallery/*.png. One command, from anywhere:
#   bash docs/gallery/make.sh
# Models without a light are lit by pathlab's default uniform white environment; the two whose
# point is glossy reflection and normal mapping are also shown under docs/gallery/sky.hdr (a sky
# with a sun, written by docs/gallery/sky.py), since a uniform sky shows neither.
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
export MESA_SHADER_CACHE_DIR="${MESA_SHADER_CACHE_DIR:-$PWD/target/mesa-shader-cache}"
P=target/release/pathlab
D=tests/data
out=docs/gallery
render() {
    local name=$1
    shift
    "$P" render "$@" --width 256 --height 256 --spp 256 -o "$out/$name.png"
}
render texture-coordinate-test "$D/TextureCoordinateTest/glTF-Embedded/TextureCoordinateTest.gltf"
render orientation-test "$D/OrientationTest/glTF-Embedded/OrientationTest.gltf"
render emissive-strength-test "$D/EmissiveStrengthTest/glTF-Binary/EmissiveStrengthTest.glb"
render box-vertex-colors "$D/BoxVertexColors/glTF-Embedded/BoxVertexColors.gltf"
render metal-rough-spheres "$D/MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb"
render metal-rough-spheres-sky "$D/MetalRoughSpheresNoTextures/glTF-Binary/MetalRoughSpheresNoTextures.glb" \
    --env "$out/sky.hdr"
render normal-tangent-mirror-sky "$D/NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb" \
    --env "$out/sky.hdr"
render cornell-box-materials scenes/cornell-box-materials.gltf
