//! Import of the authors' release layout (model.dat + MATLAB level-5 files), from files the
//! tests write in that layout, and its errors.

use bodyfit::io::mat5::{encode_mat, parse_mat, read_mat_var};
use bodyfit::model::humanshape::{export_humanshape, import_humanshape, parse_model_dat};
use bodyfit::model::synthetic::synthetic_model;
use bodyfit::model::Pose;
use std::path::Path;

fn err<T: std::fmt::Debug>(r: bodyfit::Result<T>) -> String {
    r.expect_err("expected an error").to_string()
}

#[test]
fn release_layout_round_trips_through_import() {
    let dir = tempfile::tempdir().unwrap();
    let m = synthetic_model(12, 3);
    export_humanshape(&m, dir.path()).unwrap();
    let back = import_humanshape(dir.path()).unwrap();
    assert_eq!(back.n_vertices(), m.n_vertices());
    assert_eq!(back.n_components(), 12);
    assert_eq!(back.faces, m.faces);
    assert_eq!(back.mean, m.mean);
    assert_eq!(back.basis, m.basis);
    assert_eq!(back.eigenvalues, m.eigenvalues);
    assert_eq!(back.n_joints(), 25);
    assert_eq!(back.n_pose(), 30);
    assert_eq!(back.skeleton.joints[15].name, "left_elbow");
    // The regions come back from the dominant bones (ties at blend rings may differ).
    let same = back
        .regions
        .iter()
        .zip(&m.regions)
        .filter(|(a, b)| a == b)
        .count();
    assert!(same as f64 > 0.95 * m.n_vertices() as f64, "{same}");
    // The same body in the same pose.
    let shape: Vec<f64> = (0..12).map(|k| m.eigenvalues[k].sqrt() * 0.5).collect();
    let mut pose = Pose::zero(25);
    pose.angles
        .iter_mut()
        .enumerate()
        .for_each(|(k, a)| *a = 0.05 * k as f64);
    let a = m.posed(&shape, &pose);
    let b = back.posed(&shape, &pose);
    let worst = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst}");
}

#[test]
fn without_eigenvectors_the_import_is_a_pose_only_model() {
    let dir = tempfile::tempdir().unwrap();
    let m = synthetic_model(4, 3);
    export_humanshape(&m, dir.path()).unwrap();
    std::fs::remove_file(dir.path().join("evectors.mat")).unwrap();
    std::fs::remove_file(dir.path().join("evalues.mat")).unwrap();
    let back = import_humanshape(dir.path()).unwrap();
    assert_eq!(back.n_components(), 0);
    let mut pose = Pose::zero(25);
    let rest = back.posed(&[], &pose);
    let knee = back.skeleton.find("right_knee").unwrap();
    pose.angles[Pose::angle_index(back.skeleton.root, knee)] = 1.0;
    let bent = back.posed(&[], &pose);
    let moved = rest
        .iter()
        .zip(&bent)
        .filter(|(a, b)| (*a - *b).norm() > 1.0)
        .count();
    assert!(moved > 200, "{moved}");
    // Only one of the pair is an error.
    std::fs::write(
        dir.path().join("evalues.mat"),
        encode_mat(&[("evalues", 1, 1, &[1.0])], false),
    )
    .unwrap();
    let e = err(import_humanshape(dir.path()));
    assert!(
        e.contains("evectors.mat") && e.contains("go together"),
        "{e}"
    );
}

#[test]
fn release_joint_order_with_parents_after_children_is_accepted() {
    // The release lists the knee (id 4) before its parent, the hip z axis (id 24).
    let m = synthetic_model(0, 1);
    let knee = m.skeleton.find("left_knee").unwrap();
    let parent = m.skeleton.joints[knee].parent.unwrap();
    assert!(parent > knee);
}

#[test]
fn mat_files_compressed_and_not() {
    let data: Vec<f64> = (0..6).map(|x| x as f64 * 1.5).collect();
    for compress in [false, true] {
        let bytes = encode_mat(&[("a", 2, 3, &data), ("points", 3, 2, &data)], compress);
        let arrays = parse_mat(Path::new("x.mat"), &bytes).unwrap();
        assert_eq!(arrays.len(), 2);
        assert_eq!(arrays[1].name, "points");
        assert_eq!(arrays[1].dims, vec![3, 2]);
        assert_eq!(arrays[1].at(2, 1), 7.5);
    }
}

#[test]
fn bad_mat_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    // A v7.3 file: MATLAB text header, then HDF5 at byte 512.
    let mut v73 =
        b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan 1 HDF5 schema 1.00 ."
            .to_vec();
    v73.resize(128, b' ');
    v73.resize(512, 0);
    v73.extend_from_slice(b"\x89HDF\r\n\x1a\n");
    v73.resize(2048, 0);
    let p = dir.path().join("evectors.mat");
    std::fs::write(&p, &v73).unwrap();
    let e = err(read_mat_var(&p, "evectors"));
    assert!(
        e.contains("evectors.mat") && e.contains("v7.3") && e.contains("-v7"),
        "{e}"
    );
    // Not a MAT file; truncated; missing variable.
    let e = err(parse_mat(Path::new("t.mat"), b"hello"));
    assert!(e.contains("t.mat"), "{e}");
    let good = encode_mat(&[("points", 2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0])], false);
    let e = err(parse_mat(Path::new("cut.mat"), &good[..good.len() - 9]));
    assert!(e.contains("cut.mat") && e.contains("truncated"), "{e}");
    let cz = encode_mat(&[("points", 2, 3, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0])], true);
    let e = err(parse_mat(Path::new("cutz.mat"), &cz[..cz.len() - 5]));
    assert!(e.contains("cutz.mat"), "{e}");
    let p = dir.path().join("m.mat");
    std::fs::write(&p, &good).unwrap();
    let e = err(read_mat_var(&p, "evalues"));
    assert!(e.contains("m.mat") && e.contains("'evalues'"), "{e}");
}

const SMALL_DAT: &str = "4 2 2 2\n\
0 0 0 1 1 1 0\n\
1 0 0 1 0.5 2 0.5\n\
0 1 0 2 1 1 0\n\
0 0 1 2 1 1 0\n\
0 1 2\n\
0 2 3\n\
1 0 0 0 0 0 0 0\n\
2 1 0 0 0.5 0 0 1\n";

#[test]
fn model_dat_parses() {
    let d = parse_model_dat(Path::new("model.dat"), SMALL_DAT).unwrap();
    assert_eq!(d.vertices.len(), 4);
    assert_eq!(d.weights[1], vec![(0, 0.5), (1, 0.5)]);
    assert_eq!(d.faces[1], [0, 2, 3]);
    assert_eq!(d.joints[1].2, Some(0));
}

#[test]
fn bad_model_dat_gives_clear_errors() {
    let p = Path::new("dir/model.dat");
    let e = err(parse_model_dat(p, "6449 12894 25\n"));
    assert!(
        e.contains("dir/model.dat, line 1") && e.contains("header"),
        "{e}"
    );
    let e = err(parse_model_dat(p, "abc 1 2 3\n"));
    assert!(e.contains("line 1"), "{e}");
    // A weight naming joint 7 of 2.
    let bad = SMALL_DAT.replace("0 1 0 2 1 1 0", "0 1 0 7 1 1 0");
    let e = err(parse_model_dat(p, &bad));
    assert!(
        e.contains("line 4") && e.contains("unknown joint id 7"),
        "{e}"
    );
    // A parent that does not exist.
    let bad = SMALL_DAT.replace("2 1 0 0 0.5 0 0 1", "2 1 0 0 0.5 0 0 9");
    let e = err(parse_model_dat(p, &bad));
    assert!(e.contains("line 9") && e.contains("parent"), "{e}");
    // Wrong counts: more triangles announced than present, or more joints.
    let bad = SMALL_DAT.replacen("4 2 2 2", "4 5 2 2", 1);
    let e = err(parse_model_dat(p, &bad));
    assert!(
        e.contains("dir/model.dat, line 8") && e.contains("triangle 2"),
        "{e}"
    );
    let bad = SMALL_DAT.replacen("4 2 2 2", "4 2 3 2", 1);
    let e = err(parse_model_dat(p, &bad));
    assert!(
        e.contains("dir/model.dat") && e.contains("ends early"),
        "{e}"
    );
    // NaN coordinate; a vertex line with too few values; a triangle out of range.
    let bad = SMALL_DAT.replace("1 0 0 1 0.5 2 0.5", "1 NaN 0 1 0.5 2 0.5");
    let e = err(parse_model_dat(p, &bad));
    assert!(e.contains("line 3") && e.contains("non-finite"), "{e}");
    let bad = SMALL_DAT.replace("0 0 1 2 1 1 0", "0 0 1 2 1");
    let e = err(parse_model_dat(p, &bad));
    assert!(e.contains("line 5"), "{e}");
    let bad = SMALL_DAT.replace("0 2 3\n", "0 2 4\n");
    let e = err(parse_model_dat(p, &bad));
    assert!(e.contains("line 7"), "{e}");
    // Two roots are refused when the skeleton is built.
    let dir = tempfile::tempdir().unwrap();
    let bad = SMALL_DAT.replace("2 1 0 0 0.5 0 0 1", "2 1 0 0 0.5 0 0 0");
    std::fs::write(dir.path().join("model.dat"), bad).unwrap();
    let e = err(import_humanshape(dir.path()));
    assert!(e.contains("model.dat") && e.contains("root"), "{e}");
    let e = err(import_humanshape(Path::new("/nonexistent/dir")));
    assert!(e.contains("/nonexistent/dir/model.dat"), "{e}");
}
