//! The fit against the true body (which the generator knows exactly), beside a trivial
//! baseline: surface distance both ways in each frame's camera frame, enclosed volume,
//! stature, the torso's chest, waist and hip sections, and the body measurements.
//!
//! The trivial baseline is the model's mean body scaled to the true stature and placed with
//! the fit's poses: what a user gets who knows only the person's height. A fit that is not
//! clearly better than it has learned little from the depth frames.
//!
//! Every figure is mm except volumes (litres, and their error in percent).

use crate::error::{Error, Result};
use crate::geometry::nearest::{distances_to_surface, signed_distances_to_surface};
use crate::geometry::section::enclosed_volume;
use crate::geometry::Vec3;
use crate::measure::{measure, BodyMeasures, Measurements, Part, Topology};
use crate::model::Region;

/// Distances from one surface to another (mm): mean and 90th percentile.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SurfaceStats {
    pub mean_mm: f64,
    pub p90_mm: f64,
}

impl SurfaceStats {
    fn of(mut d: Vec<f64>) -> SurfaceStats {
        if d.is_empty() {
            return SurfaceStats {
                mean_mm: f64::NAN,
                p90_mm: f64::NAN,
            };
        }
        d.sort_by(f64::total_cmp);
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        SurfaceStats {
            mean_mm: mean,
            p90_mm: d[((d.len() - 1) as f64 * 0.9).round() as usize],
        }
    }
}

/// Signed errors (candidate minus truth, mm) of the torso sections.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SectionErrors {
    pub girth_mm: f64,
    pub width_mm: f64,
    pub depth_mm: f64,
}

/// The body regions of [`RegionOffset`], in the order [`TruthErrors::offsets`] lists them.
pub const OFFSET_REGIONS: [&str; 6] = ["head", "trunk", "arms", "hands", "legs", "feet"];

/// How a surface faces the camera of a frame, by the angle between its normal and the
/// direction to the camera: under 60 degrees, 60-90 (the sides, where the sensor's grazing
/// limit ends the data), beyond 90 (seen only, if at all, by the other frame).
pub const OFFSET_VIEWS: [&str; 3] = ["facing", "side", "away"];

/// Where the candidate's surface lies against the true one, in one body region seen one
/// way: its vertices' signed distances to the true surface (mm, positive outside the true
/// body), pooled over the posed frames. Thickness shows here: a body too thick by δ that
/// each frame's pose places on its visible side reads about 0 facing and +δ away.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RegionOffset {
    /// One of [`OFFSET_REGIONS`].
    pub region: String,
    /// One of [`OFFSET_VIEWS`].
    pub view: String,
    /// Candidate vertices counted (over the frames); 0: none, the offsets are 0.
    pub vertices: usize,
    /// Mean signed distance (mm, + outside).
    pub signed_mm: f64,
    /// Mean absolute distance (mm).
    pub abs_mm: f64,
}

/// The index into [`OFFSET_REGIONS`] of a vertex of `part` in `region`.
fn offset_region(part: Part, region: Region) -> usize {
    match (region, part) {
        (Region::Head, _) => 0,
        (Region::Hands, _) => 3,
        (Region::Feet, _) => 5,
        (_, Part::Trunk) => 1,
        (_, Part::LeftArm | Part::RightArm) => 2,
        _ => 4,
    }
}

/// The offsets of the candidate's posed meshes `cand` (camera frames, the camera at the
/// origin) from the true ones, by region and view (see [`RegionOffset`]); `signed`: per
/// frame, each candidate vertex's signed distance to the true surface.
fn region_offsets(top: &Topology, cand: &[&[Vec3]], signed: &[Vec<f64>]) -> Vec<RegionOffset> {
    let nv = OFFSET_VIEWS.len();
    let mut acc = vec![(0usize, 0.0, 0.0); OFFSET_REGIONS.len() * nv];
    for (c, d) in cand.iter().zip(signed) {
        let normals = crate::geometry::mesh::vertex_normals(c, top.faces);
        for (i, (p, n)) in c.iter().zip(&normals).enumerate() {
            let to_camera = -p.normalize();
            let cos = n.dot(&to_camera);
            let view = if cos >= 0.5 {
                0
            } else if cos >= 0.0 {
                1
            } else {
                2
            };
            let a = &mut acc[offset_region(top.parts[i], top.regions[i]) * nv + view];
            a.0 += 1;
            a.1 += d[i];
            a.2 += d[i].abs();
        }
    }
    acc.into_iter()
        .enumerate()
        .map(|(k, (n, sum, abs))| {
            let per = |x: f64| if n > 0 { x / n as f64 } else { 0.0 };
            RegionOffset {
                region: OFFSET_REGIONS[k / nv].into(),
                view: OFFSET_VIEWS[k % nv].into(),
                vertices: n,
                signed_mm: per(sum),
                abs_mm: per(abs),
            }
        })
        .collect()
}

/// One candidate body (the fit, or the baseline) against the truth.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TruthErrors {
    /// Candidate vertices to the true surface, pooled over the posed frames (None without
    /// posed truth meshes).
    pub fit_to_truth: Option<SurfaceStats>,
    /// True vertices to the candidate's surface, pooled over the posed frames.
    pub truth_to_fit: Option<SurfaceStats>,
    pub volume_l: f64,
    /// (candidate - truth) / truth, percent.
    pub volume_error_percent: f64,
    pub stature_error_mm: f64,
    pub chest: SectionErrors,
    pub waist: SectionErrors,
    pub hip: SectionErrors,
    /// Signed error of each measurement (candidate - truth, mm), by the names of
    /// [`Measurements`].
    pub measurements: Measurements,
    pub measurements_of_candidate: Measurements,
    /// Signed offsets from the true surface by body region and view, in the order of
    /// [`OFFSET_REGIONS`] x [`OFFSET_VIEWS`] (empty without posed truth meshes, or on a
    /// topology without regions; absent in older reports).
    #[serde(default)]
    pub offsets: Vec<RegionOffset>,
}

/// A body to compare: its standard-posture vertices and, optionally, its posed vertices in
/// each frame's camera frame (template topology, mm).
pub struct Body<'a> {
    pub rest: &'a [Vec3],
    pub posed: Vec<&'a [Vec3]>,
}

/// The truth, measured once: its measures, volume and posed meshes.
pub struct Truth<'a> {
    pub body: Body<'a>,
    pub measures: BodyMeasures,
    pub volume_l: f64,
}

impl<'a> Truth<'a> {
    /// Measure the true body (`top`: the template both share).
    pub fn new(top: &Topology, body: Body<'a>) -> Result<Truth<'a>> {
        let measures = measure(top, body.rest)?;
        let volume_l = enclosed_volume(body.rest, top.faces) * 1e-6;
        Ok(Truth {
            body,
            measures,
            volume_l,
        })
    }
}

fn section_errors(
    a: &crate::measure::TorsoSection,
    t: &crate::measure::TorsoSection,
) -> SectionErrors {
    SectionErrors {
        girth_mm: a.girth_mm - t.girth_mm,
        width_mm: a.width_mm - t.width_mm,
        depth_mm: a.depth_mm - t.depth_mm,
    }
}

/// Compare `cand` with `truth` (both in the template topology `top`). The posed
/// comparisons need as many posed meshes in the candidate as in the truth.
pub fn compare(top: &Topology, cand: &Body, truth: &Truth) -> Result<TruthErrors> {
    let n = top.parts.len();
    if cand.rest.len() != n || truth.body.rest.len() != n {
        return Err(Error::invalid(format!(
            "the true body has {} vertices, the fit {}, the template {n}: compare bodies in the template topology",
            truth.body.rest.len(),
            cand.rest.len()
        )));
    }
    let m = measure(top, cand.rest)?;
    let volume_l = enclosed_volume(cand.rest, top.faces) * 1e-6;
    let (mut ab, mut ba, mut signed) = (Vec::new(), Vec::new(), Vec::new());
    let posed = !truth.body.posed.is_empty() && truth.body.posed.len() == cand.posed.len();
    if posed {
        for (c, t) in cand.posed.iter().zip(&truth.body.posed) {
            let d = signed_distances_to_surface(c, t, top.faces, 16)?;
            ab.extend(d.iter().map(|x| x.abs()));
            signed.push(d);
            ba.extend(distances_to_surface(t, c, top.faces, 16)?);
        }
    }
    let offsets = if posed && top.regions.len() == n {
        region_offsets(top, &cand.posed, &signed)
    } else {
        Vec::new()
    };
    let tm = &truth.measures;
    let diff = |a: &Measurements, b: &Measurements| {
        let d: Vec<f64> = a
            .entries()
            .iter()
            .zip(&b.entries())
            .map(|(x, y)| x.1 - y.1)
            .collect();
        Measurements::from_values(&d)
    };
    Ok(TruthErrors {
        fit_to_truth: posed.then(|| SurfaceStats::of(ab)),
        truth_to_fit: posed.then(|| SurfaceStats::of(ba)),
        volume_l,
        volume_error_percent: 100.0 * (volume_l - truth.volume_l) / truth.volume_l,
        stature_error_mm: m.measurements.stature_mm - tm.measurements.stature_mm,
        chest: section_errors(&m.sections.chest, &tm.sections.chest),
        waist: section_errors(&m.sections.waist, &tm.sections.waist),
        hip: section_errors(&m.sections.hip, &tm.sections.hip),
        measurements: diff(&m.measurements, &tm.measurements),
        measurements_of_candidate: m.measurements,
        offsets,
    })
}

/// The fit and the trivial baseline against the truth.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TruthReport {
    pub fit: TruthErrors,
    pub baseline: TruthErrors,
    pub truth_measurements: Measurements,
    pub truth_volume_l: f64,
    pub units: String,
}

impl TruthReport {
    /// The report of `fit` and `baseline` against `truth`.
    pub fn new(top: &Topology, fit: &Body, baseline: &Body, truth: &Truth) -> Result<TruthReport> {
        Ok(TruthReport {
            fit: compare(top, fit, truth)?,
            baseline: compare(top, baseline, truth)?,
            truth_measurements: truth.measures.measurements.clone(),
            truth_volume_l: truth.volume_l,
            units: "mm; volumes in litres, volume errors in percent; signed errors are candidate minus truth; surface distances pooled over the posed frames (camera frames)".into(),
        })
    }
}

/// The trivial baseline's state: the model's mean shape, scaled so that its standard
/// posture has `true_stature_mm`, with the poses of `fit`.
pub fn baseline_state(
    model: &crate::model::SScape,
    fit: &super::engine::FitState,
    true_stature_mm: f64,
) -> super::engine::FitState {
    let mean = model.posed(&[], &model.zero_pose());
    let s = crate::model::SScape::stature(&mean);
    super::engine::FitState {
        shape: Vec::new(),
        scale: if s > 0.0 { true_stature_mm / s } else { 1.0 },
        poses: fit.poses.clone(),
    }
}

/// The mean over `errs` of `f` of each figure (`f` the identity: mean signed errors, bias;
/// `abs`: mean absolute errors). Surface statistics are averaged as they are (they are
/// distances); `volume_l` and the candidate's measurements are averaged as they are too.
pub fn mean_with(errs: &[&TruthErrors], f: fn(f64) -> f64) -> TruthErrors {
    let n = errs.len().max(1) as f64;
    let avg = |g: &dyn Fn(&TruthErrors) -> f64, apply: bool| {
        errs.iter()
            .map(|e| if apply { f(g(e)) } else { g(e) })
            .sum::<f64>()
            / n
    };
    let surf = |g: &dyn Fn(&TruthErrors) -> Option<SurfaceStats>| {
        let s: Vec<SurfaceStats> = errs.iter().filter_map(|e| g(e)).collect();
        (!s.is_empty()).then(|| SurfaceStats {
            mean_mm: s.iter().map(|x| x.mean_mm).sum::<f64>() / s.len() as f64,
            p90_mm: s.iter().map(|x| x.p90_mm).sum::<f64>() / s.len() as f64,
        })
    };
    let sec = |g: &dyn Fn(&TruthErrors) -> SectionErrors| SectionErrors {
        girth_mm: avg(&|e| g(e).girth_mm, true),
        width_mm: avg(&|e| g(e).width_mm, true),
        depth_mm: avg(&|e| g(e).depth_mm, true),
    };
    let meas = |g: &dyn Fn(&TruthErrors) -> &Measurements, apply: bool| {
        let v: Vec<f64> = (0..13)
            .map(|k| avg(&|e| g(e).entries()[k].1, apply))
            .collect();
        Measurements::from_values(&v)
    };
    TruthErrors {
        fit_to_truth: surf(&|e| e.fit_to_truth),
        truth_to_fit: surf(&|e| e.truth_to_fit),
        volume_l: avg(&|e| e.volume_l, false),
        volume_error_percent: avg(&|e| e.volume_error_percent, true),
        stature_error_mm: avg(&|e| e.stature_error_mm, true),
        chest: sec(&|e| e.chest),
        waist: sec(&|e| e.waist),
        hip: sec(&|e| e.hip),
        measurements: meas(&|e| &e.measurements, true),
        measurements_of_candidate: meas(&|e| &e.measurements_of_candidate, false),
        offsets: mean_offsets(errs, f),
    }
}

/// The mean over `errs` of `f` of each region's signed offset (over the subjects that have
/// vertices there), the mean absolute offset as it is, and the vertices summed; empty
/// unless every one lists the same offsets.
fn mean_offsets(errs: &[&TruthErrors], f: fn(f64) -> f64) -> Vec<RegionOffset> {
    let Some(first) = errs.first() else {
        return Vec::new();
    };
    if errs.iter().any(|e| e.offsets.len() != first.offsets.len()) {
        return Vec::new();
    }
    (0..first.offsets.len())
        .map(|k| {
            let seen: Vec<&RegionOffset> = errs
                .iter()
                .map(|e| &e.offsets[k])
                .filter(|o| o.vertices > 0)
                .collect();
            let mean = |g: &dyn Fn(&RegionOffset) -> f64| {
                if seen.is_empty() {
                    0.0
                } else {
                    seen.iter().map(|o| g(o)).sum::<f64>() / seen.len() as f64
                }
            };
            RegionOffset {
                region: first.offsets[k].region.clone(),
                view: first.offsets[k].view.clone(),
                vertices: seen.iter().map(|o| o.vertices).sum(),
                signed_mm: mean(&|o| f(o.signed_mm)),
                abs_mm: mean(&|o| o.abs_mm),
            }
        })
        .collect()
}

/// Mean signed errors over subjects (the bias).
pub fn mean_errors(errs: &[&TruthErrors]) -> TruthErrors {
    mean_with(errs, |x| x)
}

/// Mean absolute errors over subjects.
pub fn mean_abs_errors(errs: &[&TruthErrors]) -> TruthErrors {
    mean_with(errs, f64::abs)
}

/// The floor of what the model can express: the true standard-posture body `truth`
/// (template topology) rigidly aligned onto the model's mean and projected onto its first
/// `k` components (the orthogonal projection: known correspondences, no pose error), back in
/// the truth's frame. Its errors against the truth are what a perfect fit would still show.
pub fn oracle_projection(
    model: &crate::model::SScape,
    truth: &[Vec3],
    k: usize,
) -> Result<Vec<Vec3>> {
    let mean = model.posed(&[], &model.zero_pose());
    if truth.len() != mean.len() {
        return Err(Error::invalid(format!(
            "the true body has {} vertices, the model {}",
            truth.len(),
            mean.len()
        )));
    }
    let to_model = crate::geometry::align::absolute_orientation(truth, &mean, None, false)?;
    let aligned: Vec<Vec3> = truth.iter().map(|p| to_model.apply(p)).collect();
    let n3 = 3 * mean.len();
    let k = k.min(model.n_components());
    let phi: Vec<f64> = (0..k)
        .map(|d| {
            let row = &model.basis[d * n3..(d + 1) * n3];
            aligned
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    (0..3)
                        .map(|c| row[3 * i + c] as f64 * (p[c] - model.mean[3 * i + c]))
                        .sum::<f64>()
                })
                .sum()
        })
        .collect();
    let back = crate::geometry::align::absolute_orientation(&aligned, truth, None, false)?;
    Ok(model
        .posed(&phi, &model.zero_pose())
        .iter()
        .map(|p| back.apply(p))
        .collect())
}

/// The floor with pose: the model (its first `k` components, one shape, a pose per frame)
/// fitted to the true posed bodies `posed` (template topology, each frame's camera frame,
/// mm) with known correspondences: every second vertex pulled onto its own true position, weak
/// priors, starting from `init` (e.g. the reconstruction). What remains is what the model's
/// shape space and its skinning cannot express of the posed truth: the floor of the
/// surface distances a depth fit is judged by. Returns the standard-posture body and the
/// posed one of each frame.
pub fn posed_oracle(
    model: &crate::model::SScape,
    posed: &[&[Vec3]],
    init: &super::engine::FitState,
    k: usize,
) -> Result<(Vec<Vec3>, Vec<Vec<Vec3>>)> {
    use super::engine::{fit, FitOptions, FitState, FrameTarget, Free};
    if posed.len() != init.poses.len() {
        return Err(Error::invalid(
            "one starting pose per posed true body is needed",
        ));
    }
    let n = model.n_vertices();
    let mut frames = Vec::with_capacity(posed.len());
    for p in posed {
        if p.len() != n {
            return Err(Error::invalid(format!(
                "the posed true body has {} vertices, the model {n}",
                p.len()
            )));
        }
        let normals = crate::geometry::mesh::vertex_normals(p, &model.faces);
        let mut t = FrameTarget::new(p.to_vec(), normals, false)?;
        t.landmarks = p
            .iter()
            .enumerate()
            .step_by(2)
            .map(|(i, q)| (i as u32, *q))
            .collect();
        frames.push(t);
    }
    let k = k.min(model.n_components());
    let mut shape = init.shape.clone();
    shape.resize(k, 0.0);
    let mut st = FitState {
        shape,
        scale: init.scale,
        poses: init.poses.clone(),
    };
    // Known correspondences dominate (every second vertex, weight 1 per mm², against about a
    // thousand pair weights of the nearest-point term); the priors barely hold.
    let opts = FitOptions {
        iterations: 12,
        gate_start_mm: 100.0,
        gate_end_mm: 30.0,
        landmark_weight: 1.0,
        shape_sd_factor: 5.0,
        angle_sd: 3.0,
        hands: [true; 2],
        free_scale: true,
        scale_sd: 0.2,
        ..FitOptions::default()
    };
    fit(model, &frames, &mut st, &opts, Free::Pose)?;
    fit(model, &frames, &mut st, &opts, Free::All)?;
    let rest = super::reconstruct::standard_posture(model, &st);
    let posed = (0..st.poses.len())
        .map(|f| super::reconstruct::posed_frame(model, &st, f))
        .collect();
    Ok((rest, posed))
}
