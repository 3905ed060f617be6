//! `evaluate` as a library operation: the paper's measure (the same model fitted to a laser
//! scan of the person, per-vertex errors in the standard posture) and, with the true body,
//! the truth metrics beside the trivial baseline.

use crate::error::{Error, Result};
use crate::fit::engine::{fit_space, FitState};
use crate::fit::evaluate::{
    error_stats, errors_after_alignment, fit_scan, vertex_errors, ErrorStats,
};
use crate::fit::reconstruct::{landmark_pairs, posed_frame, standard_posture};
use crate::fit::truth::TruthReport;
use crate::geometry::{Mesh, Vec3};
use crate::io::atomic::{write_bytes_atomic, write_json_atomic};
use crate::io::{path_for_json, read_mesh, write_mesh};
use crate::measure::{Measurements, Topology};
use crate::model::SScape;
use crate::ops::reconstruct::{files as fit_files, Params};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The files of an `evaluate` result directory.
pub mod files {
    /// The reconstruction in the standard posture coloured by its error (PLY, mm).
    pub const ERRORS_PLY: &str = "errors.ply";
    /// `vertex,error_mm` per vertex.
    pub const ERRORS_CSV: &str = "errors.csv";
    /// The laser-scan fit in the standard posture (PLY, mm).
    pub const GROUND_TRUTH_FIT: &str = "ground_truth_fit.ply";
    /// The report ([`super::EvaluateReport`]).
    pub const REPORT: &str = "report.json";
    /// The cumulative error curve and the heat maps (PNG).
    pub const CURVE: &str = "curve.png";
    pub const HEAT_FRONT: &str = "heat_front.png";
    pub const HEAT_BACK: &str = "heat_back.png";
}

/// Inputs of `evaluate`.
#[derive(Clone, Debug)]
pub struct EvalInputs {
    /// A `reconstruct` result directory.
    pub fit: PathBuf,
    pub scan: PathBuf,
    pub scan_landmarks: Option<PathBuf>,
    /// The true body in the standard posture (template topology); `truth_front.ply` and
    /// `truth_back.ply` beside it add the posed surfaces.
    pub truth: Option<PathBuf>,
    pub model: Option<PathBuf>,
    /// Components of the paper's per-vertex comparison (the first K of the fit; None: as
    /// fitted). The truth metrics are of the body as reconstructed.
    pub components: Option<usize>,
    pub out: PathBuf,
}

/// How the laser scan was fitted.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GroundTruthFit {
    pub scan: String,
    pub fit_components: usize,
    pub landmarks_used: usize,
    pub seconds: f64,
    /// Mean model-to-scan pair distance at the end (mm).
    pub mean_pair_mm: Option<Vec<f64>>,
    /// The laser-scan fit against the true body (mm per vertex), with `--truth`.
    pub truth_mean_mm: Option<f64>,
}

/// `report.json` of an evaluation (mm).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct EvaluateReport {
    /// The joint fit against the laser-scan fit, per vertex in the standard posture.
    #[serde(flatten)]
    pub stats: ErrorStats,
    pub independent_front: ErrorStats,
    pub independent_back: ErrorStats,
    /// The joint fit against the true body (per vertex, after alignment).
    pub truth: Option<ErrorStats>,
    pub truth_metrics: Option<TruthReport>,
    pub laser_scan_fit_measurements: Measurements,
    pub ground_truth_fit: GroundTruthFit,
    pub model: String,
    pub components: usize,
    pub fitted_components: usize,
    pub units: String,
}

/// The true body for `evaluate --truth P`: P (standard posture, template topology) and, when
/// they lie beside it, `truth_front.ply` and `truth_back.ply` (each frame's camera frame).
fn read_truth(p: &Path) -> Result<(Mesh, Vec<Mesh>)> {
    let rest = read_mesh(p)?;
    let dir = p.parent().unwrap_or(Path::new("."));
    let posed: Vec<Mesh> = ["truth_front.ply", "truth_back.ply"]
        .iter()
        .map(|n| dir.join(n))
        .filter(|q| q.exists())
        .map(|q| read_mesh(&q))
        .collect::<Result<_>>()?;
    Ok((rest, if posed.len() == 2 { posed } else { Vec::new() }))
}

/// The model to evaluate `params` with: `model`, else the one it names; refused when it is
/// not the model the fit was made with (a fit judged with another model reads tens of mm
/// off, silently).
fn evaluation_model(
    params: &Params,
    ppath: &Path,
    model: Option<&Path>,
) -> Result<(PathBuf, SScape)> {
    let named = params.model.as_ref().map(PathBuf::from);
    let model_path = model
        .map(Path::to_path_buf)
        .or_else(|| named.clone())
        .ok_or_else(|| Error::parse(ppath, 0, "no model named; pass --model"))?;
    let m = crate::model::read_model(&model_path)?;
    if let Some(fit_model) = named {
        let same_file = fit_model == model_path
            || matches!(
                (std::fs::canonicalize(&fit_model), std::fs::canonicalize(&model_path)),
                (Ok(a), Ok(b)) if a == b
            );
        if !same_file {
            if let Ok(f) = crate::model::read_model(&fit_model) {
                if f.mean != m.mean || f.eigenvalues != m.eigenvalues {
                    return Err(Error::parse(
                        &model_path,
                        0,
                        format!(
                            "not the model the fit was made with ({}, named in {}): evaluate with that model",
                            fit_model.display(),
                            ppath.display()
                        ),
                    ));
                }
            }
        }
    }
    Ok((model_path, m))
}

/// Write the per-vertex errors: the coloured mesh, the CSV, the pictures.
fn write_errors(dir: &Path, model: &SScape, std_joint: &[Vec3], errors: &[f64]) -> Result<()> {
    let mut mesh = model.mesh_from(std_joint);
    mesh.colors = Some(
        errors
            .iter()
            .map(|&e| crate::sensor::preview::colormap(e / 50.0))
            .collect(),
    );
    write_mesh(&dir.join(files::ERRORS_PLY), &mesh, "mm")?;
    let mut csv = String::from("vertex,error_mm\n");
    for (i, e) in errors.iter().enumerate() {
        csv += &format!("{i},{e:.4}\n");
    }
    write_bytes_atomic(&dir.join(files::ERRORS_CSV), csv.as_bytes())?;
    crate::render::pictures::error_pictures(model, std_joint, errors, dir)
}

/// The evaluation: the laser-scan fit, the errors, the outputs of [`files`] in `inp.out`
/// (all or nothing).
pub fn evaluate(inp: &EvalInputs) -> Result<EvaluateReport> {
    // The output set is checked before the work and written all or nothing.
    let set = crate::io::output::OutputSet::begin(&inp.out)?;
    let dir = set.dir().to_path_buf();
    let ppath = inp.fit.join(fit_files::PARAMS);
    let params = Params::read(&ppath)?;
    let (model_path, model) = evaluation_model(&params, &ppath, inp.model.as_deref())?;
    let fitted_k = params.components;
    let k = inp.components.unwrap_or(fitted_k);
    if k == 0 {
        return Err(Error::invalid("evaluate --components must be at least 1"));
    }
    if k > fitted_k {
        return Err(Error::parse(
            &ppath,
            0,
            format!(
                "evaluate --components {k}: the fit has {fitted_k} shape components (the comparison takes the first K of them; at most {fitted_k})"
            ),
        ));
    }
    // The laser-scan fit runs like the depth fit did (older params.json files: no richer
    // space).
    let fit_k = params.fit_components.unwrap_or(k);
    let full = params.joint();
    let truncated = |mut st: FitState| {
        st.shape.truncate(k);
        st
    };
    let joint = truncated(full.clone());
    let front = truncated(params.independent.front.clone());
    let back = truncated(params.independent.back.clone());
    let t0 = Instant::now();
    let scan = read_mesh(&inp.scan)?;
    let lms = match &inp.scan_landmarks {
        Some(p) => crate::sensor::lnd::read_landmarks(p)?,
        None => Vec::new(),
    };
    let so = crate::fit::evaluate::ScanFitOptions {
        fit_components: fit_k,
        ..crate::fit::evaluate::ScanFitOptions::reference()
    };
    let (gt, gt_reports) = fit_scan(&model, &scan, &lms, k, &so)?;
    let t_gt = t0.elapsed().as_secs_f64();
    let gt_std = standard_posture(&model, &gt);
    let std_joint = standard_posture(&model, &joint);
    let errors = vertex_errors(&std_joint, &gt_std);
    let ind = |st: &FitState| error_stats(&vertex_errors(&standard_posture(&model, st), &gt_std));
    let top = Topology::of(&model);
    let gt_measures = crate::measure::measure(&top, &gt_std)?;
    let (mut truth, mut truth_metrics, mut gt_vs_truth) = (None, None, None);
    if let Some(p) = &inp.truth {
        let (t, posed) = read_truth(p)?;
        gt_vs_truth = Some(error_stats(&errors_after_alignment(&gt_std, &t.positions)?).mean_mm);
        truth_metrics = Some(truth_metrics_of(&model, &top, &full, &t, &posed)?);
        truth = Some(error_stats(&errors_after_alignment(
            &std_joint,
            &t.positions,
        )?));
    }
    write_errors(&dir, &model, &std_joint, &errors)?;
    write_mesh(
        &dir.join(files::GROUND_TRUTH_FIT),
        &model.mesh_from(&gt_std),
        "mm",
    )?;
    let report = EvaluateReport {
        stats: error_stats(&errors),
        independent_front: ind(&front),
        independent_back: ind(&back),
        truth,
        truth_metrics,
        laser_scan_fit_measurements: gt_measures.measurements,
        ground_truth_fit: GroundTruthFit {
            scan: path_for_json(&inp.scan),
            fit_components: fit_space(k, fit_k, &model),
            landmarks_used: landmark_pairs(&model, &lms).len(),
            seconds: t_gt,
            mean_pair_mm: gt_reports.last().map(|r| r.mean_pair_mm.clone()),
            truth_mean_mm: gt_vs_truth,
        },
        model: path_for_json(&model_path),
        components: k,
        fitted_components: fitted_k,
        units: "mm, per-vertex Euclidean distance in the model's standard posture (truth_metrics: see its own units)".into(),
    };
    write_json_atomic(&dir.join(files::REPORT), &report)?;
    set.commit()?;
    Ok(report)
}

/// The reconstruction `full` (all its components, its front and back poses) and the trivial
/// baseline against the true body: `rest` in the standard posture and, if given, `posed`
/// (front, back) in each frame's camera frame.
pub fn truth_metrics_of(
    model: &SScape,
    top: &Topology,
    full: &FitState,
    rest: &Mesh,
    posed: &[Mesh],
) -> Result<TruthReport> {
    use crate::fit::truth::{baseline_state, Body, Truth};
    let truth = Truth::new(
        top,
        Body {
            rest: &rest.positions,
            posed: posed.iter().map(|m| m.positions.as_slice()).collect(),
        },
    )?;
    let frames = if posed.is_empty() {
        0
    } else {
        full.poses.len()
    };
    let meshes = |st: &FitState| -> (Vec<Vec3>, Vec<Vec<Vec3>>) {
        (
            standard_posture(model, st),
            (0..frames).map(|f| posed_frame(model, st, f)).collect(),
        )
    };
    let (fr, fp) = meshes(full);
    let base = baseline_state(model, full, truth.measures.measurements.stature_mm);
    let (br, bp) = meshes(&base);
    fn slices(p: &[Vec<Vec3>]) -> Vec<&[Vec3]> {
        p.iter().map(|v| v.as_slice()).collect()
    }
    TruthReport::new(
        top,
        &Body {
            rest: &fr,
            posed: slices(&fp),
        },
        &Body {
            rest: &br,
            posed: slices(&bp),
        },
        &truth,
    )
}
