//! Posture normalization, NH variant (after Neophytou & Hilton 2013, paper §3.4): bring a
//! registered mesh (template topology, any posture) to the model's rest posture.
//!
//! 1. **Pose fit**: the model's shape (K components) and pose fitted to the mesh with known
//!    correspondences (Levenberg-Marquardt on the analytic Jacobian).
//! 2. **Inverse skinning**: every vertex `y_i` is mapped back through its blended transform,
//!    `v_i = (sum_j w_ij R_j)^-1 (y'_i - sum_j w_ij t_j)` (global scale and translation undone
//!    first), with the joint centres regressed from the current rest estimate (the model's
//!    regressor), repeated so joints and rest shape agree.
//! 3. **Laplacian repair of the joint regions**: vertices whose largest skinning weight is
//!    below `blend_threshold` (where linear blend skinning collapses or bulges) are re-solved
//!    so their uniform Laplacian coordinates match those of the fitted model's rest shape,
//!    the other vertices held fixed: `min sum_i ||(L x)_i - (L x_ref)_i||^2`, one sparse
//!    Cholesky (faer) for the three coordinates.

use crate::error::{Error, Result};
use crate::fit::solvers::DenseFit;
use crate::geometry::mesh::{Adjacency, Vec3};
use crate::learn::procrustes::absolute_orientation;
use crate::learn::sparse::{check_same_topology, solve_spd3, uniform_laplacian_at};
use crate::model::skeleton::world_transforms;
use crate::model::{Pose, SScape};
use nalgebra::{Matrix3, Rotation3};

/// Options of [`normalize_nh`].
#[derive(Clone, Debug)]
pub struct NhOptions {
    /// Shape components used in the pose fit (capped at the model's; default: all of them).
    /// The pose is only as good as the space's fit to the body: the residual shape the space
    /// cannot express is taken up by the joint angles (figures: BENCHMARKS.md, "NH
    /// normalization").
    pub components: usize,
    /// LM iterations of the pose fit.
    pub iterations: usize,
    /// Joint/rest re-estimation rounds.
    pub rounds: usize,
    /// Vertices with a largest skinning weight below this are repaired (0 = no repair).
    pub blend_threshold: f64,
}

impl Default for NhOptions {
    fn default() -> Self {
        NhOptions {
            components: usize::MAX,
            iterations: 60,
            rounds: 3,
            blend_threshold: 0.6,
        }
    }
}

/// The result: the mesh in the model's rest posture (mm, the model's frame), the fitted pose,
/// and how many vertices the repair re-solved.
pub struct NhResult {
    pub rest: Vec<Vec3>,
    pub pose: Pose,
    pub repaired: usize,
}

/// Normalize the posture of `mesh` (N vertices in the model's topology, mm).
pub fn normalize_nh(model: &SScape, mesh: &[Vec3], o: &NhOptions) -> Result<NhResult> {
    let n = model.n_vertices();
    check_same_topology(n, mesh, "posture normalization")?;
    let k = o.components.min(model.n_components());
    // 1. Pose fit from a rigid start.
    let mean = model.posed(&[], &model.zero_pose());
    let sim = absolute_orientation(&mean, mesh, None, false)?;
    let mut pose = model.zero_pose();
    let j0 = model.joints(&[])[model.skeleton.root];
    pose.rotation = Rotation3::from_matrix(&sim.rotation).scaled_axis();
    pose.translation = sim.translation - j0 + sim.rotation * j0;
    let fit = DenseFit {
        model,
        targets: mesh.to_vec(),
        k,
    };
    let mut x0 = vec![0.0; k];
    x0.extend(pose.to_vec());
    let (x, _) = fit.solve_lm(&x0, o.iterations);
    let shape: Vec<f64> = (0..k).map(|q| x[q] * model.eigenvalues[q].sqrt()).collect();
    let pose = Pose::from_vec(&x[k..], 1.0)?;
    // 2. Inverse skinning, joints from the rest estimate.
    let shaped = model.shaped(&shape);
    let mut joints = model.regressor.apply(&shaped);
    let mut rest = Vec::new();
    for _ in 0..o.rounds.max(1) {
        rest = inverse_skin(model, mesh, &joints, &pose)?;
        let flat: Vec<f64> = rest.iter().flat_map(|p| p.iter().copied()).collect();
        joints = model.regressor.apply(&flat);
    }
    // 3. Repair the blend regions towards the fitted rest shape's Laplacian.
    let reference: Vec<Vec3> = shaped
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    let free: Vec<bool> = (0..n)
        .map(|i| model.weights.of(i).map(|(_, w)| w).fold(0.0, f64::max) < o.blend_threshold)
        .collect();
    let repaired = free.iter().filter(|&&f| f).count();
    if repaired > 0 {
        rest = laplacian_repair(&model.faces, &rest, &reference, &free)?;
    }
    Ok(NhResult {
        rest,
        pose,
        repaired,
    })
}

/// Undo linear blend skinning: the rest positions that `pose` with `joints` maps onto `mesh`.
pub fn inverse_skin(
    model: &SScape,
    mesh: &[Vec3],
    joints: &[Vec3],
    pose: &Pose,
) -> Result<Vec<Vec3>> {
    let g = world_transforms(&model.skeleton, joints, pose);
    let j0 = joints[model.skeleton.root];
    mesh.iter()
        .enumerate()
        .map(|(i, y)| {
            let yp = (y - j0 - pose.translation) / pose.scale + j0;
            let mut a = Matrix3::zeros();
            let mut b = Vec3::zeros();
            for (j, w) in model.weights.of(i) {
                a += g[j].0 * w;
                b += g[j].1 * w;
            }
            a.try_inverse().map(|ai| ai * (yp - b)).ok_or_else(|| {
                Error::invalid(format!(
                    "inverse skinning: vertex {i} has a singular blended transform"
                ))
            })
        })
        .collect()
}

/// Re-solve the vertices marked `free` so that the uniform Laplacian of the result matches
/// that of `reference` everywhere, the other vertices held at `fixed`.
pub fn laplacian_repair(
    faces: &[[u32; 3]],
    fixed: &[Vec3],
    reference: &[Vec3],
    free: &[bool],
) -> Result<Vec<Vec3>> {
    let n = fixed.len();
    let adj = Adjacency::from_faces(n, faces);
    let mut col = vec![usize::MAX; n];
    let mut m = 0;
    for i in 0..n {
        if free[i] {
            col[i] = m;
            m += 1;
        }
    }
    if m == 0 {
        return Ok(fixed.to_vec());
    }
    // Rows of L: (Lx)_i = x_i - mean of neighbours. A = L restricted to free columns.
    // Only rows touching a free vertex matter.
    let mut trip = Vec::new();
    let mut rhs: Vec<[f64; 3]> = Vec::new();
    let mut row = 0usize;
    for i in 0..n {
        let nb = adj.of(i);
        let touches = free[i] || nb.iter().any(|&j| free[j as usize]);
        if !touches || nb.is_empty() {
            continue;
        }
        let target = uniform_laplacian_at(reference, &adj, i);
        let mut r = target;
        let inv = 1.0 / nb.len() as f64;
        let mut add = |v: usize, c: f64, r: &mut Vec3| {
            if free[v] {
                trip.push((row, col[v], c));
            } else {
                *r -= fixed[v] * c;
            }
        };
        add(i, 1.0, &mut r);
        for &j in nb {
            add(j as usize, -inv, &mut r);
        }
        rhs.push([r.x, r.y, r.z]);
        row += 1;
    }
    // Normal equations A^T A x = A^T r, assembled row by row (duplicates summed).
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); row];
    for &(r, c, v) in &trip {
        rows[r].push((c, v));
    }
    let mut ntrip = Vec::new();
    let mut b = vec![0.0; 3 * m];
    for (r, entries) in rows.iter().enumerate() {
        for &(c1, v1) in entries {
            for d in 0..3 {
                b[d * m + c1] += v1 * rhs[r][d];
            }
            for &(c2, v2) in entries {
                ntrip.push((c1, c2, v1 * v2));
            }
        }
    }
    solve_spd3(m, &ntrip, &mut b, "Laplacian repair")?;
    let mut out = fixed.to_vec();
    for i in 0..n {
        if free[i] {
            out[i] = Vec3::new(b[col[i]], b[m + col[i]], b[2 * m + col[i]]);
        }
    }
    Ok(out)
}
