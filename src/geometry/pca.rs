//! Principal axes of point sets (the plane or line that fits them).

use super::Vec3;

/// Centroid and principal axes of `points` (every `step`-th): eigenvalues (variances, mm²)
/// and unit eigenvectors as columns.
pub fn principal_axes(
    points: &[Vec3],
    step: usize,
) -> (Vec3, nalgebra::SymmetricEigen<f64, nalgebra::U3>) {
    let sel: Vec<&Vec3> = points.iter().step_by(step.max(1)).collect();
    let n = sel.len().max(1) as f64;
    let c = sel.iter().fold(Vec3::zeros(), |a, p| a + *p) / n;
    let mut cov = nalgebra::Matrix3::zeros();
    for p in &sel {
        let q = *p - c;
        cov += q * q.transpose();
    }
    (c, nalgebra::SymmetricEigen::new(cov / n))
}

/// The eigenvector of the smallest (`smallest`) or largest eigenvalue.
pub fn principal_axis(e: &nalgebra::SymmetricEigen<f64, nalgebra::U3>, smallest: bool) -> Vec3 {
    let k = (0..3)
        .min_by(|&a, &b| {
            if smallest {
                e.eigenvalues[a].total_cmp(&e.eigenvalues[b])
            } else {
                e.eigenvalues[b].total_cmp(&e.eigenvalues[a])
            }
        })
        .unwrap_or(0);
    e.eigenvectors.column(k).into()
}
