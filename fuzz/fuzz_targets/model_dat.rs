#![no_main]
//! Fuzz target: the release's model.dat. Any input must give Ok or a clear Err, never a panic or a hang.
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz-input");
    let _ = bodyfit::model::humanshape::parse_model_dat(path, &String::from_utf8_lossy(data));
});
