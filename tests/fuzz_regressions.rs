//! Every parser on hostile input: the fuzz targets' parsers (see `fuzz/`, `scripts/fuzz.sh`)
//! fed hand-made malformed files and every input saved under `fuzz/regressions/TARGET/`
//! (crashes found by fuzzing become files there). Each must return an error or a value,
//! never panic, and huge declared sizes must be refused before anything is allocated.

use bodyfit::io::npy::Npz;
use std::path::Path;

fn png16(w: u32, h: u32, idat: &[u8]) -> Vec<u8> {
    fn crc(data: &[u8]) -> u32 {
        let mut c = 0xffff_ffffu32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    let chunk = |t: &[u8], b: &[u8]| {
        let mut v = (b.len() as u32).to_be_bytes().to_vec();
        let mut tb = t.to_vec();
        tb.extend_from_slice(b);
        v.extend_from_slice(&tb);
        v.extend_from_slice(&crc(&tb).to_be_bytes());
        v
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[16, 0, 0, 0, 0]);
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    out.extend(chunk(b"IHDR", &ihdr));
    out.extend(chunk(b"IDAT", idat));
    out.extend(chunk(b"IEND", b""));
    out
}

/// Run every parser on `data`; none may panic.
fn all_parsers(data: &[u8]) {
    let p = Path::new("hostile-input");
    let _ = bodyfit::sensor::depth::DepthFrame::decode_png(p, data, 1000.0);
    let _ = bodyfit::sensor::depth::DepthFrame::decode_exr(p, data);
    let _ = bodyfit::io::ply::parse_ply(p, data);
    let _ = bodyfit::io::obj::parse_obj(p, data);
    let _ = bodyfit::sensor::lnd::parse_landmarks(p, data, false);
    let _ = bodyfit::sensor::lnd::parse_landmarks(p, data, true);
    let _ = bodyfit::model::humanshape::parse_model_dat(p, &String::from_utf8_lossy(data));
    let _ = bodyfit::io::mat5::parse_mat(p, data);
    let _ = Npz::from_reader(p, std::io::Cursor::new(data))
        .and_then(|z| bodyfit::model::file::from_npz(p, &z));
    let _ = bodyfit::sensor::camera::Intrinsics::parse(p, data);
    let _ = bodyfit::register::pipeline::parse_template_landmarks(p, data, 6500);
}

#[test]
fn huge_declared_sizes_are_refused_before_allocating() {
    let p = Path::new("huge.png");
    let e =
        bodyfit::sensor::depth::DepthFrame::decode_png(p, &png16(100_000, 100_000, b""), 1000.0)
            .expect_err("a 100000 x 100000 PNG must be refused")
            .to_string();
    assert!(e.contains("huge.png"), "{e}");
    let e = bodyfit::io::ply::parse_ply(
        Path::new("big.ply"),
        b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nend_header\n",
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("big.ply"), "{e}");
    let e =
        bodyfit::model::humanshape::parse_model_dat(Path::new("model.dat"), "99999999999 1 1 1\n")
            .err()
            .unwrap()
            .to_string();
    assert!(e.contains("model.dat"), "{e}");
}

#[test]
fn malformed_inputs_never_panic() {
    let cases: Vec<Vec<u8>> = vec![
        vec![],
        b"\0\0\0\0".to_vec(),
        png16(4, 4, b"not zlib"),
        png16(0, 0, b""),
        b"ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n1\n2\n3 0 1 9\n".to_vec(),
        b"ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty double x\nproperty list int int idx\nend_header\n\x01".to_vec(),
        b"v 1 2 3\nf 1 2 99999999999999999999\nf -5 0 1\n".to_vec(),
        b"AUX =\n1 0 0 0 1e400 nan inf Sellion\nEND =\n".to_vec(),
        b"{\"landmarks\": {\"a\": [1, 2]}, \"units\": \"mm\"}".to_vec(),
        b"{\"width\": 18446744073709551615, \"height\": 1, \"intrinsic_matrix\": [1,0,0,0,1,0,0,0,1]}".to_vec(),
        b"{\"Sellion\": -1}".to_vec(),
        b"MATLAB 5.0 MAT-file".iter().copied().chain(std::iter::repeat_n(0u8, 200)).collect(),
        b"PK\x03\x04garbage".to_vec(),
        b"3 1 1 4\n0 0 0 1 1\n".to_vec(),
        b"\x76\x2f\x31\x01\x02\x00\x00\x00".to_vec(), // EXR magic, truncated header
    ];
    for c in &cases {
        all_parsers(c);
    }
    // Truncations of real fixture files at many points.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for f in [
        "fixtures/kinect/F1/intrinsics.json",
        "fixtures/scans/S01/scan.lnd",
        "fixtures/kinect/F1/front.exr",
        "fixtures/kinect/F1/front.png",
        "fixtures/kinect/F1/truth_rest.ply",
    ] {
        let data = std::fs::read(root.join(f)).unwrap();
        for k in 0..24 {
            all_parsers(&data[..data.len() * k / 24]);
        }
    }
}

#[test]
fn saved_fuzz_findings_stay_fixed() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/regressions");
    let mut n = 0;
    if let Ok(targets) = std::fs::read_dir(&dir) {
        for t in targets.flatten() {
            for f in std::fs::read_dir(t.path()).into_iter().flatten().flatten() {
                all_parsers(&std::fs::read(f.path()).unwrap());
                n += 1;
            }
        }
    }
    eprintln!("{n} saved fuzz inputs replayed");
}
