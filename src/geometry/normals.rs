//! Normals read from files: invalid ones (non-finite or zero-length, as real scanner output
//! often has) replaced by estimates from the neighbouring points.

use super::mesh::all_finite;
use super::nearest::PointIndex;
use super::pca::{principal_axes, principal_axis};
use super::Vec3;
use crate::error::Result;

/// A point cloud with its non-finite points taken out (see [`finite_cloud`]).
pub struct FiniteCloud {
    pub points: Vec<Vec3>,
    /// The normals of the kept points, when the input had one per point (not repaired).
    pub normals: Option<Vec<Vec3>>,
    /// Points dropped for a non-finite coordinate, and kept points whose normal is invalid.
    pub dropped: usize,
    pub invalid_normals: usize,
}

/// Drop the points of `positions` with a non-finite coordinate (and their normals), and count
/// the invalid normals among the rest; `normals` is used only with one per point.
pub fn finite_cloud(positions: &[Vec3], normals: Option<&[Vec3]>) -> FiniteCloud {
    let keep: Vec<usize> = (0..positions.len())
        .filter(|&i| all_finite(&positions[i]))
        .collect();
    let normals: Option<Vec<Vec3>> = normals
        .filter(|n| n.len() == positions.len())
        .map(|n| keep.iter().map(|&i| n[i]).collect());
    FiniteCloud {
        points: keep.iter().map(|&i| positions[i]).collect(),
        invalid_normals: normals
            .as_ref()
            .map_or(0, |n| n.iter().filter(|m| !is_valid_normal(m)).count()),
        normals,
        dropped: positions.len() - keep.len(),
    }
}

impl FiniteCloud {
    /// The warning for the dropped points (`what` names the input), if any were dropped.
    pub fn dropped_warning(&self, what: &str) -> Option<String> {
        (self.dropped > 0).then(|| {
            format!(
                "{what}: dropped {} of {} points with non-finite coordinates",
                self.dropped,
                self.dropped + self.points.len()
            )
        })
    }
}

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
            let near: Vec<Vec3> = nb.iter().map(|&(j, _)| points[j]).collect();
            let n = principal_axis(&principal_axes(&near, 1).1, true);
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
