//! The main job as one operation: a body from two segmented depth frames (the Helten et al.
//! protocol: each frame fitted alone, then one shared shape with a pose per frame), with
//! its meshes and measurements.

use crate::error::Result;
use crate::fit::engine::fit_space;
use crate::fit::reconstruct::{
    posed_frame, reconstruct_with_landmarks, standard_posture, ReconstructOptions, Reconstruction,
};
use crate::fit::segment::Segmented;
use crate::geometry::Vec3;
use crate::measure::BodyMeasures;
use crate::model::SScape;
use crate::sensor::lnd::Landmarks;

/// Shape components of the paper's protocol (its smallest space).
pub const PAPER_COMPONENTS: usize = 20;

/// What to fit.
#[derive(Clone, Debug)]
pub struct BodyOptions {
    /// Shape components of the result; 0: every component the fits run with (the most
    /// accurate body), or [`PAPER_COMPONENTS`] when `fit_components` is 0.
    pub components: usize,
    /// Shape components the fits run with (at least `components`, at most the model's;
    /// 0: no richer space), see [`ReconstructOptions::fit_components`].
    pub fit_components: usize,
}

impl Default for BodyOptions {
    fn default() -> Self {
        BodyOptions {
            components: 0,
            fit_components: ReconstructOptions::default().fit_components,
        }
    }
}

/// A reconstructed body.
#[derive(Clone, Debug)]
pub struct Body {
    /// Shape components the result keeps, and those the fits ran with.
    pub components: usize,
    pub fit_components: usize,
    /// The fits: independent front and back, the joint fit (shape, scale, a pose per frame),
    /// their reports and warnings.
    pub fit: Reconstruction,
    /// The joint fit posed in the front and the back frame's camera frame (N vertices, mm).
    pub fit_front: Vec<Vec3>,
    pub fit_back: Vec<Vec3>,
    /// The body in the model's standard posture (zero pose, fitted scale; N vertices, mm).
    pub standard: Vec<Vec3>,
    /// ISO 7250-1 measurements of the standard-posture body (docs/measurements.md).
    pub measures: BodyMeasures,
}

impl Body {
    /// Every warning of the reconstruction: each frame's segmentation's (front, back), then
    /// the fits'.
    pub fn warnings(&self, front: &Segmented, back: &Segmented) -> Vec<String> {
        front
            .warnings
            .iter()
            .chain(&back.warnings)
            .chain(&self.fit.warnings)
            .cloned()
            .collect()
    }

    /// The report fields every front end gives (the CLI's report.json, the Python result):
    /// components, points per frame, the frames' disagreement, surface noise and data σ
    /// (mm), each fit stage's report, the warnings.
    pub fn report(
        &self,
        front: &Segmented,
        back: &Segmented,
    ) -> serde_json::Map<String, serde_json::Value> {
        let points = |s: &Segmented| serde_json::json!({"valid_pixels": s.valid_pixels, "kept": s.kept, "floor_found": s.floor.is_some()});
        let r = &self.fit;
        let v = serde_json::json!({
            "components": self.components, "fit_components": self.fit_components,
            "points": {"front": points(front), "back": points(back)},
            "warnings": self.warnings(front, back),
            "frames_disagree_mm": r.frames_disagree_mm,
            "surface_noise_mm": {"front": r.surface_noise_mm[0], "back": r.surface_noise_mm[1]},
            "data_sigma_mm": {"front": r.data_sigma_mm[0], "back": r.data_sigma_mm[1], "joint": r.data_sigma_mm[2]},
            "fits": r.reports.iter().map(|(n, rep)| serde_json::json!({"stage": n, "report": rep})).collect::<Vec<_>>(),
        });
        match v {
            serde_json::Value::Object(m) => m,
            _ => unreachable!("a JSON object literal"),
        }
    }
}

/// Shape components of the result for `opts` with `model` (see [`BodyOptions::components`]).
pub fn result_components(model: &SScape, opts: &BodyOptions) -> usize {
    match (opts.components, fit_space(0, opts.fit_components, model)) {
        (0, 0) => PAPER_COMPONENTS.min(model.n_components()),
        (0, all) => all,
        (k, _) => k,
    }
}

/// Fit `model` to a front and a back frame (segmented, camera frame, mm), with the
/// landmarks placed on each (empty: none), and measure the result.
pub fn reconstruct_body(
    model: &SScape,
    front: &Segmented,
    back: &Segmented,
    landmarks: [&Landmarks; 2],
    opts: &BodyOptions,
) -> Result<Body> {
    let components = result_components(model, opts);
    let ro = ReconstructOptions {
        components,
        fit_components: opts.fit_components,
        ..Default::default()
    };
    let fit = reconstruct_with_landmarks(model, front, back, landmarks, &ro)?;
    let standard = standard_posture(model, &fit.joint);
    let measures = crate::measure::measure(&crate::measure::Topology::of(model), &standard)?;
    Ok(Body {
        components,
        fit_components: fit_space(components, opts.fit_components, model),
        fit_front: posed_frame(model, &fit.joint, 0),
        fit_back: posed_frame(model, &fit.joint, 1),
        standard,
        measures,
        fit,
    })
}
