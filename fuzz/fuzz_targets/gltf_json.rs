//! glTF JSON text (`.gltf`), buffers carried inside it as `data:` URIs, so the accessor, buffer
//! view and sparse checks see fuzzed binary data too. Seeds: the repository's `.gltf` files with
//! their external buffers embedded (see ../README.md).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // No base directory: a file naming an external buffer is an error, never a disk read.
    let _ = pathlab::scene::gltf::load_slice(data, "fuzz.gltf", None);
});
