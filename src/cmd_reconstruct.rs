//! Commands of the main job: reconstruct, evaluate, demo.

use bodyfit::error::{Error, Result};
use bodyfit::fit::engine::fit_space;
use bodyfit::fit::evaluate::{
    error_stats, errors_after_alignment, fit_scan, vertex_errors, ErrorStats,
};
use bodyfit::fit::reconstruct::{
    landmark_pairs, posed_frame, standard_posture, ReconstructOptions,
};
use bodyfit::fit::segment::{from_cloud, segment_frame, segment_masked, Segmented};
use bodyfit::geometry::{Mesh, Vec3};
use bodyfit::io::atomic::{write_bytes_atomic, write_json_atomic};
use bodyfit::io::{path_for_json, read_mesh, write_mesh};
use bodyfit::model::{self, SScape};
use bodyfit::sensor::depth::DepthFrame;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Units of a point-cloud input.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Units {
    /// The unit the file states (PLY `comment units: m`), else a guess from the extent
    /// (under 10 units: metres; 80-300: centimetres; else millimetres).
    Auto,
    M,
    Cm,
    Mm,
}

/// Inputs of `reconstruct`.
pub struct Inputs {
    pub front: PathBuf,
    pub back: PathBuf,
    pub intrinsics: Option<PathBuf>,
    /// Depth units per metre of PNG frames; `None`: the intrinsics file's `depth_scale`,
    /// else 1000.
    pub depth_scale: Option<f64>,
    pub units: Units,
    pub model: PathBuf,
    pub components: usize,
    /// Shape components the fits run with (`ReconstructOptions::fit_components`).
    pub fit_components: usize,
    /// Landmark files placed on the front and the back frame (mm, camera frame), if any.
    pub landmarks: [Option<PathBuf>; 2],
    /// Person masks of the front and the back frame (PNG, non-zero = person), if any: the
    /// person search is skipped for that frame.
    pub masks: [Option<PathBuf>; 2],
    pub out: PathBuf,
}

/// A loaded frame: its segmentation and what it was.
pub struct Loaded {
    pub seg: Segmented,
    pub size: Option<(usize, usize)>,
}

/// Load and segment one input (16-bit PNG, EXR, or a segmented PLY/OBJ point cloud); a
/// depth frame with a person `mask` (PNG, non-zero = person) skips the person search.
pub fn load(
    path: &Path,
    intrinsics: Option<&Path>,
    depth_scale: Option<f64>,
    units: Units,
    mask: Option<&Path>,
) -> Result<Loaded> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "png" | "exr" => {
            let c = DepthFrame::read_with_camera(path, intrinsics, depth_scale)?;
            let mut seg = match mask {
                Some(m) => {
                    let mk = bodyfit::sensor::depth::Mask::read_png(m)?;
                    segment_masked(path, &c.frame, &c.intrinsics, &mk, m)?
                }
                None => segment_frame(path, &c.frame, &c.intrinsics)?,
            };
            seg.warnings.extend(c.notes);
            Ok(Loaded { seg, size: Some((c.frame.width, c.frame.height)) })
        }
        "ply" | "obj" => {
            if let Some(m) = mask {
                return Err(Error::parse(
                    m,
                    0,
                    format!(
                        "a person mask goes with a depth frame; {} is a point cloud (already the person)",
                        path.display()
                    ),
                ));
            }
            let mut m = read_mesh(path)?;
            scale_to_mm(path, &mut m, units)?;
            m.faces.clear();
            Ok(Loaded { seg: from_cloud(path, &m)?, size: None })
        }
        e => Err(Error::parse(path, 0, format!("unknown input {e:?}: expected a 16-bit .png, .exr, or a segmented .ply/.obj point cloud"))),
    }
}

/// Scale a mesh or point cloud read from `path` to millimetres: `units`, else the unit the
/// file states (PLY `comment units: m`, OBJ `# units: m`), else a guess from its extent
/// (under 10 units: metres; 80-300: centimetres), warning when the extent is not a
/// person's. Returns the factor applied (1000, 10 or 1).
pub fn scale_to_mm(path: &Path, m: &mut Mesh, units: Units) -> Result<f64> {
    let (lo, hi) = m
        .bounds()
        .ok_or_else(|| Error::parse(path, 0, "empty point cloud"))?;
    let extent = (hi - lo).max();
    let factor = match units {
        Units::M => 1000.0,
        Units::Cm => 10.0,
        Units::Mm => 1.0,
        Units::Auto => match bodyfit::io::stated_units(path).as_deref() {
            Some("mm" | "millimetre" | "millimeter" | "millimetres" | "millimeters") => 1.0,
            Some("cm" | "centimetre" | "centimeter" | "centimetres" | "centimeters") => 10.0,
            Some("m" | "metre" | "meter" | "metres" | "meters") => 1000.0,
            Some(u) => {
                return Err(Error::parse(
                    path,
                    0,
                    format!(
                    "the file states units {u:?}: bodyfit reads mm, cm or m (pass --units to override)"
                ),
                ))
            }
            None => {
                let (f, name) = if extent < 10.0 {
                    (1000.0, "metres")
                } else if (80.0..300.0).contains(&extent) {
                    (10.0, "centimetres")
                } else {
                    (1.0, "")
                };
                if f != 1.0 {
                    eprintln!(
                        "note: {} looks like {name} (extent {extent:.3}); pass --units to override",
                        path.display()
                    );
                }
                f
            }
        },
    };
    if factor != 1.0 {
        m.positions.iter_mut().for_each(|p| *p *= factor);
    }
    let extent_mm = extent * factor;
    if !(300.0..4000.0).contains(&extent_mm) {
        eprintln!(
            "warning: {} spans {extent_mm:.0} mm: is --units right?",
            path.display()
        );
    }
    Ok(factor)
}

/// Read the landmarks placed on a frame (none without a file) and check them against the
/// frame: names the model does not know are reported, and landmarks that do not lie on the
/// segmented person (median distance to its points over 150 mm) are an error: wrong units
/// or another frame's coordinates. Returns the landmarks and how many of them the model
/// knows (the fit's landmark pairs).
fn read_frame_landmarks(
    model: &SScape,
    path: Option<&Path>,
    seg: &Segmented,
) -> Result<(bodyfit::sensor::lnd::Landmarks, usize)> {
    let Some(path) = path else {
        return Ok((Vec::new(), 0));
    };
    let lms = bodyfit::sensor::lnd::read_landmarks(path)?;
    let unknown: Vec<&str> = lms
        .iter()
        .filter(|(n, _)| model.landmark(n).is_none())
        .map(|(n, _)| n.as_str())
        .collect();
    if !unknown.is_empty() {
        eprintln!(
            "note: {}: {} landmark(s) the model does not know, ignored: {}",
            path.display(),
            unknown.len(),
            unknown.join(", ")
        );
    }
    let pairs = landmark_pairs(model, &lms);
    if pairs.len() < 4 {
        return Err(Error::parse(
            path,
            0,
            format!(
                "{} landmark(s) with a position that the model knows; at least 4 are needed",
                pairs.len()
            ),
        ));
    }
    let index = bodyfit::geometry::nearest::PointIndex::new(&seg.points)?;
    let mut d: Vec<f64> = pairs.iter().map(|(_, p)| index.nearest(p).1).collect();
    d.sort_by(f64::total_cmp);
    let median = d[d.len() / 2];
    if median > 150.0 {
        return Err(Error::parse(
            path,
            0,
            format!("the landmarks do not lie on the segmented person (median distance {median:.0} mm): they must be in mm, in this frame's camera coordinates"),
        ));
    }
    Ok((lms, pairs.len()))
}

/// Write `measurements.json`: `{"units": "mm", "measurements": {...}, "torso_sections": {...}}`.
pub fn write_measurements(path: &Path, m: &bodyfit::measure::BodyMeasures) -> Result<()> {
    write_json_atomic(
        path,
        &serde_json::json!({"units": "mm", "measurements": m.measurements, "torso_sections": m.sections,
            "definitions": "ISO 7250-1 after docs/measurements.md, on the body in its standard posture"}),
    )
}

/// Run the protocol and write every output into `out`.
pub fn run_reconstruct(inp: &Inputs) -> Result<serde_json::Value> {
    // The output set is checked before the work and written all or nothing.
    let set = bodyfit::io::output::OutputSet::begin(&inp.out)?;
    let dir = set.dir().to_path_buf();
    let t0 = Instant::now();
    let model = model::read_model(&inp.model)?;
    let t_model = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let front = load(
        &inp.front,
        inp.intrinsics.as_deref(),
        inp.depth_scale,
        inp.units,
        inp.masks[0].as_deref(),
    )?;
    let back = load(
        &inp.back,
        inp.intrinsics.as_deref(),
        inp.depth_scale,
        inp.units,
        inp.masks[1].as_deref(),
    )?;
    if let (Some(a), Some(b)) = (front.size, back.size) {
        if a != b {
            return Err(Error::invalid(format!(
                "front frame is {}x{} but back frame is {}x{}: both must come from one sensor",
                a.0, a.1, b.0, b.1
            )));
        }
    }
    let t_load = t1.elapsed().as_secs_f64();
    let (lf, used_f) = read_frame_landmarks(&model, inp.landmarks[0].as_deref(), &front.seg)?;
    let (lb, used_b) = read_frame_landmarks(&model, inp.landmarks[1].as_deref(), &back.seg)?;
    let t2 = Instant::now();
    let body = bodyfit::ops::reconstruct::reconstruct_body(
        &model,
        &front.seg,
        &back.seg,
        [&lf, &lb],
        &bodyfit::ops::reconstruct::BodyOptions {
            components: inp.components,
            fit_components: inp.fit_components,
        },
    )?;
    let t_fit = t2.elapsed().as_secs_f64();
    let (components, fit_k) = (body.components, body.fit_components);
    let r = &body.fit;
    write_mesh(
        &dir.join("fit_front.ply"),
        &model.mesh_from(&body.fit_front),
        "mm",
    )?;
    write_mesh(
        &dir.join("fit_back.ply"),
        &model.mesh_from(&body.fit_back),
        "mm",
    )?;
    write_mesh(
        &dir.join("shape.ply"),
        &model.mesh_from(&body.standard),
        "mm",
    )?;
    let params = serde_json::json!({
        "units": {"translation": "mm", "angles": "rad", "shape": "mm along unit eigenvectors", "frames": "camera frame of each depth frame (x right, y down, z forward)"},
        "model": path_for_json(&inp.model), "components": components, "fit_components": fit_k,
        "shape": r.joint.shape, "scale": r.joint.scale,
        "poses": {"front": r.joint.poses[0], "back": r.joint.poses[1]},
        "independent": {"front": r.front, "back": r.back},
        "pose_layout": "rotation (axis-angle, about the root joint), translation, one angle per non-root joint in the model's joint order",
    });
    write_json_atomic(&dir.join("params.json"), &params)?;
    write_measurements(&dir.join("measurements.json"), &body.measures)?;
    let fit_secs: serde_json::Map<String, serde_json::Value> = r
        .reports
        .iter()
        .map(|(n, rep)| (n.clone(), serde_json::json!(rep.seconds)))
        .collect();
    let mut report = body.report(&front.seg, &back.seg);
    for w in report["warnings"].as_array().into_iter().flatten() {
        eprintln!("warning: {}", w.as_str().unwrap_or_default());
    }
    report.extend(
        serde_json::json!({
            "front": path_for_json(&inp.front), "back": path_for_json(&inp.back), "masks": {"front": inp.masks[0].as_deref().map(path_for_json), "back": inp.masks[1].as_deref().map(path_for_json)}, "model": path_for_json(&inp.model),
            "landmarks_used": {"front": used_f, "back": used_b},
            "timings_s": {"model_load": t_model, "load_and_segment": t_load, "fits": fit_secs, "protocol_total": t_load + t_fit},
        })
        .as_object()
        .cloned()
        .unwrap_or_default(),
    );
    let report = serde_json::Value::Object(report);
    write_json_atomic(&dir.join("report.json"), &report)?;
    set.commit()?;
    Ok(report)
}

/// Inputs of `evaluate`.
pub struct EvalInputs {
    pub fit: PathBuf,
    pub scan: PathBuf,
    pub scan_landmarks: Option<PathBuf>,
    pub truth: Option<PathBuf>,
    pub model: Option<PathBuf>,
    /// Components of the paper's per-vertex comparison (the first K of the fit; None: as
    /// fitted). The truth metrics are of the body as reconstructed.
    pub components: Option<usize>,
    pub out: PathBuf,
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

fn state(v: &serde_json::Value, what: &str) -> Result<bodyfit::fit::engine::FitState> {
    serde_json::from_value(v.clone())
        .map_err(|e| Error::invalid(format!("params.json: {what}: {e}")))
}

/// The evaluation: ground-truth fit to the scan, errors, outputs.
pub fn run_evaluate(inp: &EvalInputs) -> Result<serde_json::Value> {
    // The output set is checked before the work and written all or nothing.
    let set = bodyfit::io::output::OutputSet::begin(&inp.out)?;
    let dir = set.dir().to_path_buf();
    let ppath = inp.fit.join("params.json");
    let bytes = bodyfit::io::atomic::read_limited(&ppath, 16 << 20)?;
    let params: serde_json::Value = serde_json::from_slice(&bytes)
        .map_err(|e| Error::parse(&ppath, e.line(), format!("{e}")))?;
    let model_path = inp
        .model
        .clone()
        .or_else(|| params["model"].as_str().map(PathBuf::from))
        .ok_or_else(|| Error::parse(&ppath, 0, "no model named; pass --model"))?;
    let model = model::read_model(&model_path)?;
    // A fit judged with another model than it was made with reads tens of mm off, silently.
    if let Some(fit_model) = params["model"].as_str().map(PathBuf::from) {
        let same_file = fit_model == model_path
            || matches!(
                (std::fs::canonicalize(&fit_model), std::fs::canonicalize(&model_path)),
                (Ok(a), Ok(b)) if a == b
            );
        if !same_file {
            if let Ok(m) = model::read_model(&fit_model) {
                if m.mean != model.mean || m.eigenvalues != model.eigenvalues {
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
    let fitted_k = params["components"]
        .as_u64()
        .ok_or_else(|| Error::parse(&ppath, 0, "no 'components'"))? as usize;
    let k = inp.components.unwrap_or(fitted_k).min(fitted_k);
    if k == 0 {
        return Err(Error::invalid("evaluate --components must be at least 1"));
    }
    // The ground-truth fit runs like the depth fit did (older params.json files: no richer
    // space).
    let fit_k = params["fit_components"].as_u64().map_or(k, |v| v as usize);
    let full = bodyfit::fit::engine::FitState {
        shape: serde_json::from_value(params["shape"].clone())
            .map_err(|e| Error::parse(&ppath, 0, format!("shape: {e}")))?,
        scale: params["scale"].as_f64().unwrap_or(1.0),
        poses: ["front", "back"]
            .iter()
            .map(|f| serde_json::from_value(params["poses"][f].clone()))
            .collect::<std::result::Result<_, _>>()
            .map_err(|e| Error::parse(&ppath, 0, format!("poses: {e}")))?,
    };
    let truncated = |mut st: bodyfit::fit::engine::FitState| {
        st.shape.truncate(k);
        st
    };
    let joint = truncated(full.clone());
    let front = truncated(state(&params["independent"]["front"], "independent front")?);
    let back = truncated(state(&params["independent"]["back"], "independent back")?);
    let t0 = Instant::now();
    let scan = read_mesh(&inp.scan)?;
    let lms = match &inp.scan_landmarks {
        Some(p) => bodyfit::sensor::lnd::read_landmarks(p)?,
        None => Vec::new(),
    };
    let so = bodyfit::fit::evaluate::ScanFitOptions {
        fit_components: fit_k,
        ..Default::default()
    };
    let (gt, gt_reports) = fit_scan(&model, &scan, &lms, k, &so)?;
    let t_gt = t0.elapsed().as_secs_f64();
    let gt_std = standard_posture(&model, &gt);
    let std_joint = standard_posture(&model, &joint);
    let errors = vertex_errors(&std_joint, &gt_std);
    let stats = error_stats(&errors);
    let ind_front = error_stats(&vertex_errors(&standard_posture(&model, &front), &gt_std));
    let ind_back = error_stats(&vertex_errors(&standard_posture(&model, &back), &gt_std));
    let top = bodyfit::measure::Topology::of(&model);
    let gt_measures = bodyfit::measure::measure(&top, &gt_std)?;
    let mut truth_report = None;
    let (truth_stats, gt_vs_truth): (Option<ErrorStats>, Option<f64>) = match &inp.truth {
        Some(p) => {
            let (t, posed) = read_truth(p)?;
            let gt_err = error_stats(&errors_after_alignment(&gt_std, &t.positions)?).mean_mm;
            truth_report = Some(truth_metrics(&model, &top, &full, &t, &posed)?);
            (
                Some(error_stats(&errors_after_alignment(
                    &std_joint,
                    &t.positions,
                )?)),
                Some(gt_err),
            )
        }
        None => (None, None),
    };
    let mut mesh = model.mesh_from(&std_joint);
    mesh.colors = Some(
        errors
            .iter()
            .map(|&e| bodyfit::sensor::preview::colormap(e / 50.0))
            .collect(),
    );
    write_mesh(&dir.join("errors.ply"), &mesh, "mm")?;
    let mut csv = String::from("vertex,error_mm\n");
    for (i, e) in errors.iter().enumerate() {
        csv += &format!("{i},{e:.4}\n");
    }
    write_bytes_atomic(&dir.join("errors.csv"), csv.as_bytes())?;
    write_mesh(
        &dir.join("ground_truth_fit.ply"),
        &model.mesh_from(&gt_std),
        "mm",
    )?;
    bodyfit::render::pictures::error_pictures(&model, &std_joint, &errors, &dir)?;
    let report = serde_json::json!({
        "mean_mm": stats.mean_mm, "median_mm": stats.median_mm, "p90_mm": stats.p90_mm, "max_mm": stats.max_mm,
        "fraction_below_mm": stats.fraction_below_mm,
        "independent_front": ind_front, "independent_back": ind_back,
        "truth": truth_stats,
        "truth_metrics": truth_report,
        "laser_scan_fit_measurements": gt_measures.measurements,
        "ground_truth_fit": {"scan": path_for_json(&inp.scan), "fit_components": fit_space(k, fit_k, &model), "landmarks_used": landmark_pairs(&model, &lms).len(),
            "seconds": t_gt, "mean_pair_mm": gt_reports.last().map(|r| r.mean_pair_mm.clone()),
            "truth_mean_mm": gt_vs_truth},
        "model": path_for_json(&model_path), "components": k, "fitted_components": fitted_k,
        "units": "mm, per-vertex Euclidean distance in the model's standard posture (truth_metrics: see its own units)",
    });
    write_json_atomic(&dir.join("report.json"), &report)?;
    set.commit()?;
    Ok(report)
}

/// The reconstruction `full` (all its components, its front and back poses) and the trivial
/// baseline against the true body: `rest` in the standard posture and, if given, `posed`
/// (front, back) in each frame's camera frame.
pub fn truth_metrics(
    model: &SScape,
    top: &bodyfit::measure::Topology,
    full: &bodyfit::fit::engine::FitState,
    rest: &Mesh,
    posed: &[Mesh],
) -> Result<bodyfit::fit::truth::TruthReport> {
    use bodyfit::fit::truth::{baseline_state, Body, Truth, TruthReport};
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
    let meshes = |st: &bodyfit::fit::engine::FitState| -> (Vec<Vec3>, Vec<Vec<Vec3>>) {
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

/// One row of the demo table.
#[derive(serde::Serialize, Clone, Debug)]
pub struct DemoRow {
    pub id: String,
    pub model: String,
    pub components: usize,
    pub mean_mm: f64,
    pub fraction_below_mm: std::collections::BTreeMap<String, f64>,
    pub independent_front_mean_mm: f64,
    pub independent_back_mean_mm: f64,
    pub truth_mean_mm: Option<f64>,
    pub seconds: f64,
    /// The reconstructed body (all the components the fit ran with) and the trivial
    /// baseline against the true body.
    pub truth_metrics: Option<bodyfit::fit::truth::TruthReport>,
}

/// One subject of the demo: reconstruct from `dir`'s frames into `run/fit` (every component
/// the fit runs with), evaluate at `k` components against the laser-scan fit and against the
/// truth into `run/eval`.
pub fn demo_subject(
    dir: &Path,
    model: &Path,
    k: usize,
    landmarks: bool,
    run: &Path,
) -> Result<DemoRow> {
    let rep = run_reconstruct(&Inputs {
        front: dir.join("front.png"),
        back: dir.join("back.png"),
        intrinsics: Some(dir.join("intrinsics.json")),
        depth_scale: None,
        units: Units::Auto,
        model: model.to_path_buf(),
        components: 0,
        fit_components: ReconstructOptions::default().fit_components,
        landmarks: if landmarks {
            [
                Some(dir.join("front_landmarks.json")),
                Some(dir.join("back_landmarks.json")),
            ]
        } else {
            [None, None]
        },
        masks: [None, None],
        out: run.join("fit"),
    })?;
    let secs = rep["timings_s"]["protocol_total"]
        .as_f64()
        .unwrap_or(f64::NAN);
    let ev = run_evaluate(&EvalInputs {
        fit: run.join("fit"),
        scan: dir.join("laser/scan.ply"),
        scan_landmarks: Some(dir.join("laser/scan.lnd")),
        truth: Some(dir.join("truth_rest.ply")),
        model: None,
        components: Some(k),
        out: run.join("eval"),
    })?;
    Ok(DemoRow {
        id: String::new(),
        model: String::new(),
        components: k,
        mean_mm: ev["mean_mm"].as_f64().unwrap_or(f64::NAN),
        fraction_below_mm: serde_json::from_value(ev["fraction_below_mm"].clone())
            .unwrap_or_default(),
        independent_front_mean_mm: ev["independent_front"]["mean_mm"]
            .as_f64()
            .unwrap_or(f64::NAN),
        independent_back_mean_mm: ev["independent_back"]["mean_mm"]
            .as_f64()
            .unwrap_or(f64::NAN),
        truth_mean_mm: ev["truth"]["mean_mm"].as_f64(),
        seconds: secs,
        truth_metrics: serde_json::from_value(ev["truth_metrics"].clone()).ok(),
    })
}

/// reconstruct + evaluate on every subject of `fixtures/kinect`; with `landmarks`, each
/// frame's `front_landmarks.json` / `back_landmarks.json` are used.
pub fn run_demo(
    fixtures: &Path,
    models: &[(String, PathBuf)],
    components: &[usize],
    landmarks: bool,
    out: &Path,
) -> Result<Vec<DemoRow>> {
    let kinect = fixtures.join("kinect");
    let mut ids: Vec<String> = std::fs::read_dir(&kinect)
        .map_err(|e| Error::io(&kinect, e))?
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("front.png").exists())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    ids.sort();
    if ids.is_empty() {
        return Err(Error::invalid(format!(
            "no subjects (with front.png) under {}",
            kinect.display()
        )));
    }
    let mut rows = Vec::new();
    for (mname, mpath) in models {
        let available = match bodyfit::model::read_model(mpath) {
            Ok(m) => m.n_components(),
            Err(e) => {
                eprintln!("{mname}: skipped: {e}");
                continue;
            }
        };
        for &k in components {
            if k > available {
                // E.g. a space learned from 50 bodies has 49 components.
                eprintln!("{mname} {k}: skipped, the space has {available} components");
                continue;
            }
            for id in &ids {
                let d = kinect.join(id);
                let run = out.join(format!("{mname}-{k}")).join(id);
                let t = Instant::now();
                let result = demo_subject(&d, mpath, k, landmarks, &run).map(|mut r| {
                    r.id = id.clone();
                    r.model = mname.clone();
                    r
                });
                match result {
                    Ok(r) => {
                        println!(
                            "{:<4} {:<7} {:>3}  mean {:>6.2} mm  <15mm {:>5.1}%  (front {:>6.2}, back {:>6.2})  truth {:>6.2} mm  {:>5.2} s  [{:.1} s total]",
                            r.id, r.model, r.components, r.mean_mm, 100.0 * r.fraction_below_mm.get("15").copied().unwrap_or(0.0),
                            r.independent_front_mean_mm, r.independent_back_mean_mm, r.truth_mean_mm.unwrap_or(f64::NAN), r.seconds,
                            t.elapsed().as_secs_f64()
                        );
                        rows.push(r);
                    }
                    Err(e) => eprintln!("{id} {mname} {k}: failed: {e}"),
                }
            }
        }
    }
    Ok(rows)
}
