//! `bodyfit validate`: the main job on generated subjects that nothing was tuned on, judged
//! against their true bodies.
//!
//! Subjects come from a population (held-out ANSUR people by default, or the broad generated
//! one) with a seed used nowhere else, optionally displaced off the MakeHuman span; each stands in one
//! of five postures (the A-pose and four others, in turn), 2.4-3.5 m from a Kinect v1 (v2
//! for every fourth subject, 2.0-3.5 m), the sensor aimed at the middle of the body, and every
//! sixth turns by 150-210 degrees instead of 180 between the frames. Each is recorded like a fixture, reconstructed, and compared with its true body
//! and with the trivial baseline (the mean body at the true stature).

use crate::error::{Error, Result};
use crate::fit::truth::{mean_abs_errors, mean_errors, TruthErrors};
use crate::ops::demo::{demo_subject, DemoRow};
use crate::population::capture::{record_subject, CaptureSettings};
use crate::population::dataset::Generator;
use crate::population::posture::{self, Posture};
use crate::population::sampler::{sample, Population};
use crate::rng::Rng;
use crate::sensor::kinect::KinectVersion;
use std::path::PathBuf;

/// The validation set's default seed: used by nothing else in the project.
pub const VALIDATION_SEED: u64 = 20_261_217;

/// Settings of a validation run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ValidateOptions {
    pub n: usize,
    pub seed: u64,
    pub model: PathBuf,
    /// Use the 14 landmarks recorded on each frame.
    pub landmarks: bool,
    /// Shape components the fits run with (`reconstruct --fit-components`; the result keeps
    /// them all). Absent in older reports: the default, 50.
    #[serde(default = "default_fit_components")]
    pub fit_components: usize,
    /// Every subject in this posture instead of the five in turn: the same people, sensors,
    /// distances and turns as the default mix, so that postures compare without comparing
    /// people. Absent in older reports: None.
    #[serde(default)]
    pub posture: Option<Posture>,
    /// Record with the sensor made exact ([`crate::sensor::kinect::KinectProfile::exact`]):
    /// the same subjects without the sensor's noise, the floor it leaves the fit. Absent in
    /// older reports: false.
    #[serde(default)]
    pub exact_sensor: bool,
    /// Where the subjects come from: real adults no space was learned from
    /// (`ansur-heldout`, the command line's default) or the broad generated population.
    /// Absent in older reports (made before 2026-12-22): broad.
    #[serde(default = "default_population")]
    pub population: Population,
    /// Each true body displaced along its normals by a smooth random field of this scale
    /// (mm; 0: none): bodies outside what any MakeHuman space spans
    /// ([`crate::population::capture::displace_smoothly`]). Absent in older reports: 0.
    #[serde(default)]
    pub displacement_mm: f64,
    /// Fit each subject's person points as segmented point clouds (PLY, camera frame, mm:
    /// Helten et al.'s format) instead of its frames: the same people and recordings.
    /// Absent in older reports: false.
    #[serde(default)]
    pub clouds: bool,
    /// Zero each frame outside its person mask before the fit (a frame with its background
    /// removed, no floor in view). Absent in older reports: false.
    #[serde(default)]
    pub background_removed: bool,
    pub out: PathBuf,
}

fn default_population() -> Population {
    Population::Broad
}

fn default_fit_components() -> usize {
    crate::fit::reconstruct::ReconstructOptions::default().fit_components
}

/// How one validation subject was recorded.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Recording {
    pub id: String,
    pub sex: String,
    pub posture: Posture,
    pub kinect: KinectVersion,
    pub distance_mm: f64,
    pub back_turn_deg: f64,
    pub stature_mm: f64,
}

/// One subject's result.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ValidationSubject {
    pub recording: Recording,
    /// The paper's measure (per vertex against the laser-scan fit at 20 components) and the
    /// truth metrics (see [`DemoRow`]).
    pub result: Option<DemoRow>,
    /// The floor: the true body projected onto the model's components (no pose, no data),
    /// against the truth (surface distances in the standard posture).
    pub oracle: Option<TruthErrors>,
    /// The floor with pose: the model fitted to the true posed bodies with known
    /// correspondences ([`crate::fit::truth::posed_oracle`], the fit's components), against
    /// the truth as the fit is (surface distances in the posed frames). Absent in older
    /// reports.
    #[serde(default)]
    pub posed_oracle: Option<TruthErrors>,
    /// Why the subject failed (no result).
    pub error: Option<String>,
    /// Why a floor could not be computed (the result stands).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floor_error: Option<String>,
}

/// Means over a group of subjects.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct GroupSummary {
    pub group: String,
    pub subjects: usize,
    /// Mean signed errors (bias) of the fit.
    pub fit_mean: TruthErrors,
    /// Mean absolute errors of the fit.
    pub fit_abs: TruthErrors,
    pub baseline_abs: TruthErrors,
    /// Mean absolute errors of the floor (see [`ValidationSubject::oracle`]).
    pub oracle_abs: Option<TruthErrors>,
    /// Mean absolute errors of the floor with pose (see [`ValidationSubject::posed_oracle`]).
    #[serde(default)]
    pub posed_oracle_abs: Option<TruthErrors>,
    /// Mean of the paper's measure (mm).
    pub paper_mean_mm: f64,
}

/// The validation report (`validation.json`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ValidationReport {
    pub options: ValidateOptions,
    pub subjects: Vec<ValidationSubject>,
    pub groups: Vec<GroupSummary>,
    pub overall: Option<GroupSummary>,
    pub units: String,
}

/// The recording plan of subject `k` (posture, sensor, distance, turn), drawn from `rng`:
/// the postures in turn, or `only` for every subject (the rest drawn alike either way).
fn plan(k: usize, only: Option<Posture>, rng: &mut Rng) -> (Posture, KinectVersion, f64, f64) {
    let posture = only.unwrap_or(Posture::ALL[k % Posture::ALL.len()]);
    let kinect = if k % 4 == 3 {
        KinectVersion::V2
    } else {
        KinectVersion::V1
    };
    // A Kinect v1 (43 degrees vertical field of view) sees a whole adult only from about
    // 2.4 m; a v2 (60 degrees) from 2 m.
    let distance = match kinect {
        KinectVersion::V1 => rng.range(2400.0, 3500.0),
        KinectVersion::V2 => rng.range(2000.0, 3500.0),
    };
    let turn = if k % 6 == 5 {
        let off = rng.range(15.0, 30.0);
        if rng.uniform() < 0.5 {
            180.0 - off
        } else {
            180.0 + off
        }
    } else {
        180.0
    };
    (posture, kinect, distance, turn)
}

fn summary(group: &str, rows: &[&ValidationSubject]) -> Option<GroupSummary> {
    let ok: Vec<&DemoRow> = rows.iter().filter_map(|r| r.result.as_ref()).collect();
    let fits: Vec<&TruthErrors> = ok
        .iter()
        .filter_map(|r| r.truth_metrics.as_ref().map(|t| &t.fit))
        .collect();
    let bases: Vec<&TruthErrors> = ok
        .iter()
        .filter_map(|r| r.truth_metrics.as_ref().map(|t| &t.baseline))
        .collect();
    if fits.is_empty() {
        return None;
    }
    let oracles: Vec<&TruthErrors> = rows.iter().filter_map(|r| r.oracle.as_ref()).collect();
    let posed: Vec<&TruthErrors> = rows
        .iter()
        .filter_map(|r| r.posed_oracle.as_ref())
        .collect();
    Some(GroupSummary {
        group: group.to_string(),
        subjects: fits.len(),
        fit_mean: mean_errors(&fits),
        fit_abs: mean_abs_errors(&fits),
        baseline_abs: mean_abs_errors(&bases),
        oracle_abs: (!oracles.is_empty()).then(|| mean_abs_errors(&oracles)),
        posed_oracle_abs: (!posed.is_empty()).then(|| mean_abs_errors(&posed)),
        paper_mean_mm: ok.iter().map(|r| r.mean_mm).sum::<f64>() / ok.len() as f64,
    })
}

/// The two floors of one subject whose recording is in `dir/data` and reconstruction in
/// `dir/fit`, each against its true bodies (read and measured once for both):
/// - the floor: the true body projected onto all the model's components, surface
///   distances in the standard posture (the truth's own frame: the projection has no pose
///   to get wrong);
/// - the posed floor ([`ValidationSubject::posed_oracle`]): pose and shape fitted to the
///   posed true bodies with `k` components, started from the reconstruction, surface
///   distances in the posed frames.
fn floors(
    m: &crate::model::SScape,
    top: &crate::measure::Topology,
    dir: &std::path::Path,
    k: usize,
) -> Result<(TruthErrors, TruthErrors)> {
    use crate::fit::truth::{compare, oracle_projection, posed_oracle, Body, Truth};
    let data = dir.join("data");
    let read = |name: &str| crate::io::read_mesh(&data.join(name)).map(|t| t.positions);
    let (rest, front, back) = (
        read("truth_rest.ply")?,
        read("truth_front.ply")?,
        read("truth_back.ply")?,
    );
    let posed_truth = Truth::new(
        top,
        Body {
            rest: &rest,
            posed: vec![front.as_slice(), back.as_slice()],
        },
    )?;
    let rest_truth = Truth {
        body: Body {
            rest: &rest,
            posed: vec![rest.as_slice()],
        },
        measures: posed_truth.measures.clone(),
        volume_l: posed_truth.volume_l,
    };
    let proj = oracle_projection(m, &rest, m.n_components())?;
    let floor = compare(
        top,
        &Body {
            rest: &proj,
            posed: vec![proj.as_slice()],
        },
        &rest_truth,
    )?;
    let init = crate::ops::reconstruct::Params::read(
        &dir.join(crate::ops::demo::files::FIT)
            .join(crate::ops::reconstruct::files::PARAMS),
    )?
    .joint();
    let (o_rest, o_posed) = posed_oracle(m, &[front.as_slice(), back.as_slice()], &init, k)?;
    let posed_floor = compare(
        top,
        &Body {
            rest: &o_rest,
            posed: o_posed.iter().map(|p| p.as_slice()).collect(),
        },
        &posed_truth,
    )?;
    Ok((floor, posed_floor))
}

/// Fit and judge the subject recorded in `dir/data` into `dir`: its frames as recorded,
/// with their background removed, or as clouds, as `opts` asks.
fn fit_recording(dir: &std::path::Path, opts: &ValidateOptions) -> Result<DemoRow> {
    let data = dir.join("data");
    if opts.background_removed {
        remove_background(&data)?;
    }
    if opts.clouds {
        write_person_clouds(&data)?;
    }
    demo_subject(
        &data,
        &opts.model,
        20,
        opts.landmarks,
        opts.fit_components,
        opts.clouds,
        dir,
    )
}

/// A recording's frames (`dir/front.png`, `dir/back.png`) zeroed outside their person
/// masks (`dir/front_mask.png`, `dir/back_mask.png`), in place: what pipelines that remove
/// the background ship.
pub fn remove_background(dir: &std::path::Path) -> Result<()> {
    for side in ["front", "back"] {
        let png = dir.join(format!("{side}.png"));
        let mut f = crate::sensor::depth::DepthFrame::read_png(&png, 1000.0)?;
        let m = crate::sensor::depth::Mask::read_png(&dir.join(format!("{side}_mask.png")))?;
        for (d, &person) in f.depth.iter_mut().zip(&m.person) {
            if !person {
                *d = 0.0;
            }
        }
        f.write_png(&png, 1000.0)?;
    }
    Ok(())
}

/// The person points of a recording's frames (`dir/front.png`, `dir/back.png`, segmented
/// as `reconstruct` does) written as point clouds `dir/front_cloud.ply` and
/// `dir/back_cloud.ply` (camera frame, mm), as a depth pipeline that ships clouds would.
pub fn write_person_clouds(dir: &std::path::Path) -> Result<()> {
    let k = crate::sensor::camera::Intrinsics::read(&dir.join("intrinsics.json"))?;
    for side in ["front", "back"] {
        let png = dir.join(format!("{side}.png"));
        let f = crate::sensor::depth::DepthFrame::read_png(&png, 1000.0)?;
        let seg = crate::fit::segment::segment_frame(&png, &f, &k)?;
        let cloud = crate::geometry::Mesh::new(seg.points, Vec::new());
        crate::io::write_mesh(&dir.join(format!("{side}_cloud.ply")), &cloud, "mm")?;
    }
    Ok(())
}

/// Generate, record, reconstruct and judge the validation subjects; writes
/// `OUT/validation.json` and each subject's recording and results under `OUT/<id>/`. A
/// subject that fails is reported and the run goes on.
pub fn run_validate(
    g: &Generator,
    opts: &ValidateOptions,
    progress: &dyn crate::progress::Progress,
) -> Result<ValidationReport> {
    if opts.n == 0 {
        return Err(Error::invalid("validate --n must be at least 1"));
    }
    if !(opts.displacement_mm.is_finite() && (0.0..=100.0).contains(&opts.displacement_mm)) {
        return Err(Error::invalid(format!(
            "validate --displace-mm {}: a displacement scale of 0-100 mm",
            opts.displacement_mm
        )));
    }
    let subjects = sample(opts.population, opts.n, opts.seed, &g.assets, &g.rig)?;
    // The model once, for every subject's floor (the reconstructions read it themselves).
    let model = crate::model::read_model(&opts.model)?;
    let top = crate::measure::Topology::of(&model);
    std::fs::create_dir_all(&opts.out).map_err(|e| Error::io(&opts.out, e))?;
    use rayon::prelude::*;
    progress.begin("validate", subjects.len());
    let results: Vec<ValidationSubject> = subjects
        .into_par_iter()
        .enumerate()
        .map(|(k, mut s)| {
            let mut rng = Rng::new(opts.seed ^ 0x5a11d ^ ((k as u64) << 8));
            let (posture, kinect, distance_mm, back_turn_deg) = plan(k, opts.posture, &mut rng);
            s.angles = posture::apply(posture, &s.angles, &mut rng);
            let id = format!("V{:02}", k + 1);
            let rec = Recording {
                id: id.clone(),
                sex: s.sex.clone(),
                posture,
                kinect,
                distance_mm,
                back_turn_deg,
                stature_mm: s.target_stature_mm,
            };
            let dir = opts.out.join(&id);
            // The sensor aimed at the middle of the body, as a user frames a person.
            let set = CaptureSettings {
                kinect,
                distance_mm,
                back_turn_deg,
                look_at_height_mm: 0.5 * s.target_stature_mm,
                exact_sensor: opts.exact_sensor,
                displacement_mm: opts.displacement_mm,
                ..Default::default()
            };
            let sensor_seed = rng.next_u64();
            let run = || -> Result<DemoRow> {
                record_subject(g, &s, &id, &set, &dir.join("data"), sensor_seed)?;
                let mut r = fit_recording(&dir, opts)?;
                r.id = id.clone();
                r.model = opts.model.display().to_string();
                Ok(r)
            };
            // The floors judge the model, not the fit: one that fails leaves the subject's
            // result standing and says why.
            let mut done = ValidationSubject {
                recording: rec,
                result: None,
                oracle: None,
                posed_oracle: None,
                error: None,
                floor_error: None,
            };
            match run() {
                Ok(r) => {
                    done.result = Some(r);
                    let k = crate::fit::engine::fit_space(20, opts.fit_components, &model);
                    match floors(&model, &top, &dir, k) {
                        Ok((o, po)) => (done.oracle, done.posed_oracle) = (Some(o), Some(po)),
                        Err(e) => done.floor_error = Some(e.to_string()),
                    }
                }
                Err(e) => done.error = Some(e.to_string()),
            }
            let outcome = match (&done.result, &done.error) {
                (Some(r), _) => format!(
                    "{} ok, {:.2} mm against the laser-scan fit",
                    done.recording.posture.name(),
                    r.mean_mm
                ),
                (None, e) => format!("FAILED: {}", e.as_deref().unwrap_or("")),
            };
            progress.item(&id, &outcome);
            done
        })
        .collect();
    progress.end();
    let groups = Posture::ALL
        .iter()
        .filter_map(|p| {
            let rows: Vec<&ValidationSubject> = results
                .iter()
                .filter(|r| r.recording.posture == *p)
                .collect();
            summary(p.name(), &rows)
        })
        .collect();
    let all: Vec<&ValidationSubject> = results.iter().collect();
    let overall = summary("all", &all);
    let report = ValidationReport {
        options: opts.clone(),
        subjects: results,
        groups,
        overall,
        units: "mm; volumes in litres, volume errors in percent; signed errors are the candidate minus the truth; fit_abs: mean absolute errors; the paper's measure at 20 components, the truth metrics of the body as reconstructed".into(),
    };
    crate::io::atomic::write_json_atomic(&opts.out.join("validation.json"), &report)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_posture_for_every_subject_keeps_the_rest_of_the_plan() {
        for k in 0..12 {
            let seed = 0x5a11d ^ ((k as u64) << 8);
            let mixed = plan(k, None, &mut Rng::new(seed));
            let one = plan(k, Some(Posture::HandsOnHips), &mut Rng::new(seed));
            assert_eq!(mixed.0, Posture::ALL[k % Posture::ALL.len()]);
            assert_eq!(one.0, Posture::HandsOnHips);
            assert_eq!((mixed.1, mixed.2, mixed.3), (one.1, one.2, one.3));
        }
        for p in Posture::ALL {
            assert_eq!(Posture::from_name(p.name()), Some(p));
        }
        assert_eq!(Posture::from_name("t-pose"), None);
    }
}
