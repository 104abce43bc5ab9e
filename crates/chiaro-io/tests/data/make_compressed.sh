#!/usr/bin/env bash
# Makes the meshopt-compressed test models in gltf/*/glTF-Meshopt* from the
# Khronos samples in ../shared/assets/gltf-samples with gltfpack 1.3 (npm):
#   npm install --prefix /tmp/gltfpack gltfpack@1.3.0
#   GLTFPACK=/tmp/gltfpack/node_modules/.bin/gltfpack bash make_compressed.sh
# Each output is a .glb (< 25 KB). tests/gltf_compressed.rs renders each
# against its uncompressed original. gltfpack's node.js build has no WebP or
# BasisU encoder, so no texture is recompressed here.
set -euo pipefail
cd "$(dirname "$0")"
gltfpack=${GLTFPACK:-gltfpack}
samples=${SAMPLES:-../../../../../shared/assets/gltf-samples}
pack() { # source, output, gltfpack options
    local src=$1 out=$2
    shift 2
    mkdir -p "$(dirname "$out")"
    "$gltfpack" -i "$samples/$src" -o "$out" "$@"
}
# EXT_meshopt_compression (vertex codec v0, no filters), 14-bit positions.
pack Box/glTF/Box.gltf gltf/Box/glTF-Meshopt/Box.glb -c
# EXT, higher compression: OCTAHEDRAL normals, float positions through the EXPONENTIAL filter.
pack Box/glTF/Box.gltf gltf/Box/glTF-Meshopt-Exp/Box.glb -cc -vpf
# KHR_meshopt_compression (vertex codec v1), OCTAHEDRAL normals, quantized uvs (KHR_texture_transform).
pack BoxTextured/glTF-Binary/BoxTextured.glb gltf/BoxTextured/glTF-Meshopt/BoxTextured.glb -cc -ce khr
# KHR, with the COLOR filter on COLOR_0.
pack VertexColorTest/glTF-Binary/VertexColorTest.glb gltf/VertexColorTest/glTF-Meshopt/VertexColorTest.glb -cc -ce khr
