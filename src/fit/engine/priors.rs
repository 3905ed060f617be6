//! The priors on shape, angles and scale, and the limits of the angles.

use super::*;

/// Prior weights (per unit² of shape coefficient, angle, scale) in the data's units (mm²).
pub(super) struct PriorWeights {
    pub(super) shape: Vec<f64>,
    /// Per angle of a pose (the model's joint order without the root).
    pub(super) angle: Vec<f64>,
    /// Of the difference of an angle between consecutive frames (0: none).
    pub(super) coupling: f64,
    pub(super) scale: f64,
}

pub(super) fn prior_weights(model: &SScape, k: usize, opts: &FitOptions) -> PriorWeights {
    let s2 = opts.data_sigma_mm * opts.data_sigma_mm;
    PriorWeights {
        shape: (0..k)
            .map(|q| s2 / (opts.shape_sd_factor.powi(2) * model.eigenvalues[q].max(1e-9)))
            .collect(),
        angle: angle_sds(model, opts)
            .iter()
            .map(|sd| s2 / (sd * sd))
            .collect(),
        coupling: opts.pose_coupling_sd.map_or(0.0, |sd| s2 / (sd * sd)),
        scale: s2 / (opts.scale_sd * opts.scale_sd),
    }
}

pub(super) fn add_priors(
    pw: &PriorWeights,
    state: &FitState,
    lay: &Layout,
    h: &mut DMatrix<f64>,
    g: &mut DVector<f64>,
) {
    for q in 0..lay.k {
        h[(q, q)] += pw.shape[q];
        g[q] += pw.shape[q] * state.shape[q];
    }
    let sc = lay.scale();
    h[(sc, sc)] += pw.scale;
    g[sc] += pw.scale * (state.scale - 1.0);
    for (f, p) in state.poses.iter().enumerate() {
        for (a, &x) in p.angles.iter().enumerate() {
            let i = lay.angle(f, a);
            h[(i, i)] += pw.angle[a];
            g[i] += pw.angle[a] * x;
        }
    }
    if pw.coupling > 0.0 {
        for f in 1..state.poses.len() {
            let (p, q) = (&state.poses[f - 1], &state.poses[f]);
            for (a, (&x0, &x1)) in p.angles.iter().zip(&q.angles).enumerate() {
                let (i0, i1) = (lay.angle(f - 1, a), lay.angle(f, a));
                let w = pw.coupling;
                h[(i0, i0)] += w;
                h[(i1, i1)] += w;
                h[(i0, i1)] -= w;
                h[(i1, i0)] -= w;
                g[i0] += w * (x0 - x1);
                g[i1] += w * (x1 - x0);
            }
        }
    }
}

/// Largest |angle| per pose angle (radians): `opts.angle_limit`, and for the ankles
/// [`ANKLE_LIMIT_RAD`] (a standing person's feet; without it a foot seen only above the
/// floor cut can fold through the floor).
pub fn angle_limits(model: &SScape, opts: &FitOptions) -> Vec<f64> {
    let mut out = vec![opts.angle_limit; model.n_joints() - 1];
    for a in angles_of(model, |name| name.ends_with("ankle")) {
        out[a] = opts.angle_limit.min(ANKLE_LIMIT_RAD);
    }
    out
}

/// The pose angle indices (the model's joint order without the root) of the joints whose
/// names `is` accepts.
pub(super) fn angles_of(model: &SScape, is: impl Fn(&str) -> bool) -> Vec<usize> {
    let root = model.skeleton.root;
    (0..model.n_joints())
        .filter(|&j| j != root && is(&model.skeleton.joints[j].name))
        .map(|j| Pose::angle_index(root, j))
        .collect()
}

/// The prior's s.d. of each angle of a pose (radians, the model's joint order without the
/// root): `angle_sd`, and `standing_sd` for the knees and ankles when given.
pub fn angle_sds(model: &SScape, opts: &FitOptions) -> Vec<f64> {
    let mut out = vec![opts.angle_sd; model.n_joints() - 1];
    if let Some(sd) = opts.standing_sd {
        for a in angles_of(model, |name| {
            name.ends_with("knee") || name.ends_with("ankle")
        }) {
            out[a] = sd;
        }
    }
    out
}

/// Range of the ankles' angles, +-radians (about 57 degrees of flexion either way).
pub const ANKLE_LIMIT_RAD: f64 = 1.0;
