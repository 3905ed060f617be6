#![no_main]
//! Fuzz target: MATLAB level-5 .mat files. Any input must give Ok or a clear Err, never a panic or a hang.
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz-input");
    let _ = bodyfit::io::mat5::parse_mat(path, data);
});
