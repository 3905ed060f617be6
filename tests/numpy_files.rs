//! Files written by numpy itself in the layouts numpy users produce (Fortran order,
//! big-endian, bool), read back exactly. `scripts/test.sh` writes them with the pinned numpy
//! (`scripts/numpy_cases.py`) and points `BODYFIT_NUMPY_CASES` at them; the byte-level
//! cases below run everywhere.

use bodyfit::io::npy::{decode_npy, NpyArray, NpyData};
use std::path::{Path, PathBuf};

fn read(dir: &Path, name: &str) -> NpyArray {
    let p = dir.join(name);
    let bytes = std::fs::read(&p).unwrap();
    decode_npy(&p, name, &bytes).unwrap()
}

/// The reference array: arange(24).reshape(2, 3, 4) * 0.5 - 3 in C order.
fn reference() -> Vec<f64> {
    (0..24).map(|i| i as f64 * 0.5 - 3.0).collect()
}

fn cases() -> Option<PathBuf> {
    match std::env::var_os("BODYFIT_NUMPY_CASES") {
        Some(d) => Some(PathBuf::from(d)),
        None => {
            eprintln!("BODYFIT_NUMPY_CASES unset: numpy-written cases skipped (scripts/test.sh runs them)");
            None
        }
    }
}

#[test]
fn numpy_written_arrays_read_in_c_order() {
    let Some(dir) = cases() else { return };
    let r = reference();
    for name in ["c_f8.npy", "fortran_f8.npy", "big_f8.npy"] {
        let a = read(&dir, name);
        assert_eq!(a.shape, vec![2, 3, 4], "{name}");
        assert_eq!(a.data, NpyData::F64(r.clone()), "{name}");
    }
    // a[0].astype(float32).T: shape (4, 3), element (i, j) = a[0, j, i].
    let t = read(&dir, "transposed_f4.npy");
    assert_eq!(t.shape, vec![4, 3]);
    let want: Vec<f32> = (0..4)
        .flat_map(|i| (0..3).map(move |j| (4 * j + i) as f32 * 0.5 - 3.0))
        .collect();
    assert_eq!(t.data, NpyData::F32(want));
    let i4 = read(&dir, "big_i4.npy");
    assert_eq!(
        i4.data,
        NpyData::I64(r.iter().map(|x| (x * 2.0) as i64).collect())
    );
    let u2 = read(&dir, "big_fortran_u2.npy");
    assert_eq!(u2.shape, vec![2, 3, 4]);
    assert_eq!(
        u2.data,
        NpyData::I64(r.iter().map(|x| (x + 4.0) as i64).collect())
    );
    let b = read(&dir, "bool.npy");
    assert_eq!(
        b.data,
        NpyData::U8(r.iter().map(|&x| u8::from(x > 0.0)).collect())
    );
    let s = read(&dir, "big_U.npy");
    assert_eq!(s.data, NpyData::Str(vec!["hip".into(), "knee_l".into()]));
}

#[test]
fn a_model_resaved_by_numpy_in_fortran_order_and_big_endian_is_the_same_model() {
    let Some(dir) = cases() else { return };
    let ours = bodyfit::model::file::read_model(Path::new("fixtures/models/broad.npz")).unwrap();
    let theirs = bodyfit::model::file::read_model(&dir.join("model_fortran.npz")).unwrap();
    assert!(ours == theirs, "the re-saved model differs");
}

/// An `.npy` of `descr`, `fortran_order` and `shape` over `body`.
fn npy(descr: &str, fortran: bool, shape: &str, body: &[u8]) -> Vec<u8> {
    let f = if fortran { "True" } else { "False" };
    let mut h = format!("{{'descr': '{descr}', 'fortran_order': {f}, 'shape': {shape}, }}");
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut v = b"\x93NUMPY\x01\x00".to_vec();
    v.extend((h.len() as u16).to_le_bytes());
    v.extend(h.as_bytes());
    v.extend(body);
    v
}

#[test]
fn fortran_big_endian_and_bool_bytes() {
    let p = Path::new("case.npy");
    // Fortran order (2, 3): storage is column by column.
    let col: Vec<u8> = [1.0f64, 4.0, 2.0, 5.0, 3.0, 6.0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let a = decode_npy(p, "f", &npy("<f8", true, "(2, 3)", &col)).unwrap();
    assert_eq!(a.data, NpyData::F64(vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
    let be: Vec<u8> = [1.5f32, -2.0]
        .iter()
        .flat_map(|x| x.to_be_bytes())
        .collect();
    let a = decode_npy(p, "b", &npy(">f4", false, "(2,)", &be)).unwrap();
    assert_eq!(a.data, NpyData::F32(vec![1.5, -2.0]));
    let a = decode_npy(p, "bool", &npy("|b1", false, "(3,)", &[1, 0, 1])).unwrap();
    assert_eq!(a.data, NpyData::U8(vec![1, 0, 1]));
    // Still refused, with the dtype named: complex numbers and a bad order flag.
    let e = decode_npy(p, "c", &npy("<c16", false, "(1,)", &[0; 16])).unwrap_err();
    assert!(e.to_string().contains("<c16"), "{e}");
    let mut bad = npy("<f8", false, "(1,)", &[0; 8]);
    let at = bad.windows(5).position(|w| w == b"False").unwrap();
    bad[at..at + 5].copy_from_slice(b"Maybe");
    let e = decode_npy(p, "o", &bad).unwrap_err();
    assert!(e.to_string().contains("fortran_order"), "{e}");
}
