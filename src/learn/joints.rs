//! A joint regressor learned from bodies whose joint centres are known (the generated
//! population's rig joints), in the spirit of SMPL's `J_regressor`.
//!
//! Each joint keeps the support of the paper's min-weight rule (the vertices both adjacent
//! bones move, at most `max_support` of the strongest) and its weights `w0`, then takes a
//! correction `d` by ridge regression over the training bodies:
//!
//! ```text
//! minimise  sum_n sum_c ( sum_i (w0_i + d_i) v_i^n[c] - J^n[c] )^2 + lambda ||d||^2
//! ```
//!
//! with the vertex coordinates centred per body and coordinate, so that `sum_i d_i = 0`
//! holds exactly: the weights still sum to one and one scalar per vertex serves x, y and z,
//! so the regressor moves with any rigid motion of the mesh. Joints that share a rest
//! position with their parent (the release's multi-axis chains) share its row.

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::model::skeleton::{JointRegressor, Skeleton};
use nalgebra::{DMatrix, DVector};

/// Fit result: the regressor and its training residual (mean joint distance, mm) before and
/// after the correction.
pub struct RegressorFit {
    pub regressor: JointRegressor,
    pub mean_error_min_weight_mm: f64,
    pub mean_error_mm: f64,
}

/// Fit a regressor to `joints` (per body, J centres, mm) of `meshes` (per body, N vertices,
/// mm, the same frame as its joints), starting from `start` (the min-weight rule) on
/// `skeleton`. Uses at most `max_samples` bodies.
pub fn fit_joint_regressor(
    start: &JointRegressor,
    skeleton: &Skeleton,
    meshes: &[Vec<Vec3>],
    joints: &[Vec<Vec3>],
    max_support: usize,
    max_samples: usize,
) -> Result<RegressorFit> {
    let nj = skeleton.len();
    if meshes.len() != joints.len() || meshes.is_empty() {
        return Err(Error::invalid(format!(
            "joint regressor: {} meshes but {} joint sets",
            meshes.len(),
            joints.len()
        )));
    }
    if let Some(j) = joints.iter().find(|j| j.len() != nj) {
        return Err(Error::invalid(format!(
            "joint regressor: a body has {} joints, the skeleton {nj}",
            j.len()
        )));
    }
    let ns = meshes.len().min(max_samples.max(1));
    let mut rows = start.rows.clone();
    let offsets = start.offsets.clone();
    for &j in &skeleton.order {
        let jt = &skeleton.joints[j];
        if let Some(p) = jt.parent {
            if (jt.rest - skeleton.joints[p].rest).norm() < 1e-6 {
                rows[j] = rows[p].clone();
                continue;
            }
        }
        if start.rows[j].is_empty() {
            continue;
        }
        let mut row = start.rows[j].clone();
        row.sort_by(|a, b| b.1.total_cmp(&a.1));
        row.truncate(max_support.max(1));
        let sum: f64 = row.iter().map(|r| r.1).sum();
        row.iter_mut().for_each(|r| r.1 /= sum);
        let m = row.len();
        let mut u = DMatrix::<f64>::zeros(3 * ns, m);
        let mut r = DVector::<f64>::zeros(3 * ns);
        for n in 0..ns {
            for c in 0..3 {
                let k = 3 * n + c;
                let mean = row
                    .iter()
                    .map(|&(i, _)| meshes[n][i as usize][c])
                    .sum::<f64>()
                    / m as f64;
                let pred: f64 = row.iter().map(|&(i, w)| w * meshes[n][i as usize][c]).sum();
                for (q, &(i, _)) in row.iter().enumerate() {
                    u[(k, q)] = meshes[n][i as usize][c] - mean;
                }
                r[k] = joints[n][j][c] - pred;
            }
        }
        let mut a = u.transpose() * &u;
        let lambda = 1e-3 * a.trace() / m as f64 + 1e-9;
        for q in 0..m {
            a[(q, q)] += lambda;
        }
        let b = u.transpose() * &r;
        let d = a
            .cholesky()
            .ok_or_else(|| {
                Error::invalid(format!(
                    "joint regressor: joint {j} system not positive definite"
                ))
            })?
            .solve(&b);
        rows[j] = row
            .iter()
            .enumerate()
            .map(|(q, &(i, w))| (i, w + d[q]))
            .collect();
    }
    let reg = JointRegressor { rows, offsets };
    let err = |r: &JointRegressor| -> f64 {
        let mut s = 0.0;
        for (m, js) in meshes.iter().zip(joints) {
            let flat: Vec<f64> = m.iter().flat_map(|p| p.iter().copied()).collect();
            let pj = r.apply(&flat);
            s += pj.iter().zip(js).map(|(a, b)| (a - b).norm()).sum::<f64>() / nj as f64;
        }
        s / meshes.len() as f64
    };
    Ok(RegressorFit {
        mean_error_min_weight_mm: err(start),
        mean_error_mm: err(&reg),
        regressor: reg,
    })
}
