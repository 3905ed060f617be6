//! The S-SCAPE model: forward pass properties, analytic Jacobians against finite
//! differences, model-file round trips and bad model files.

use bodyfit::geometry::Vec3;
use bodyfit::io::npy::Npz;
use bodyfit::model::synthetic::synthetic_model;
use bodyfit::model::{read_model, write_model, Pose, Region, SScape};
use std::path::Path;
use std::sync::OnceLock;

fn model() -> &'static SScape {
    static M: OnceLock<SScape> = OnceLock::new();
    M.get_or_init(|| synthetic_model(50, 7))
}

fn test_pose(m: &SScape) -> Pose {
    let mut p = Pose::zero(m.n_joints());
    for (k, a) in p.angles.iter_mut().enumerate() {
        *a = 0.35 * ((k as f64) * 1.3 + 0.4).sin();
    }
    p.rotation = Vec3::new(0.3, -0.5, 1.1);
    p.translation = Vec3::new(120.0, -40.0, 2500.0);
    p.scale = 1.07;
    p
}

fn test_shape(m: &SScape, k: usize) -> Vec<f64> {
    (0..k)
        .map(|d| m.eigenvalues[d].sqrt() * (0.8 * ((d as f64) * 2.1).cos()))
        .collect()
}

#[test]
fn zero_pose_equals_the_shaped_mean() {
    let m = model();
    let shape = test_shape(m, 20);
    let posed = m.posed(&shape, &m.zero_pose());
    let shaped = m.shaped(&shape);
    for (i, p) in posed.iter().enumerate() {
        let s = Vec3::new(shaped[3 * i], shaped[3 * i + 1], shaped[3 * i + 2]);
        assert!((p - s).norm() < 1e-9, "vertex {i}: {p:?} vs {s:?}");
    }
    // And the mean itself with no shape.
    let mean = m.posed(&[], &m.zero_pose());
    assert!((mean[5] - Vec3::new(m.mean[15], m.mean[16], m.mean[17])).norm() < 1e-12);
}

#[test]
fn rotating_one_elbow_moves_only_forearm_and_hand_vertices() {
    let m = model();
    let elbow = m.skeleton.find("left_elbow").unwrap();
    let wrist = m.skeleton.find("left_wrist").unwrap();
    let shape = test_shape(m, 10);
    let mut pose = m.zero_pose();
    let before = m.posed(&shape, &pose);
    pose.angles[Pose::angle_index(m.skeleton.root, elbow)] = 0.8;
    let after = m.posed(&shape, &pose);
    let mut moved = 0;
    for i in 0..m.n_vertices() {
        let w = m.weights.weight(i, elbow) + m.weights.weight(i, wrist);
        let d = (after[i] - before[i]).norm();
        if w == 0.0 {
            assert!(
                d < 1e-9,
                "vertex {i} (not on the forearm or hand) moved {d} mm"
            );
        } else {
            moved += 1;
            let dominant = m.weights.dominant(i);
            if dominant == elbow || dominant == wrist {
                assert!(d > 1e-3, "forearm/hand vertex {i} did not move");
            }
        }
    }
    assert!(moved > 300, "only {moved} vertices moved");
    // The elbow centre itself stays put.
    let j = m.joints(&shape)[elbow];
    let hand = m.landmark("Lt. Radial Styloid").unwrap() as usize;
    let r0 = (before[hand] - j).norm();
    let r1 = (after[hand] - j).norm();
    assert!(
        (r0 - r1).abs() < 1e-6,
        "distance to the elbow changed: {r0} vs {r1}"
    );
}

#[test]
fn joint_centres_follow_the_min_weight_rule() {
    let m = model();
    let shape = test_shape(m, 30);
    let v = m.shaped(&shape);
    let joints = m.joints(&shape);
    let knee = m.skeleton.find("left_knee").unwrap();
    let thigh = m.skeleton.find("left_hip_z").unwrap();
    let (mut num, mut den) = (Vec3::zeros(), 0.0);
    for i in 0..m.n_vertices() {
        let w = m.weights.weight(i, knee).min(m.weights.weight(i, thigh));
        num += Vec3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]) * w;
        den += w;
    }
    assert!(den > 0.0);
    assert!((joints[knee] - num / den).norm() < 1e-9);
    // The three hip axes share one centre.
    let hx = m.skeleton.find("left_hip_x").unwrap();
    let hy = m.skeleton.find("left_hip_y").unwrap();
    assert!(
        (joints[hx] - joints[thigh]).norm() < 1e-12 && (joints[hy] - joints[thigh]).norm() < 1e-12
    );
}

fn check_jacobian(m: &SScape, shape: &[f64], pose: &Pose) {
    let (posed, jac) = m.posed_with_jacobian(shape, pose);
    let direct = m.posed(shape, pose);
    for (a, b) in posed.iter().zip(&direct) {
        assert!((a - b).norm() < 1e-9);
    }
    let k = shape.len();
    assert_eq!(jac.cols, k + m.n_pose() + 1);
    let flat = pose.to_vec();
    let eval = |col: usize, h: f64| -> Vec<Vec3> {
        let mut s = shape.to_vec();
        let mut p = flat.clone();
        let mut scale = pose.scale;
        if col < k {
            s[col] += h;
        } else if col < k + p.len() {
            p[col - k] += h;
        } else {
            scale += h;
        }
        m.posed(&s, &Pose::from_vec(&p, scale).unwrap())
    };
    let mut worst = (0.0f64, 0usize);
    for col in 0..jac.cols {
        let h = if col < k {
            1e-2 * m.eigenvalues[col].sqrt().max(1.0) * 1e-3
        } else if col < k + 3 || (col >= k + 6 && col < k + m.n_pose()) {
            1e-5
        } else if col < k + 6 {
            1e-3
        } else {
            1e-6
        };
        let plus = eval(col, h);
        let minus = eval(col, -h);
        let (mut num, mut den) = (0.0, 0.0);
        for i in 0..m.n_vertices() {
            for c in 0..3 {
                let fd = (plus[i][c] - minus[i][c]) / (2.0 * h);
                let an = jac.at(3 * i + c, col);
                num += (fd - an) * (fd - an);
                den += an * an;
            }
        }
        let rel = (num / den.max(1e-300)).sqrt();
        assert!(den > 0.0, "column {col} is all zero");
        if rel > worst.0 {
            worst = (rel, col);
        }
        assert!(rel < 1e-5, "column {col}: relative error {rel:e}");
    }
    eprintln!(
        "worst relative Jacobian error {:e} (column {})",
        worst.0, worst.1
    );
}

#[test]
fn jacobian_matches_central_differences_for_every_parameter() {
    let m = model();
    let pose = test_pose(m);
    check_jacobian(m, &test_shape(m, 50), &pose);
}

#[test]
fn jacobian_at_zero_rotation_and_unit_scale() {
    let m = model();
    let mut pose = test_pose(m);
    pose.rotation = Vec3::zeros();
    pose.scale = 1.0;
    check_jacobian(m, &test_shape(m, 12), &pose);
}

#[test]
fn model_file_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let m = model();
    let p1 = dir.path().join("m1.npz");
    write_model(&p1, m).unwrap();
    let a = read_model(&p1).unwrap();
    // Stored as f32: the first read is within f32 precision of the original ...
    let max_mean = m
        .mean
        .iter()
        .zip(&a.mean)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(max_mean < 1e-3, "{max_mean}");
    assert_eq!(a.faces, m.faces);
    assert_eq!(a.landmarks, m.landmarks);
    assert_eq!(a.regions, m.regions);
    assert_eq!(a.skeleton, m.skeleton);
    assert_eq!(a.eigenvalues, m.eigenvalues);
    // ... and from then on the round trip is exact, byte for byte.
    let p2 = dir.path().join("m2.npz");
    write_model(&p2, &a).unwrap();
    let b = read_model(&p2).unwrap();
    assert_eq!(a, b);
    assert_eq!(std::fs::read(&p1).unwrap(), std::fs::read(&p2).unwrap());
    assert!(a.regions.contains(&Region::Hands) && a.regions.contains(&Region::Head));
}

#[test]
fn truncating_components_keeps_the_leading_space() {
    let m = model();
    let t = m.truncated(20).unwrap();
    let shape = test_shape(m, 20);
    let pose = test_pose(m);
    let a = m.posed(&shape, &pose);
    let b = t.posed(&shape, &pose);
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).norm() < 1e-9));
    assert!((t.explained_variance(20) - 1.0).abs() < 1e-12);
}

fn err<T: std::fmt::Debug>(r: bodyfit::Result<T>) -> String {
    r.expect_err("expected an error").to_string()
}

#[test]
fn bad_model_files_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let m = model().truncated(3).unwrap();
    let good = bodyfit::model::file::to_npz(&m).unwrap();
    let write = |name: &str, z: &Npz| {
        let p = dir.path().join(name);
        z.write(&p).unwrap();
        p
    };
    // Missing array.
    let mut z = good.clone();
    z.arrays.remove("basis");
    let e = err(read_model(&write("nobasis.npz", &z)));
    assert!(e.contains("nobasis.npz") && e.contains("basis.npy"), "{e}");
    // Unknown joint id in the skinning weights.
    let mut z = good.clone();
    if let bodyfit::io::npy::NpyData::I64(v) = &mut z.arrays.get_mut("skin_joints").unwrap().data {
        v[0] = 99;
    }
    let e = err(read_model(&write("joint.npz", &z)));
    assert!(
        e.contains("joint.npz") && e.contains("unknown joint 99"),
        "{e}"
    );
    // NaN in the mean.
    let mut z = good.clone();
    if let bodyfit::io::npy::NpyData::F32(v) = &mut z.arrays.get_mut("mean").unwrap().data {
        v[4] = f32::NAN;
    }
    let e = err(read_model(&write("nan.npz", &z)));
    assert!(e.contains("nan.npz") && e.contains("non-finite"), "{e}");
    // Wrong shape.
    let mut z = good.clone();
    z.arrays.get_mut("eigenvalues").unwrap().shape = vec![2];
    let e = err(read_model(&write("shape.npz", &z)));
    assert!(e.contains("shape.npz"), "{e}");
    // A cycle in the skeleton.
    let mut z = good.clone();
    if let bodyfit::io::npy::NpyData::I64(v) = &mut z.arrays.get_mut("joint_parents").unwrap().data
    {
        v[1] = 2;
        v[2] = 1;
    }
    let e = err(read_model(&write("cycle.npz", &z)));
    assert!(e.contains("cycle.npz") && e.contains("cycle"), "{e}");
    // Not a zip at all; a truncated zip.
    let p = dir.path().join("junk.npz");
    std::fs::write(&p, b"hello").unwrap();
    let e = err(read_model(&p));
    assert!(e.contains("junk.npz") && e.contains("zip"), "{e}");
    let bytes = good.to_bytes().unwrap();
    let p = dir.path().join("cut.npz");
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let e = err(read_model(&p));
    assert!(e.contains("cut.npz"), "{e}");
    let e = err(read_model(Path::new("/nonexistent/m.npz")));
    assert!(e.contains("/nonexistent/m.npz"), "{e}");
}

#[test]
fn subset_jacobian_rows_equal_the_full_rows() {
    let m = model();
    let shape = test_shape(m, 20);
    let pose = test_pose(m);
    let (full_pos, full) = m.posed_with_jacobian(&shape, &pose);
    let subset: Vec<u32> = vec![5, 77, 1000, 3, 6000, 77];
    let mut jac = full.clone();
    let pos = m.posed_with_jacobian_subset(&shape, &pose, Some(&subset), &mut jac);
    assert_eq!(jac.rows, 3 * subset.len());
    for (e, &i) in subset.iter().enumerate() {
        assert!((pos[e] - full_pos[i as usize]).norm() < 1e-9);
        for r in 0..3 {
            for c in 0..jac.cols {
                let a = jac.at(3 * e + r, c);
                let b = full.at(3 * i as usize + r, c);
                assert!(
                    (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                    "vertex {i} row {r} col {c}: {a} vs {b}"
                );
            }
        }
    }
}

#[test]
fn a_model_file_with_unknown_members_reads_without_decoding_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.npz");
    write_model(&path, model()).unwrap();
    let plain = read_model(&path).unwrap();
    let mut z = Npz::read(&path).unwrap();
    // A member no model uses, and not even a valid .npy: skipped unread.
    z.files
        .insert("extra.npy".into(), b"not an npy array".to_vec());
    z.write(&path).unwrap();
    let e = Npz::read(&path).unwrap_err().to_string();
    assert!(e.contains("extra.npy"), "{e}");
    let m = read_model(&path).unwrap();
    assert_eq!((m.mean, m.basis), (plain.mean, plain.basis));
}
