#![no_main]
//! Fuzz target: EXR depth frames. Any input must give Ok or a clear Err, never a panic or a hang.
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz-input");
    let _ = bodyfit::sensor::depth::DepthFrame::decode_exr(path, data);
});
