//! Generalized Procrustes alignment of a set of meshes (over the absolute orientation of
//! [`crate::geometry::align`], re-exported here).

use crate::error::Result;
use crate::geometry::Vec3;

pub use crate::geometry::align::{absolute_orientation, Similarity};

/// Generalized Procrustes alignment (rotation + translation, no scale): align every mesh to
/// the running mean until the mean moves less than `tol` (mm, RMS per vertex) or after
/// `max_iter` rounds. The first mesh fixes the frame. Returns the aligned meshes.
pub fn generalized_procrustes(
    meshes: &[Vec<Vec3>],
    max_iter: usize,
    tol: f64,
) -> Result<Vec<Vec<Vec3>>> {
    let n = meshes[0].len();
    let mut mean = meshes[0].clone();
    for _ in 0..max_iter.max(1) {
        use rayon::prelude::*;
        let aligned: Vec<Vec<Vec3>> = meshes
            .par_iter()
            .map(|m| {
                let t = absolute_orientation(m, &mean, None, false)?;
                Ok(m.iter().map(|p| t.apply(p)).collect())
            })
            .collect::<Result<Vec<_>>>()?;
        let mut next = vec![Vec3::zeros(); n];
        for m in &aligned {
            for (a, p) in next.iter_mut().zip(m) {
                *a += p;
            }
        }
        for a in &mut next {
            *a /= aligned.len() as f64;
        }
        // Keep the mean in the first mesh's frame (no drift).
        let fix = absolute_orientation(&next, &meshes[0], None, false)?;
        let next: Vec<Vec3> = next.iter().map(|p| fix.apply(p)).collect();
        let rms = (next
            .iter()
            .zip(&mean)
            .map(|(a, b)| (a - b).norm_squared())
            .sum::<f64>()
            / n as f64)
            .sqrt();
        mean = next;
        if rms < tol {
            break;
        }
    }
    // Final alignment to the converged mean.
    meshes
        .iter()
        .map(|m| {
            let t = absolute_orientation(m, &mean, None, false)?;
            Ok(m.iter().map(|p| t.apply(p)).collect())
        })
        .collect()
}
