//! PCA over vertex coordinates through the N x N Gram matrix (exact, cheap when N < 3V).

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use nalgebra::{DMatrix, SymmetricEigen};

/// A PCA shape space.
///
/// - `mean`: 3V (interleaved xyz, mm);
/// - `basis`: D x 3V row-major, unit, orthogonal eigenvectors (f32, as the model stores them);
/// - `eigenvalues`: D variances (mm², 1/N normalisation), descending.
#[derive(Clone, Debug)]
pub struct Pca {
    pub mean: Vec<f64>,
    pub basis: Vec<f32>,
    pub eigenvalues: Vec<f64>,
}

/// The data matrix (N x 3V) of meshes, each row a mesh's interleaved coordinates.
pub fn data_matrix(meshes: &[Vec<Vec3>]) -> DMatrix<f64> {
    let n = meshes.len();
    let c = meshes[0].len() * 3;
    DMatrix::from_fn(n, c, |i, k| meshes[i][k / 3][k % 3])
}

/// PCA of `meshes` keeping `d` components (at most N - 1).
pub fn pca(meshes: &[Vec<Vec3>], d: usize) -> Result<Pca> {
    let n = meshes.len();
    if n < 2 {
        return Err(Error::invalid("PCA needs at least two meshes"));
    }
    let mut x = data_matrix(meshes);
    let c = x.ncols();
    let mean: Vec<f64> = (0..c).map(|k| x.column(k).mean()).collect();
    for (k, &m) in mean.iter().enumerate() {
        x.column_mut(k).add_scalar_mut(-m);
    }
    let gram = &x * x.transpose();
    let eig = SymmetricEigen::new(gram);
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let d = d.min(n - 1);
    let mut basis = Vec::with_capacity(d * c);
    let mut eigenvalues = Vec::with_capacity(d);
    for &k in order.iter().take(d) {
        let g = eig.eigenvalues[k].max(0.0);
        if g <= 1e-9 {
            break;
        }
        // u = X^T v / sqrt(g) is a unit eigenvector of X^T X with eigenvalue g.
        let u = x.transpose() * eig.eigenvectors.column(k) / g.sqrt();
        basis.extend(u.iter().map(|&v| v as f32));
        eigenvalues.push(g / n as f64);
    }
    Ok(Pca {
        mean,
        basis,
        eigenvalues,
    })
}
