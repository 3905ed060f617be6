//! Ground truth and errors: the same model fitted to a laser scan of the person (the
//! registration's S-SCAPE fit: pose from landmarks, then pose and shape on the surface), and
//! per-vertex Euclidean errors between two fits in the model's standard posture.

use super::engine::{fit, fit_space, FitOptions, FitReport, FitState, FrameTarget, Free};
use crate::error::{Error, Result};
use crate::geometry::align::absolute_orientation;
use crate::geometry::{Mesh, Vec3};
use crate::model::SScape;
use crate::sensor::lnd::Landmarks;
use std::collections::BTreeMap;

/// Thresholds (mm) reported as fractions of vertices below them.
pub const THRESHOLDS_MM: [f64; 6] = [5.0, 10.0, 15.0, 20.0, 30.0, 50.0];

/// Summary statistics of per-vertex errors (mm).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize, PartialEq)]
pub struct ErrorStats {
    pub mean_mm: f64,
    pub median_mm: f64,
    pub p90_mm: f64,
    pub max_mm: f64,
    /// Fraction of vertices with error below each threshold ("5", "10", ... mm).
    pub fraction_below_mm: BTreeMap<String, f64>,
}

/// Statistics of `errors` (mm).
pub fn error_stats(errors: &[f64]) -> ErrorStats {
    let mut s = errors.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len().max(1);
    let q = |f: f64| {
        s.get(((n - 1) as f64 * f).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    ErrorStats {
        mean_mm: s.iter().sum::<f64>() / n as f64,
        median_mm: q(0.5),
        p90_mm: q(0.9),
        max_mm: s.last().copied().unwrap_or(f64::NAN),
        fraction_below_mm: THRESHOLDS_MM
            .iter()
            .map(|&t| {
                (
                    format!("{t}"),
                    s.iter().filter(|&&e| e < t).count() as f64 / n as f64,
                )
            })
            .collect(),
    }
}

pub use crate::stats::cumulative_curve;

/// Vertex-to-vertex distances (mm) of two meshes in one topology.
pub fn vertex_errors(a: &[Vec3], b: &[Vec3]) -> Vec<f64> {
    a.iter().zip(b).map(|(p, q)| (p - q).norm()).collect()
}

/// Vertex-to-vertex distances after rigidly aligning `fit` to `truth` (both one topology):
/// for comparing a standard-posture fit with a true body in another frame.
pub fn errors_after_alignment(fit: &[Vec3], truth: &[Vec3]) -> Result<Vec<f64>> {
    if fit.len() != truth.len() {
        return Err(Error::invalid(format!(
            "truth mesh has {} vertices, the fit {}",
            truth.len(),
            fit.len()
        )));
    }
    let t = absolute_orientation(fit, truth, None, false)?;
    Ok(fit
        .iter()
        .zip(truth)
        .map(|(p, q)| (t.apply(p) - q).norm())
        .collect())
}

/// How [`fit_scan`] treats the scan.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ScanFitOptions {
    /// Match the model's hands too (the paper's release excludes them: CAESAR hands are
    /// poorly scanned).
    pub hands: bool,
    /// Shape prior s.d. as a multiple of each eigenvalue's.
    pub shape_sd_factor: f64,
    /// Weight of scan-to-model pairs (model-to-scan pairs have weight 1).
    pub data_to_model: f64,
    /// Shape components the fit runs with (at least the asked ones, at most the model's); the
    /// result keeps the asked number (`ReconstructOptions::fit_components`, the same scheme).
    pub fit_components: usize,
    /// Weight of each landmark residual (per mm²) in the pose-and-shape stage, against the
    /// data term's 2,000 effective pairs of s.d. 10 mm (a total weight of 20 per mm²).
    pub landmark_weight: f64,
}

impl Default for ScanFitOptions {
    /// The release's setting: hands excluded, pairs both ways, the engine's usual shape
    /// prior (`register` without `--hands`; `evaluate` matches the hands too, see
    /// [`ScanFitOptions::reference`]).
    fn default() -> Self {
        ScanFitOptions {
            hands: false,
            shape_sd_factor: 0.5,
            data_to_model: 1.0,
            fit_components: super::reconstruct::FIT_COMPONENTS,
            landmark_weight: 0.005,
        }
    }
}

impl ScanFitOptions {
    /// The laser-scan fit that `evaluate` judges a reconstruction against (the paper's
    /// measure): the release's setting with the hands matched. A laser scan sees the hands
    /// all round; left out (the release's choice, for CAESAR's poorly scanned hands) they
    /// hang where the prior puts them, and the reference drifts from the true body
    /// (measured: BENCHMARKS.md, "Reconstruction defaults").
    pub fn reference() -> Self {
        ScanFitOptions {
            hands: true,
            ..ScanFitOptions::default()
        }
    }

    /// For clean, complete scans (the project's virtual laser scans), used by `register`:
    /// hands matched, model-to-scan pairs only (a full scan covers the body; scan-to-model
    /// pairs only pull at unmodelled detail), a weaker shape prior. No richer space
    /// (`fit_components` 0): the fitted mesh itself, not a
    /// projection of a richer fit, seeds the registration. The landmarks weigh 1,000 times
    /// more than in the default (5 per mm²: 65 landmarks then outweigh the surface term),
    /// for a scan's landmarks are placed on the body itself (2 mm per axis in our scans) and
    /// pin what the surface leaves free: where along a limb a vertex belongs (measured:
    /// BENCHMARKS.md, "Registration defaults").
    pub fn clean_scan() -> Self {
        ScanFitOptions {
            hands: true,
            shape_sd_factor: 2.0,
            data_to_model: 0.0,
            fit_components: 0,
            landmark_weight: 5.0,
        }
    }
}

/// Fit the model to a full scan (points with normals, mm): landmarks (>= 4 shared with the
/// model) give the starting similarity; a pose-only fit with the landmark term follows, then
/// pose, shape and scale on the surface.
pub fn fit_scan(
    model: &SScape,
    scan: &Mesh,
    landmarks: &Landmarks,
    components: usize,
    so: &ScanFitOptions,
) -> Result<(FitState, Vec<FitReport>)> {
    let normals = match &scan.normals {
        Some(n) => n.clone(),
        None => super::segment::estimate_normals(&scan.positions)?,
    };
    let mut target = FrameTarget::new(scan.positions.clone(), normals, false)?;
    let pairs = super::landmarks::landmark_pairs(model, landmarks);
    let mut pose = model.zero_pose();
    let scale = 1.0;
    if pairs.len() >= 4 {
        pose = super::landmarks::pose_from_landmarks(model, &pairs)?;
        target.landmarks = pairs;
    } else {
        // No landmarks: centroids, axes as they are.
        let mean = model.posed(&[], &model.zero_pose());
        let c = scan.positions.iter().fold(Vec3::zeros(), |a, p| a + p) / scan.len() as f64;
        let m = mean.iter().fold(Vec3::zeros(), |a, p| a + p) / mean.len() as f64;
        pose.translation = c - m;
    }
    // The fit runs with `so.fit_components` (at least `components`); the result keeps the
    // first `components` (see `ReconstructOptions::fit_components`).
    let k_out = components;
    let mut st = FitState {
        shape: vec![0.0; fit_space(k_out, so.fit_components, model)],
        scale,
        poses: vec![pose],
    };
    let frames = std::slice::from_ref(&target);
    let base = FitOptions {
        landmark_weight: 0.05,
        effective_pairs: 2000.0,
        shape_sd_factor: so.shape_sd_factor,
        data_to_model: so.data_to_model,
        hands: [so.hands; 2],
        ..FitOptions::default()
    };
    let r1 = fit(
        model,
        frames,
        &mut st,
        &FitOptions {
            iterations: 10,
            gate_start_mm: 200.0,
            gate_end_mm: 80.0,
            ..base.clone()
        },
        Free::Pose,
    )?;
    let r2 = fit(
        model,
        frames,
        &mut st,
        &FitOptions {
            iterations: 25,
            gate_start_mm: 80.0,
            gate_end_mm: 25.0,
            landmark_weight: so.landmark_weight,
            ..base
        },
        Free::All,
    )?;
    st.shape.truncate(k_out);
    Ok((st, vec![r1, r2]))
}
