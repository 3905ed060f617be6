//! The main job as one operation: a body from two segmented depth frames (the Helten et al.
//! protocol: each frame fitted alone, then one shared shape with a pose per frame), with
//! its meshes and measurements.

use crate::error::{Error, Result};
use crate::fit::cloud_grid::{cloud_on_grid, grid_of_cloud};
use crate::fit::engine::{fit_space, FitState};
use crate::fit::reconstruct::{
    landmark_pairs, posed_frame, reconstruct_with_landmarks, standard_posture, ReconstructOptions,
    Reconstruction,
};
use crate::fit::segment::{from_cloud, segment_frame, segment_masked, Segmented};
use crate::geometry::Vec3;
use crate::io::atomic::write_json_atomic;
use crate::io::units::{scale_to_mm, Units};
use crate::io::{path_for_json, read_mesh, write_mesh};
use crate::measure::BodyMeasures;
use crate::model::SScape;
use crate::sensor::depth::DepthFrame;
use crate::sensor::lnd::Landmarks;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    /// The same body by ANSUR II's definitions, with its volume, mass and BMI.
    pub ansur: crate::measure::AnsurMeasurements,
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
    pub fn report(&self, front: &Segmented, back: &Segmented) -> BodyReport {
        let points = |s: &Segmented| FramePoints {
            valid_pixels: s.valid_pixels,
            kept: s.kept,
            floor_found: s.floor.is_some() && !s.floor_assumed,
        };
        let r = &self.fit;
        BodyReport {
            components: self.components,
            fit_components: self.fit_components,
            points: PerFrame {
                front: points(front),
                back: points(back),
            },
            warnings: self.warnings(front, back),
            frames_disagree_mm: r.frames_disagree_mm,
            surface_noise_mm: PerFrame {
                front: r.surface_noise_mm[0],
                back: r.surface_noise_mm[1],
            },
            data_sigma_mm: DataSigma {
                front: r.data_sigma_mm[0],
                back: r.data_sigma_mm[1],
                joint: r.data_sigma_mm[2],
            },
            fits: r
                .reports
                .iter()
                .map(|(n, rep)| StageReport {
                    stage: n.clone(),
                    report: rep.clone(),
                })
                .collect(),
        }
    }
}

/// One value per depth frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PerFrame<T> {
    pub front: T,
    pub back: T,
}

/// Points of one frame: pixels with a reading, person points kept, whether a floor was
/// found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FramePoints {
    pub valid_pixels: usize,
    pub kept: usize,
    pub floor_found: bool,
}

/// The data σ (mm) each fit ran with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DataSigma {
    pub front: f64,
    pub back: f64,
    pub joint: f64,
}

/// One fit stage ("front", "back", "joint", ...) and its report.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StageReport {
    pub stage: String,
    pub report: crate::fit::engine::FitReport,
}

/// What every front end reports of a reconstruction (mm).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BodyReport {
    /// Shape components of the result and of the fits.
    pub components: usize,
    pub fit_components: usize,
    pub points: PerFrame<FramePoints>,
    /// What was repaired or assumed (segmentation, sensor, fits).
    pub warnings: Vec<String>,
    /// How far the two frames' independent fits disagree (mm, mean per vertex).
    pub frames_disagree_mm: f64,
    pub surface_noise_mm: PerFrame<f64>,
    pub data_sigma_mm: DataSigma,
    pub fits: Vec<StageReport>,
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
    if components > model.n_components() {
        return Err(Error::invalid(format!(
            "--components {components}: the model has {} shape components",
            model.n_components()
        )));
    }
    crate::fit::segment::same_view(front, back)?;
    let mut fit = reconstruct_with_landmarks(model, front, back, landmarks, &ro)?;
    let ran = fit_space(components, opts.fit_components, model);
    if opts.fit_components != 0 && ran != opts.fit_components {
        fit.warnings.push(format!(
            "--fit-components {}: the fits ran with {ran} (at least --components {components}, at most the model's {})",
            opts.fit_components,
            model.n_components()
        ));
    }
    let standard = standard_posture(model, &fit.joint);
    let top = crate::measure::Topology::of(model);
    let measures = crate::measure::measure(&top, &standard)?;
    let ansur = crate::measure::measure_ansur(&top, &standard, &measures)?;
    Ok(Body {
        components,
        fit_components: fit_space(components, opts.fit_components, model),
        fit_front: posed_frame(model, &fit.joint, 0),
        fit_back: posed_frame(model, &fit.joint, 1),
        standard,
        measures,
        ansur,
        fit,
    })
}

// ---------------------------------------------------------------------------------------
// The command's workflow: frames on disk in, a result directory out.

/// The files of a `reconstruct` result directory.
pub mod files {
    /// The joint fit posed in the front frame's camera frame (PLY, mm).
    pub const FIT_FRONT: &str = "fit_front.ply";
    /// The joint fit posed in the back frame's camera frame (PLY, mm).
    pub const FIT_BACK: &str = "fit_back.ply";
    /// The body in the model's standard posture (PLY, mm).
    pub const SHAPE: &str = "shape.ply";
    /// The fitted parameters ([`super::Params`]).
    pub const PARAMS: &str = "params.json";
    /// The measurements ([`crate::measure::file::MeasurementsFile`]).
    pub const MEASUREMENTS: &str = "measurements.json";
    /// The report ([`super::ReconstructReport`]).
    pub const REPORT: &str = "report.json";
}

/// Inputs of `reconstruct`.
#[derive(Clone, Debug)]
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
    /// The person's up in the cameras' frame (x right, y down, z forward; any length), if
    /// known: a frame without a floor in view takes it instead of the person's long axis
    /// ([`Segmented::assume_up`]).
    pub up: Option<Vec3>,
    pub out: PathBuf,
}

/// Units of `params.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ParamsUnits {
    pub translation: String,
    pub angles: String,
    pub shape: String,
    pub frames: String,
}

impl Default for ParamsUnits {
    fn default() -> Self {
        ParamsUnits {
            translation: "mm".into(),
            angles: "rad".into(),
            shape: "mm along unit eigenvectors".into(),
            frames: "camera frame of each depth frame (x right, y down, z forward)".into(),
        }
    }
}

fn one() -> f64 {
    1.0
}

/// `params.json`: the fitted parameters of a reconstruction.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Params {
    #[serde(default)]
    pub units: ParamsUnits,
    /// The model the fit was made with (a path or `builtin:NAME`).
    pub model: Option<String>,
    /// Shape components of the result, and those the fits ran with (absent in older files:
    /// no richer space).
    pub components: usize,
    #[serde(default)]
    pub fit_components: Option<usize>,
    /// Shape coefficients (mm along unit eigenvectors) and global scale.
    pub shape: Vec<f64>,
    #[serde(default = "one")]
    pub scale: f64,
    /// The joint fit's pose in each frame.
    pub poses: PerFrame<crate::model::Pose>,
    /// The independent fits of each frame.
    pub independent: PerFrame<FitState>,
    #[serde(default)]
    pub pose_layout: String,
}

impl Params {
    /// Read and parse a `params.json`.
    pub fn read(path: &Path) -> Result<Params> {
        crate::io::atomic::read_json(path, 16 << 20)
    }

    /// The joint fit: the shared shape and scale, a pose per frame (front, back).
    pub fn joint(&self) -> FitState {
        FitState {
            shape: self.shape.clone(),
            scale: self.scale,
            poses: vec![self.poses.front.clone(), self.poses.back.clone()],
        }
    }
}

/// Timings of a reconstruction (seconds).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Timings {
    /// Reading the model; at the same time as the frames' loading.
    pub model_load: f64,
    /// Reading and segmenting the frames (the two at once: the longer of them).
    pub load_and_segment: f64,
    /// Each fit stage's time.
    pub fits: BTreeMap<String, f64>,
    /// Loading, segmentation and fitting: the whole protocol.
    pub protocol_total: f64,
}

/// `report.json` of a reconstruction.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReconstructReport {
    #[serde(flatten)]
    pub body: BodyReport,
    pub front: String,
    pub back: String,
    pub masks: PerFrame<Option<String>>,
    pub model: String,
    /// Landmarks of each frame that the model knows (the landmark term's pairs).
    pub landmarks_used: PerFrame<usize>,
    pub timings_s: Timings,
}

/// A loaded frame: its segmentation and, for a depth frame, its size.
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
                    let mk = crate::sensor::depth::Mask::read_png(m)?;
                    segment_masked(path, &c.frame, &c.intrinsics, &mk, m)?
                }
                None => segment_frame(path, &c.frame, &c.intrinsics)?,
            };
            seg.warnings.extend(c.notes);
            Ok(Loaded {
                seg,
                size: Some((c.frame.width, c.frame.height)),
            })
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
            let mut notes = Vec::new();
            scale_to_mm(path, &mut m, units, &mut notes)?;
            m.faces.clear();
            let mut seg = from_cloud(path, &m)?;
            // A depth camera's cloud: back on its pixel grid (given or recovered).
            let grid = match intrinsics {
                Some(k) => {
                    let c = crate::sensor::camera::Intrinsics::read(k)?;
                    c.validate(k)?;
                    Some((c, true))
                }
                None => grid_of_cloud(&seg.points).map(|k| (k, false)),
            };
            if let Some((k, stated)) = grid {
                seg = cloud_on_grid(path, seg, k, stated)?;
            }
            seg.warnings.extend(notes);
            Ok(Loaded { seg, size: None })
        }
        e => Err(Error::parse(
            path,
            0,
            format!("unknown input {e:?}: expected a 16-bit .png, .exr, or a segmented .ply/.obj point cloud"),
        )),
    }
}

/// Read the landmarks placed on a frame (none without a file) and check them against the
/// frame: names the model does not know are noted, and landmarks that do not lie on the
/// segmented person (median distance to its points over 150 mm) are an error: wrong units
/// or another frame's coordinates. Returns the landmarks and how many of them the model
/// knows (the fit's landmark pairs).
fn read_frame_landmarks(
    model: &SScape,
    path: Option<&Path>,
    seg: &Segmented,
    notes: &mut Vec<String>,
) -> Result<(Landmarks, usize)> {
    let Some(path) = path else {
        return Ok((Vec::new(), 0));
    };
    let lms = crate::sensor::lnd::read_landmarks(path)?;
    let unknown: Vec<&str> = lms
        .iter()
        .filter(|(n, _)| model.landmark(n).is_none())
        .map(|(n, _)| n.as_str())
        .collect();
    if !unknown.is_empty() {
        notes.push(format!(
            "{}: {} landmark(s) the model does not know, ignored: {}",
            path.display(),
            unknown.len(),
            unknown.join(", ")
        ));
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
    let index = crate::geometry::nearest::PointIndex::new(&seg.points)?;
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

/// `f`'s result and the seconds it took.
fn timed<T>(f: impl FnOnce() -> Result<T>) -> Result<(T, f64)> {
    let t = Instant::now();
    f().map(|x| (x, t.elapsed().as_secs_f64()))
}

/// The model and the two frames of `inp`, read (and the frames segmented) at the same time;
/// errors in that order, as when they were read one after the other. With the seconds the
/// model took, and the longer of the frames'.
fn load_inputs(inp: &Inputs) -> Result<(SScape, f64, Loaded, Loaded, f64)> {
    let load_frame = |path: &Path, mask: &Option<PathBuf>| {
        load(
            path,
            inp.intrinsics.as_deref(),
            inp.depth_scale,
            inp.units,
            mask.as_deref(),
        )
    };
    let (model, (front, back)) = rayon::join(
        || timed(|| crate::model::read_model(&inp.model)),
        || {
            rayon::join(
                || timed(|| load_frame(&inp.front, &inp.masks[0])),
                || timed(|| load_frame(&inp.back, &inp.masks[1])),
            )
        },
    );
    let (model, t_model) = model?;
    let (mut front, t_front) = front?;
    let (mut back, t_back) = back?;
    if let Some(up) = inp.up {
        front.seg.assume_up(&inp.front, up)?;
        back.seg.assume_up(&inp.back, up)?;
    }
    let t_load = t_front.max(t_back);
    Ok((model, t_model, front, back, t_load))
}

/// The protocol on frames on disk: load and segment both, fit, and write every output of
/// [`files`] into `inp.out`, all or nothing. Returns the report (its `warnings` include
/// what was noted about the inputs).
pub fn reconstruct(inp: &Inputs) -> Result<ReconstructReport> {
    // The output set is checked before the work and written all or nothing.
    let set = crate::io::output::OutputSet::begin(&inp.out)?;
    let dir = set.dir().to_path_buf();
    let (model, t_model, mut front, back, t_load) = load_inputs(inp)?;
    if let (Some(a), Some(b)) = (front.size, back.size) {
        if a != b {
            return Err(Error::invalid(format!(
                "front frame is {}x{} but back frame is {}x{}: both must come from one sensor",
                a.0, a.1, b.0, b.1
            )));
        }
    }
    let mut notes = Vec::new();
    let (lf, used_f) =
        read_frame_landmarks(&model, inp.landmarks[0].as_deref(), &front.seg, &mut notes)?;
    let (lb, used_b) =
        read_frame_landmarks(&model, inp.landmarks[1].as_deref(), &back.seg, &mut notes)?;
    let (body, t_fit) = timed(|| {
        reconstruct_body(
            &model,
            &front.seg,
            &back.seg,
            [&lf, &lb],
            &BodyOptions {
                components: inp.components,
                fit_components: inp.fit_components,
            },
        )
    })?;
    let r = &body.fit;
    write_mesh(
        &dir.join(files::FIT_FRONT),
        &model.mesh_from(&body.fit_front),
        "mm",
    )?;
    write_mesh(
        &dir.join(files::FIT_BACK),
        &model.mesh_from(&body.fit_back),
        "mm",
    )?;
    write_mesh(
        &dir.join(files::SHAPE),
        &model.mesh_from(&body.standard),
        "mm",
    )?;
    let params = Params {
        units: ParamsUnits::default(),
        model: Some(path_for_json(&inp.model)),
        components: body.components,
        fit_components: Some(body.fit_components),
        shape: r.joint.shape.clone(),
        scale: r.joint.scale,
        poses: PerFrame {
            front: r.joint.poses[0].clone(),
            back: r.joint.poses[1].clone(),
        },
        independent: PerFrame {
            front: r.front.clone(),
            back: r.back.clone(),
        },
        pose_layout: "rotation (axis-angle, about the root joint), translation, one angle per non-root joint in the model's joint order".into(),
    };
    write_json_atomic(&dir.join(files::PARAMS), &params)?;
    crate::measure::file::write_measurements(
        &dir.join(files::MEASUREMENTS),
        &body.measures,
        &body.ansur,
    )?;
    // The input notes (landmark names the model does not know) join the frames' warnings.
    front.seg.warnings.extend(notes);
    let report = ReconstructReport {
        body: body.report(&front.seg, &back.seg),
        front: path_for_json(&inp.front),
        back: path_for_json(&inp.back),
        masks: PerFrame {
            front: inp.masks[0].as_deref().map(path_for_json),
            back: inp.masks[1].as_deref().map(path_for_json),
        },
        model: path_for_json(&inp.model),
        landmarks_used: PerFrame {
            front: used_f,
            back: used_b,
        },
        timings_s: Timings {
            model_load: t_model,
            load_and_segment: t_load,
            fits: r
                .reports
                .iter()
                .map(|(n, rep)| (n.clone(), rep.seconds))
                .collect(),
            protocol_total: t_load + t_fit,
        },
    };
    write_json_atomic(&dir.join(files::REPORT), &report)?;
    set.commit()?;
    Ok(report)
}
