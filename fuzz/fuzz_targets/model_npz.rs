#![no_main]
//! Fuzz target: model .npz files. Any input must give Ok or a clear Err, never a panic or a hang.
use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let path = Path::new("fuzz-input");
    let _ = bodyfit::io::npy::Npz::from_reader(path, std::io::Cursor::new(data)).and_then(|z| bodyfit::model::file::from_npz(path, &z));
});
