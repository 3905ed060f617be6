//! Procrustes alignment and PCA (no data needed: synthetic shapes).

use bodyfit::geometry::rotation::exp_so3;
use bodyfit::geometry::Vec3;
use bodyfit::learn::pca::{data_matrix, pca};
use bodyfit::learn::procrustes::{absolute_orientation, generalized_procrustes};
use bodyfit::model::synthetic::synthetic_model;
use bodyfit::rng::Rng;
use nalgebra::{DMatrix, SymmetricEigen};

fn random_rotation(r: &mut Rng) -> nalgebra::Matrix3<f64> {
    exp_so3(&Vec3::new(r.normal(), r.normal(), r.normal()))
}

#[test]
fn absolute_orientation_recovers_a_similarity() {
    let mut r = Rng::new(3);
    let src: Vec<Vec3> = (0..20)
        .map(|_| Vec3::new(r.normal(), r.normal(), r.normal()) * 100.0)
        .collect();
    let rot = random_rotation(&mut r);
    let t = Vec3::new(10.0, -400.0, 1200.0);
    let dst: Vec<Vec3> = src.iter().map(|p| rot * p * 1.3 + t).collect();
    let s = absolute_orientation(&src, &dst, None, true).unwrap();
    assert!(
        (s.rotation - rot).norm() < 1e-9
            && (s.translation - t).norm() < 1e-7
            && (s.scale - 1.3).abs() < 1e-12
    );
    let rigid = absolute_orientation(&src, &dst, None, false).unwrap();
    assert!((rigid.rotation - rot).norm() < 1e-9 && rigid.scale == 1.0);
    assert!(absolute_orientation(&src[..2], &dst[..2], None, false).is_err());
}

/// Shapes from the synthetic model's space, each moved by a random rigid transform.
fn shapes(n: usize, seed: u64) -> (Vec<Vec<Vec3>>, Vec<Vec<Vec3>>) {
    let m = synthetic_model(6, 2);
    let mut r = Rng::new(seed);
    let mut clean = Vec::new();
    let mut moved = Vec::new();
    for _ in 0..n {
        let shape: Vec<f64> = (0..6)
            .map(|k| m.eigenvalues[k].sqrt() * r.normal())
            .collect();
        let v = m.shaped(&shape);
        let pts: Vec<Vec3> = v.chunks(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect();
        let rot = random_rotation(&mut r);
        let t = Vec3::new(r.normal(), r.normal(), r.normal()) * 500.0;
        moved.push(pts.iter().map(|p| rot * p + t).collect());
        clean.push(pts);
    }
    (clean, moved)
}

#[test]
fn generalized_procrustes_undoes_rigid_motion() {
    let (clean, moved) = shapes(12, 5);
    let aligned = generalized_procrustes(&moved, 50, 1e-10).unwrap();
    let reference = generalized_procrustes(&clean, 50, 1e-10).unwrap();
    // Alignment does not depend on where each mesh started: the aligned sets agree up to one
    // common rigid motion, so their PCA spectra agree.
    let a = pca(&aligned, 6).unwrap();
    let b = pca(&reference, 6).unwrap();
    for (x, y) in a.eigenvalues.iter().zip(&b.eigenvalues) {
        assert!((x - y).abs() < 1e-6 * y.max(1.0), "{x} vs {y}");
    }
    // And each aligned mesh is its clean self moved rigidly, to rounding.
    for (m, c) in aligned.iter().zip(&clean) {
        let t = absolute_orientation(c, m, None, false).unwrap();
        let worst = c
            .iter()
            .zip(m)
            .map(|(p, q)| (t.apply(p) - q).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{worst}");
    }
    // Six components explain a six-dimensional family completely.
    assert_eq!(a.eigenvalues.len(), 6);
}

#[test]
fn gram_pca_equals_covariance_pca() {
    // Small meshes so the 3V x 3V covariance can be decomposed directly.
    let mut r = Rng::new(9);
    let meshes: Vec<Vec<Vec3>> = (0..7)
        .map(|_| {
            (0..5)
                .map(|_| Vec3::new(r.normal(), r.normal(), r.normal()) * 10.0)
                .collect()
        })
        .collect();
    let p = pca(&meshes, 6).unwrap();
    let x = data_matrix(&meshes);
    let n = x.nrows() as f64;
    let mut xc = x.clone();
    for k in 0..xc.ncols() {
        let m = x.column(k).mean();
        xc.column_mut(k).add_scalar_mut(-m);
    }
    let cov: DMatrix<f64> = xc.transpose() * &xc / n;
    let e = SymmetricEigen::new(cov);
    let mut direct: Vec<f64> = e.eigenvalues.iter().copied().collect();
    direct.sort_by(|a, b| b.total_cmp(a));
    for (k, l) in p.eigenvalues.iter().enumerate() {
        assert!(
            (l - direct[k]).abs() < 1e-6 * direct[0],
            "component {k}: {l} vs {}",
            direct[k]
        );
        // Eigenvector check: cov u = lambda u.
        let u = DMatrix::from_iterator(
            15,
            1,
            p.basis[k * 15..(k + 1) * 15].iter().map(|&v| v as f64),
        );
        let cu = cov_times(&xc, &u, n);
        assert!((cu - &u * *l).norm() < 1e-4 * l.max(1.0));
    }
}

fn cov_times(xc: &DMatrix<f64>, u: &DMatrix<f64>, n: f64) -> DMatrix<f64> {
    xc.transpose() * (xc * u) / n
}
