#![no_main]
//! Fuzz target: OBJ meshes. Any input must give Ok or a clear Err, never a panic or a hang.
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz-input");
    let _ = bodyfit::io::obj::parse_obj(path, data);
});
