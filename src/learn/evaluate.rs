//! How well a shape space reconstructs meshes it was not learned from.

use super::procrustes::absolute_orientation;
use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::SScape;

/// Mean per-vertex reconstruction error (mm) of `meshes` (template topology) with the first
/// k = 0..=K components of `model`, averaged over the meshes: each mesh is rigidly aligned to
/// the mean, projected onto the leading k eigenvectors, and compared vertex by vertex.
/// Returns K + 1 values (index = number of components).
pub fn reconstruction_curve(
    model: &SScape,
    meshes: &[Vec<Vec3>],
    max_k: usize,
) -> Result<Vec<f64>> {
    let n = model.n_vertices();
    let n3 = 3 * n;
    let kmax = max_k.min(model.n_components());
    if meshes.is_empty() {
        return Err(Error::invalid("no meshes to reconstruct"));
    }
    let mean = model.mean_positions();
    use rayon::prelude::*;
    let per_mesh: Vec<Vec<f64>> = meshes
        .par_iter()
        .map(|m| -> Result<Vec<f64>> {
            if m.len() != n {
                return Err(Error::invalid(format!(
                    "mesh has {} vertices, the model {n}",
                    m.len()
                )));
            }
            let t = absolute_orientation(m, &mean, None, false)?;
            let x: Vec<f64> = m
                .iter()
                .flat_map(|p| t.apply(p).iter().copied().collect::<Vec<_>>())
                .collect();
            let mut recon = model.mean.clone();
            let err = |r: &[f64]| -> f64 {
                (0..n)
                    .map(|i| {
                        let d = Vec3::new(
                            x[3 * i] - r[3 * i],
                            x[3 * i + 1] - r[3 * i + 1],
                            x[3 * i + 2] - r[3 * i + 2],
                        );
                        d.norm()
                    })
                    .sum::<f64>()
                    / n as f64
            };
            let mut out = vec![err(&recon)];
            for q in 0..kmax {
                let b = &model.basis[q * n3..(q + 1) * n3];
                let c: f64 = (0..n3)
                    .map(|r| f64::from(b[r]) * (x[r] - model.mean[r]))
                    .sum();
                for r in 0..n3 {
                    recon[r] += c * f64::from(b[r]);
                }
                out.push(err(&recon));
            }
            Ok(out)
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((0..=kmax)
        .map(|k| per_mesh.iter().map(|e| e[k]).sum::<f64>() / per_mesh.len() as f64)
        .collect())
}
