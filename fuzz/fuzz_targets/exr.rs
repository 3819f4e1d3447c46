//! OpenEXR images as `pathlab::output::read_exr` reads them (reference images, `compare`).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = pathlab::output::read_exr_bytes(data, "fuzz.exr");
});
