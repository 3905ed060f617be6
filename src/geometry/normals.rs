//! Normals read from files: invalid ones (non-finite or zero-length, as real scanner output
//! often has) replaced by estimates from the neighbouring points.

use super::nearest::PointIndex;
use super::Vec3;
use crate::error::Result;

/// True when `n` is usable as a normal: finite and not (near) zero-length.
pub fn is_valid_normal(n: &Vec3) -> bool {
    n.iter().all(|x| x.is_finite()) && n.norm() > 1e-9
}

/// Replace each invalid normal (see [`is_valid_normal`]) of `points` (mm) by the smallest
/// principal axis of its 16 nearest points, oriented to agree with the valid normals among
/// those neighbours (or, with none, away from the cloud's centroid); valid normals are made
/// unit length. Returns how many were replaced. `normals` has one entry per point.
pub fn repair_normals(points: &[Vec3], normals: &mut [Vec3]) -> Result<usize> {
    let bad: Vec<usize> = (0..points.len())
        .filter(|&i| !is_valid_normal(&normals[i]))
        .collect();
    for n in normals.iter_mut().filter(|n| is_valid_normal(n)) {
        *n = n.normalize();
    }
    if bad.is_empty() {
        return Ok(0);
    }
    let index = PointIndex::new(points)?;
    let centroid = points.iter().fold(Vec3::zeros(), |a, p| a + p) / points.len() as f64;
    let fixed: Vec<(usize, Vec3)> = bad
        .iter()
        .map(|&i| {
            let nb = index.nearest_n(&points[i], 16);
            let c = nb.iter().fold(Vec3::zeros(), |a, &(j, _)| a + points[j]) / nb.len() as f64;
            let mut cov = nalgebra::Matrix3::zeros();
            for &(j, _) in &nb {
                let q = points[j] - c;
                cov += q * q.transpose();
            }
            let e = nalgebra::SymmetricEigen::new(cov);
            let k = (0..3)
                .min_by(|&a, &b| e.eigenvalues[a].total_cmp(&e.eigenvalues[b]))
                .unwrap_or(0);
            let n: Vec3 = e.eigenvectors.column(k).into();
            let agree: Vec3 = nb
                .iter()
                .map(|&(j, _)| normals[j])
                .filter(is_valid_normal)
                .fold(Vec3::zeros(), |a, m| a + m);
            let reference = if agree.norm() > 0.0 {
                agree
            } else {
                points[i] - centroid
            };
            (i, if n.dot(&reference) < 0.0 { -n } else { n })
        })
        .collect();
    for (i, n) in fixed {
        normals[i] = n;
    }
    Ok(bad.len())
}
