//! `demo` as a library operation: reconstruct and evaluate every recorded subject of a
//! fixtures directory with each model and component count.

use crate::error::{Error, Result};
use crate::fit::reconstruct::ReconstructOptions;
use crate::fit::truth::TruthReport;
use crate::io::units::Units;
use crate::ops::evaluate::{evaluate, EvalInputs};
use crate::ops::reconstruct::{reconstruct, Inputs};
use crate::progress::Progress;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The files of a demo directory: `MODEL-K/ID/` per run, each with its reconstruction and
/// its evaluation, and the report.
pub mod files {
    /// A run's `reconstruct` result ([`crate::ops::reconstruct::files`]).
    pub const FIT: &str = "fit";
    /// A run's `evaluate` result ([`crate::ops::evaluate::files`]).
    pub const EVAL: &str = "eval";
    /// The demo's report ([`super::DemoReport`]).
    pub const REPORT: &str = "report.json";
}

/// One row of the demo table: a subject with one model and component count.
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct DemoRow {
    pub id: String,
    pub model: String,
    pub components: usize,
    /// The paper's measure: mean per-vertex error against the laser-scan fit (mm).
    pub mean_mm: f64,
    pub fraction_below_mm: BTreeMap<String, f64>,
    pub independent_front_mean_mm: f64,
    pub independent_back_mean_mm: f64,
    pub truth_mean_mm: Option<f64>,
    /// The whole protocol (s).
    pub seconds: f64,
    /// The reconstructed body (all the components the fit ran with) and the trivial
    /// baseline against the true body.
    pub truth_metrics: Option<TruthReport>,
}

/// `report.json` of the demo.
#[derive(Serialize, Deserialize, Clone, Debug)]
pub struct DemoReport {
    pub subjects: Vec<DemoRow>,
    pub units: String,
}

impl DemoReport {
    pub fn new(subjects: Vec<DemoRow>) -> DemoReport {
        DemoReport {
            subjects,
            units: "mm; fraction_below_mm: fraction of vertices below each threshold; seconds: whole protocol per subject".into(),
        }
    }
}

/// One subject of the demo: reconstruct from `dir`'s frames (`clouds`: its segmented
/// clouds `front_cloud.ply` and `back_cloud.ply`, their grid recovered from the points)
/// into `run/fit` (with `fit_components`, every one kept), evaluate at `k` components
/// against the laser-scan fit and against the truth into `run/eval`.
pub fn demo_subject(
    dir: &Path,
    model: &Path,
    k: usize,
    landmarks: bool,
    fit_components: usize,
    clouds: bool,
    run: &Path,
) -> Result<DemoRow> {
    let (front, back) = if clouds {
        ("front_cloud.ply", "back_cloud.ply")
    } else {
        ("front.png", "back.png")
    };
    let rep = reconstruct(&Inputs {
        front: dir.join(front),
        back: dir.join(back),
        intrinsics: (!clouds).then(|| dir.join("intrinsics.json")),
        depth_scale: None,
        units: Units::Auto,
        model: model.to_path_buf(),
        components: 0,
        fit_components,
        landmarks: if landmarks {
            [
                Some(dir.join("front_landmarks.json")),
                Some(dir.join("back_landmarks.json")),
            ]
        } else {
            [None, None]
        },
        masks: [None, None],
        up: None,
        out: run.join(files::FIT),
    })?;
    let ev = evaluate(&EvalInputs {
        fit: run.join(files::FIT),
        scan: dir.join("laser/scan.ply"),
        scan_landmarks: Some(dir.join("laser/scan.lnd")),
        truth: Some(dir.join("truth_rest.ply")),
        model: None,
        components: Some(k),
        out: run.join(files::EVAL),
    })?;
    Ok(DemoRow {
        id: String::new(),
        model: String::new(),
        components: k,
        mean_mm: ev.stats.mean_mm,
        fraction_below_mm: ev.stats.fraction_below_mm,
        independent_front_mean_mm: ev.independent_front.mean_mm,
        independent_back_mean_mm: ev.independent_back.mean_mm,
        truth_mean_mm: ev.truth.map(|t| t.mean_mm),
        seconds: rep.timings_s.protocol_total,
        truth_metrics: ev.truth_metrics,
    })
}

/// The subjects (directories with a `front.png`) under `fixtures/kinect`, sorted.
pub fn subjects(fixtures: &Path) -> Result<Vec<String>> {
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
    Ok(ids)
}

/// reconstruct + evaluate on every subject of `fixtures/kinect` with each of `models`
/// (name, path) and `components`, into `out/MODEL-K/ID/`; with `landmarks`, each frame's
/// `front_landmarks.json` / `back_landmarks.json` are used. `on_row` gets each finished
/// row and the seconds it took; what is skipped or fails goes to `progress` as a note.
pub fn run_demo(
    fixtures: &Path,
    models: &[(String, PathBuf)],
    components: &[usize],
    landmarks: bool,
    out: &Path,
    progress: &dyn Progress,
    on_row: &dyn Fn(&DemoRow, f64),
) -> Result<Vec<DemoRow>> {
    let ids = subjects(fixtures)?;
    let kinect = fixtures.join("kinect");
    let fit_k = ReconstructOptions::default().fit_components;
    let mut rows = Vec::new();
    for (mname, mpath) in models {
        let available = match crate::model::read_model(mpath) {
            Ok(m) => m.n_components(),
            Err(e) => {
                progress.note(&format!("{mname}: skipped: {e}"));
                continue;
            }
        };
        for &k in components {
            if k > available {
                // E.g. a space learned from 50 bodies has 49 components.
                progress.note(&format!(
                    "{mname} {k}: skipped, the space has {available} components"
                ));
                continue;
            }
            for id in &ids {
                let run = out.join(format!("{mname}-{k}")).join(id);
                let t = Instant::now();
                match demo_subject(&kinect.join(id), mpath, k, landmarks, fit_k, false, &run) {
                    Ok(mut r) => {
                        r.id = id.clone();
                        r.model = mname.clone();
                        on_row(&r, t.elapsed().as_secs_f64());
                        rows.push(r);
                    }
                    Err(e) => progress.note(&format!("{id} {mname} {k}: failed: {e}")),
                }
            }
        }
    }
    if rows.is_empty() {
        return Err(Error::invalid(format!(
            "demo: no subject of {} was reconstructed and evaluated (each failure is in the notes above)",
            fixtures.display()
        )));
    }
    Ok(rows)
}

/// One line of the demo's table for `r`, finished after `secs` seconds.
pub fn row_line(r: &DemoRow, secs: f64) -> String {
    format!(
        "{:<4} {:<7} {:>3}  mean {:>6.2} mm  <15mm {:>5.1}%  (front {:>6.2}, back {:>6.2})  truth {:>6.2} mm  {:>5.2} s  [{:.1} s total]",
        r.id,
        r.model,
        r.components,
        r.mean_mm,
        100.0 * r.fraction_below_mm.get("15").copied().unwrap_or(0.0),
        r.independent_front_mean_mm,
        r.independent_back_mean_mm,
        r.truth_mean_mm.unwrap_or(f64::NAN),
        r.seconds,
        secs
    )
}
