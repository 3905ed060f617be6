#![no_main]
//! Fuzz target: template landmark JSON. Any input must give Ok or a clear Err, never a panic or a hang.
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz-input");
    let _ = bodyfit::register::pipeline::parse_template_landmarks(path, data, 6500);
});
