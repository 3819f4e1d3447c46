//! Binary glTF (`.glb`): the container header, its chunk headers and the BIN chunk that
//! buffers[0] reads. Same entry point as `gltf_json`; only the seeds differ (GLB files), so the
//! mutations land in the container and binary data rather than in JSON text.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = pathlab::scene::gltf::load_slice(data, "fuzz.glb", None);
});
