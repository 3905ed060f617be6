//! The sparse linear algebra shared by the posture normalizations: symmetric positive
//! definite systems with three right-hand sides (x, y, z), solved by sparse Cholesky (faer),
//! and the uniform mesh Laplacian.

use crate::error::{Error, Result};
use crate::geometry::mesh::{Adjacency, Vec3};

/// Solve `A X = B` for an `n x n` symmetric positive definite `A` given as triplets
/// `(row, column, value)` (duplicates summed; both triangles may be given, the lower one is
/// read) and `B` of shape `n x 3`, column-major (`b[d * n + i]`), overwritten with `X`.
/// `what` names the caller in errors ("posture normalization (wsx)").
pub fn solve_spd3(
    n: usize,
    triplets: &[(usize, usize, f64)],
    b: &mut [f64],
    what: &str,
) -> Result<()> {
    use faer::linalg::solvers::Solve;
    use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
    use faer::sparse::{SparseColMat, Triplet};
    assert_eq!(b.len(), 3 * n, "{what}: right-hand side of the wrong size");
    let trip: Vec<Triplet<usize, usize, f64>> = triplets
        .iter()
        .map(|&(r, c, v)| Triplet::new(r, c, v))
        .collect();
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
        .map_err(|e| Error::invalid(format!("{what}: {e:?}")))?;
    let sym = SymbolicLlt::try_new(a.symbolic(), faer::Side::Lower)
        .map_err(|e| Error::invalid(format!("{what}: {e:?}")))?;
    let llt = Llt::try_new_with_symbolic(sym, a.as_ref(), faer::Side::Lower)
        .map_err(|e| Error::invalid(format!("{what}: not solvable ({e:?})")))?;
    llt.solve_in_place(faer::MatMut::from_column_major_slice_mut(b, n, 3));
    Ok(())
}

/// The `n x 3` column-major solution of [`solve_spd3`] as points.
pub fn columns_to_points(b: &[f64]) -> Vec<Vec3> {
    let n = b.len() / 3;
    (0..n)
        .map(|i| Vec3::new(b[i], b[n + i], b[2 * n + i]))
        .collect()
}

/// The uniform Laplacian of vertex `i` of `p` (mm): `p_i - mean of its neighbours`; zero
/// for an isolated vertex.
pub fn uniform_laplacian_at(p: &[Vec3], adj: &Adjacency, i: usize) -> Vec3 {
    let nb = adj.of(i);
    if nb.is_empty() {
        return Vec3::zeros();
    }
    p[i] - nb.iter().fold(Vec3::zeros(), |a, &j| a + p[j as usize]) / nb.len() as f64
}

/// Check a mesh to be normalized against the `n` vertices of the model or mean it is
/// normalized to: the same vertex count, finite coordinates.
pub fn check_same_topology(n: usize, mesh: &[Vec3], what: &str) -> Result<()> {
    if mesh.len() != n {
        return Err(Error::invalid(format!(
            "{what}: the mesh has {} vertices, the model {n}",
            mesh.len()
        )));
    }
    if mesh.iter().any(|p| !crate::geometry::mesh::all_finite(p)) {
        return Err(Error::invalid(format!(
            "{what}: the mesh has non-finite vertices"
        )));
    }
    Ok(())
}
