//! Bootstrapping (paper §3.3) as a library operation: passes of registration, review and
//! learning a new space.
//!
//! Each pass registers every scan of the manifest with the current model as S-SCAPE
//! initialisation (`DIR/pass-K/NAME/`, the batch machinery: parallel, resumable), scores each
//! registration (quality, per-region quality, landmark residual, matched fraction), decides
//! accept/reject (review decisions first, else the automatic thresholds), normalizes the
//! accepted registrations' posture (NH, with the current model) and learns the next model
//! from them (`DIR/pass-K/model.npz`).

use crate::error::{Error, Result};
use crate::geometry::{Mesh, Vec3};
use crate::io::atomic::write_json_atomic;
use crate::io::read_mesh;
use crate::io::units::Units;
use crate::model::{self, SScape};
use crate::ops::register::{item_options, read_scan, register_item, threads, RegistrationSummary};
use crate::progress::Progress;
use crate::register::batch::{self, read_manifest, Job, Outcome};
use crate::register::{quality, RegisterOptions, Template};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The files of a bootstrap directory.
pub mod files {
    /// Pass `k`'s directory (1-based): one registration directory per scan, `pass.json`,
    /// `model.npz`.
    pub fn pass_dir(k: usize) -> String {
        format!("pass-{k}")
    }
    /// A pass's report ([`super::PassReport`]).
    pub const PASS: &str = "pass.json";
    /// The model a pass learned.
    pub const MODEL: &str = "model.npz";
    /// The whole run's report ([`super::BootstrapReport`]).
    pub const REPORT: &str = "report.json";
    /// Review decisions ([`super::ReviewFile`]), written by `bodyfit view --review`.
    pub const REVIEW: &str = "review.json";
}

/// The options of [`bootstrap`].
#[derive(Clone, Debug)]
pub struct BootstrapInputs {
    /// Manifest of the scans (SCAN [LANDMARKS] [TRUTH] per line).
    pub manifest: PathBuf,
    /// The model initialising the first pass.
    pub init_model: PathBuf,
    pub passes: usize,
    /// Review decisions (`{"decisions": {"S01": "accept"|"reject"|"skip"}}`).
    pub review: Option<PathBuf>,
    /// Automatic acceptance: fraction of vertices below 10 mm at least this ...
    pub min_quality: f64,
    /// ... and mean landmark residual at most this (mm).
    pub max_landmark_mm: f64,
    pub options: RegisterOptions,
    pub units: Units,
    pub jobs: Option<usize>,
    pub out: PathBuf,
}

/// One scan of a pass: its scores and the decision. Read leniently (absent fields take
/// their defaults), so the viewer opens a pass written by other tools too.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct BootstrapItem {
    pub scan: String,
    /// "registered" or "failed".
    pub status: String,
    /// "accept" or "reject", and why ("review", "automatic", ...).
    pub decision: String,
    pub why: String,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub below_10mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub quality_mean_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub landmark_error_mm: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub matched_fraction: Option<f64>,
    /// Mean distance per region (body, head, hands, feet; uncounted vertices as 50 mm).
    #[serde(skip_serializing_if = "BTreeMap::is_empty", default)]
    pub region_mean_mm: BTreeMap<String, f64>,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub truth_mean_mm: Option<f64>,
    /// The quality curve: fraction below 0, 1, .., 50 mm.
    #[serde(skip_serializing_if = "Vec::is_empty", default)]
    pub curve: Vec<f64>,
}

/// One pass (`pass-K/pass.json`); read leniently, as [`BootstrapItem`].
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct PassReport {
    pub pass: usize,
    pub model_used: String,
    pub model_learned: Option<String>,
    pub scans: usize,
    pub accepted: usize,
    /// Shape components of the learned model (0: none learned).
    #[serde(default)]
    pub components_learned: usize,
    pub below_10mm_mean: Option<f64>,
    pub quality_mean_mm: Option<f64>,
    pub truth_mean_mm: Option<f64>,
    pub curve_mean: Vec<f64>,
    /// Mean of the curve over 10-30 mm.
    pub band_10_30_mean: Option<f64>,
    pub items: Vec<BootstrapItem>,
}

/// `report.json` of a bootstrap directory.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BootstrapReport {
    pub units: String,
    pub passes: Vec<PassReport>,
}

/// `review.json`: decisions by scan ("accept", "reject", "skip"), written by
/// `bodyfit view --review` (with the review's order and the scan on screen), read by
/// `bodyfit bootstrap --review`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ReviewFile {
    pub decisions: BTreeMap<String, Option<String>>,
    #[serde(default)]
    pub order: Vec<String>,
    #[serde(default)]
    pub current: Option<String>,
    #[serde(default)]
    pub note: String,
}

/// Read review decisions: `{"decisions": {"S01": "accept"|"reject"|"skip"}}` (or the inner
/// object alone); skipped and null entries are left to the thresholds.
pub fn read_decisions(p: &Path) -> Result<BTreeMap<String, String>> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum File {
        Wrapped {
            decisions: BTreeMap<String, Option<String>>,
        },
        Bare(BTreeMap<String, Option<String>>),
    }
    let b = crate::io::atomic::read_limited(p, 16 << 20)?;
    let file: File = serde_json::from_slice(&b).map_err(|e| {
        Error::parse(
            p,
            e.line(),
            format!(
                "expected {{\"decisions\": {{\"SCAN\": \"accept\"|\"reject\"|\"skip\"}}}}: {e}"
            ),
        )
    })?;
    let (File::Wrapped { decisions: obj } | File::Bare(obj)) = file;
    let mut m = BTreeMap::new();
    for (k, d) in obj {
        match d.as_deref() {
            Some(s @ ("accept" | "reject")) => {
                m.insert(k, s.to_string());
            }
            Some("skip") | None => {}
            Some(d) => {
                return Err(Error::parse(
                    p,
                    0,
                    format!("{k}: decision must be accept, reject or skip, got {d:?}"),
                ))
            }
        }
    }
    Ok(m)
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// Score one registered scan of a pass and decide on it; returns the item and, when
/// accepted, its registered mesh.
fn score_item(
    job: &Job,
    model: &SScape,
    decisions: &BTreeMap<String, String>,
    inp: &BootstrapInputs,
) -> Result<(BootstrapItem, Option<Vec<Vec3>>)> {
    let rep = RegistrationSummary::read(&job.out)?;
    let q10 = rep
        .quality
        .fraction_below_mm
        .get("10")
        .copied()
        .unwrap_or(0.0);
    let lm = rep.landmark_error_final_mm.unwrap_or(f64::INFINITY);
    let matched = rep
        .passes
        .last()
        .and_then(|p| p.matched_fraction)
        .unwrap_or(0.0);
    let reg = read_mesh(&job.out.join(crate::ops::register::files::REGISTERED))?;
    let s = read_scan(&job.scan, None, inp.units)?;
    let q = quality(
        &reg,
        &Mesh {
            positions: s.points,
            normals: Some(s.normals),
            faces: vec![],
            colors: None,
        },
    )?;
    let mut by_region = BTreeMap::new();
    for r in [
        crate::model::Region::Body,
        crate::model::Region::Head,
        crate::model::Region::Hands,
        crate::model::Region::Feet,
    ] {
        let d: Vec<f64> = q
            .per_vertex
            .iter()
            .zip(&model.regions)
            .filter(|(_, g)| **g == r)
            .map(|(d, _)| d.unwrap_or(50.0))
            .collect();
        by_region.insert(
            r.name().to_string(),
            d.iter().sum::<f64>() / d.len().max(1) as f64,
        );
    }
    let (decision, why) = match decisions.get(&job.name) {
        Some(d) => (d.clone(), "review".to_string()),
        None if q10 >= inp.min_quality && lm <= inp.max_landmark_mm => {
            ("accept".into(), "automatic".into())
        }
        None => (
            "reject".into(),
            format!(
                "automatic: {:.1}% < 10 mm (min {:.0}%), landmarks {lm:.1} mm (max {})",
                100.0 * q10,
                100.0 * inp.min_quality,
                inp.max_landmark_mm
            ),
        ),
    };
    let accepted = (decision == "accept").then(|| reg.positions.clone());
    let item = BootstrapItem {
        scan: job.name.clone(),
        status: "registered".into(),
        decision,
        why,
        below_10mm: Some(q10),
        quality_mean_mm: finite(rep.quality.mean_mm),
        landmark_error_mm: finite(lm),
        matched_fraction: Some(matched),
        region_mean_mm: by_region,
        truth_mean_mm: rep.truth_error.as_ref().map(|e| e.mean_mm),
        curve: rep.quality.curve.clone(),
    };
    Ok((item, accepted))
}

/// Learn the next model from the accepted registrations, posture-normalized (NH with
/// `model`).
fn learn_next(
    model: &SScape,
    accepted: &[Vec<Vec3>],
    components: usize,
    source: String,
) -> Result<SScape> {
    use crate::learn::normalize::{normalize_nh, NhOptions};
    use rayon::prelude::*;
    let normalized: Vec<Vec<Vec3>> = accepted
        .par_iter()
        .map(|m| {
            normalize_nh(
                model,
                m,
                &NhOptions {
                    components: components.max(1),
                    ..NhOptions::default()
                },
            )
            .map(|r| r.rest)
        })
        .collect::<Result<_>>()?;
    let info = crate::model::sscape::ModelInfo {
        source,
        licence: model.info.licence.clone(),
        notes: "posture-normalized (NH) registrations".into(),
    };
    crate::learn::learn(
        &normalized,
        &crate::learn::TemplateRig::from_model(model),
        50,
        info,
    )
}

/// The mean over `items` of their quality curves; empty when none has one.
fn mean_curve(items: &[BootstrapItem]) -> Vec<f64> {
    let curves: Vec<&Vec<f64>> = items
        .iter()
        .map(|r| &r.curve)
        .filter(|c| !c.is_empty())
        .collect();
    let len = curves.iter().map(|c| c.len()).min().unwrap_or(0);
    (0..len)
        .map(|k| curves.iter().map(|c| c[k]).sum::<f64>() / curves.len() as f64)
        .collect()
}

fn mean_of(v: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let v: Vec<f64> = v.flatten().collect();
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// One pass with `model_path`'s model into `out/pass-K`.
fn run_pass(
    pass: usize,
    model_path: &Path,
    decisions: &BTreeMap<String, String>,
    inp: &BootstrapInputs,
    progress: &dyn Progress,
) -> Result<PassReport> {
    let model = model::read_model(model_path)?;
    let t = Template::from_model(&model);
    let dir = inp.out.join(files::pass_dir(pass));
    let items = read_manifest(&inp.manifest, &dir)?;
    let opts = RegisterOptions {
        components: inp.options.components.min(model.n_components()),
        ..inp.options.clone()
    };
    let options = item_options(&t, inp.units, &opts);
    let outcomes = batch::run(&items, None, threads(inp.jobs), &options, progress, |job| {
        register_item(&t, job, inp.units, &opts)
    })?;
    // One bad scan is recorded and skipped; a pass where none registers is an error.
    if let Some((job, Outcome::Failed { error })) = outcomes.first().filter(|_| {
        outcomes
            .iter()
            .all(|(_, o)| matches!(o, Outcome::Failed { .. }))
    }) {
        return Err(Error::invalid(format!(
            "bootstrap pass {pass}: none of the {} scans of {} registered (first, {}: {error})",
            outcomes.len(),
            inp.manifest.display(),
            job.name
        )));
    }
    let mut rows = Vec::new();
    let mut accepted = Vec::new();
    for (job, oc) in &outcomes {
        if let Outcome::Failed { .. } = oc {
            rows.push(BootstrapItem {
                scan: job.name.clone(),
                status: "failed".into(),
                decision: "reject".into(),
                why: "registration failed".into(),
                below_10mm: None,
                quality_mean_mm: None,
                landmark_error_mm: None,
                matched_fraction: None,
                region_mean_mm: BTreeMap::new(),
                truth_mean_mm: None,
                curve: Vec::new(),
            });
            continue;
        }
        let (item, mesh) = score_item(job, &model, decisions, inp)?;
        rows.push(item);
        accepted.extend(mesh);
    }
    let next = dir.join(files::MODEL);
    let mut comps = 0;
    if accepted.len() >= 3 {
        let source = format!(
            "bodyfit bootstrap pass {pass}: {} accepted registrations of {}",
            accepted.len(),
            inp.manifest.display()
        );
        let m2 = learn_next(&model, &accepted, opts.components, source)?;
        comps = m2.n_components();
        model::write_model(&next, &m2)?;
    } else {
        progress.note(&format!(
            "pass {pass}: only {} accepted registrations (3 needed to learn); the model is kept",
            accepted.len()
        ));
    }
    let curve = mean_curve(&rows);
    let band = (curve.len() > 30).then(|| curve[10..=30].iter().sum::<f64>() / 21.0);
    let report = PassReport {
        pass,
        model_used: model_path.display().to_string(),
        model_learned: (comps > 0).then(|| next.display().to_string()),
        scans: rows.len(),
        accepted: rows.iter().filter(|r| r.decision == "accept").count(),
        components_learned: comps,
        below_10mm_mean: mean_of(rows.iter().map(|r| r.below_10mm)),
        quality_mean_mm: mean_of(rows.iter().map(|r| r.quality_mean_mm)),
        truth_mean_mm: mean_of(rows.iter().map(|r| r.truth_mean_mm)),
        curve_mean: curve,
        band_10_30_mean: band,
        items: rows,
    };
    write_json_atomic(&dir.join(files::PASS), &report)?;
    Ok(report)
}

/// Bootstrapping: `inp.passes` passes into `inp.out` (see the module doc); `on_pass` gets
/// each pass's report as it finishes. Writes `report.json` ([`BootstrapReport`]).
pub fn bootstrap(
    inp: &BootstrapInputs,
    progress: &dyn Progress,
    on_pass: &dyn Fn(&PassReport),
) -> Result<BootstrapReport> {
    let decisions = match &inp.review {
        Some(p) => read_decisions(p)?,
        None => BTreeMap::new(),
    };
    let mut model_path = inp.init_model.clone();
    let mut passes = Vec::new();
    for pass in 1..=inp.passes.max(1) {
        let report = run_pass(pass, &model_path, &decisions, inp, progress)?;
        if let Some(m) = &report.model_learned {
            model_path = PathBuf::from(m);
        }
        on_pass(&report);
        passes.push(report);
    }
    let report = BootstrapReport {
        units: "mm; fractions of template vertices".into(),
        passes,
    };
    write_json_atomic(&inp.out.join(files::REPORT), &report)?;
    Ok(report)
}
