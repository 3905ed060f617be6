//! Commands of scan registration: register, quality, register-batch.

use crate::cmd_reconstruct::{scale_to_mm, Units};
use bodyfit::error::{Error, Result};
use bodyfit::fit::evaluate::{error_stats, vertex_errors};
use bodyfit::geometry::Mesh;
use bodyfit::io::atomic::{write_bytes_atomic, write_json_atomic};
use bodyfit::io::npy::{encode_npy, NpyArray};
use bodyfit::io::{read_mesh, write_mesh};
use bodyfit::model::{self, SScape};
use bodyfit::register::batch::{self, read_manifest, ItemResult, Job, Outcome, Shard};
use bodyfit::register::{quality, register, RegisterOptions, Registration, Scan, Template};
use bodyfit::sensor::lnd::read_landmarks_stating_units;
use std::path::Path;

/// A loaded template: a model or a plain mesh with its landmark table.
pub enum LoadedTemplate {
    Model(Box<SScape>),
    Mesh(Mesh, Vec<(String, u32)>),
}

impl LoadedTemplate {
    /// Read `path`: a model `.npz`, or a PLY/OBJ mesh (mm) with landmarks from
    /// `landmarks` (JSON `{"Sellion": 4121, ...}`, 0-based vertex indices). With a model,
    /// `landmarks` adds to its own table, replacing those of the same name.
    pub fn read(path: &Path, landmarks: Option<&Path>) -> Result<LoadedTemplate> {
        if model::file::is_model_path(path) {
            let mut m = model::read_model(path)?;
            if let Some(p) = landmarks {
                let extra = read_template_landmarks(p, m.n_vertices())?;
                merge_landmarks(&mut m.landmarks, extra);
            }
            return Ok(LoadedTemplate::Model(Box::new(m)));
        }
        let mesh = read_mesh(path)?;
        let lm = match landmarks {
            Some(p) => read_template_landmarks(p, mesh.len())?,
            None => {
                return Err(Error::Invalid(format!(
                    "{}: a plain mesh template needs --template-landmarks (JSON {{\"Sellion\": 4121, ...}})",
                    path.display()
                )))
            }
        };
        Ok(LoadedTemplate::Mesh(mesh, lm))
    }

    /// The template view for registration.
    pub fn template(&self) -> Template<'_> {
        match self {
            LoadedTemplate::Model(m) => Template::from_model(m),
            LoadedTemplate::Mesh(mesh, lm) => Template::from_mesh(mesh.clone(), lm.clone()),
        }
    }
}

/// Add `extra` to `table`: an entry of a name already there replaces it.
pub fn merge_landmarks(table: &mut Vec<(String, u32)>, extra: Vec<(String, u32)>) {
    for (name, v) in extra {
        match table.iter_mut().find(|l| l.0 == name) {
            Some(l) => l.1 = v,
            None => table.push((name, v)),
        }
    }
}

/// Read a template landmark table: JSON object of name -> 0-based vertex index.
pub fn read_template_landmarks(path: &Path, n_vertices: usize) -> Result<Vec<(String, u32)>> {
    let bytes = bodyfit::io::atomic::read_limited(path, 16 << 20)?;
    bodyfit::register::pipeline::parse_template_landmarks(path, &bytes, n_vertices)
}

/// Read a scan (mm after `units`) and its landmarks: a landmark file that states its units
/// is already in mm; one that does not (`.lnd`, JSON without `"units"`) is in the scan's
/// units and scaled with it. Points whose normals are not finite get normals from their
/// neighbours (see [`Scan::new`]); what was repaired is in the returned warnings.
pub fn read_scan(path: &Path, landmarks: Option<&Path>, units: Units) -> Result<Scan> {
    let mut mesh = read_mesh(path)?;
    let factor = scale_to_mm(path, &mut mesh, units)?;
    let (mut lms, stated) = match landmarks {
        Some(p) => read_landmarks_stating_units(p)?,
        None => (Vec::new(), true),
    };
    if !stated {
        for p in lms.iter_mut().filter_map(|l| l.1.as_mut()) {
            *p *= factor;
        }
    }
    Scan::new(&path.display().to_string(), &mesh, lms)
}

/// Write the outputs of one registration into `out` (atomic files); returns the report JSON.
pub fn write_registration(
    out: &Path,
    template: &Template,
    reg: &Registration,
    scan: &Path,
    truth: Option<&Path>,
    options: Option<&serde_json::Value>,
) -> Result<serde_json::Value> {
    // All or nothing: a registration killed while writing leaves the earlier one.
    let set = bodyfit::io::output::OutputSet::begin(out)?;
    let dir = set.dir().to_path_buf();
    let faces = template.mesh.faces.clone();
    write_mesh(
        &dir.join("registered.ply"),
        &Mesh::new(reg.positions.clone(), faces.clone()),
        "mm",
    )?;
    write_mesh(
        &dir.join("initial.ply"),
        &Mesh::new(reg.initial.clone(), faces),
        "mm",
    )?;
    let flat: Vec<f64> = reg.affines.iter().flatten().flatten().copied().collect();
    write_bytes_atomic(
        &dir.join("affines.npy"),
        &encode_npy(&NpyArray::f64(&[reg.affines.len(), 3, 4], flat)),
    )?;
    let mut report =
        serde_json::to_value(&reg.report).map_err(|e| Error::Invalid(e.to_string()))?;
    // The scan's path (absolute where it resolves), so a viewer can show the registration
    // over its scan.
    report["scan"] = std::fs::canonicalize(scan)
        .unwrap_or_else(|_| scan.to_path_buf())
        .display()
        .to_string()
        .into();
    report["units"] =
        "mm; affines.npy: N x 3 x 4, v = A [p; 1] with p the initial.ply vertex".into();
    if let Some(t) = truth {
        let tm = read_mesh(t)?;
        if tm.len() != reg.positions.len() {
            return Err(Error::Invalid(format!(
                "{}: {} vertices, the template has {}: the truth must be in template topology",
                t.display(),
                tm.len(),
                reg.positions.len()
            )));
        }
        let e = vertex_errors(&reg.positions, &tm.positions);
        let ei = vertex_errors(&reg.initial, &tm.positions);
        report["truth_error"] = serde_json::to_value(error_stats(&e)).unwrap_or_default();
        report["truth_error_init"] = serde_json::to_value(error_stats(&ei)).unwrap_or_default();
    }
    if let Some(o) = options {
        report["options"] = o.clone();
    }
    write_json_atomic(&dir.join("report.json"), &report)?;
    set.commit()?;
    Ok(report)
}

/// `bodyfit register`.
#[allow(clippy::too_many_arguments)]
pub fn run_register(
    scan: &Path,
    scan_landmarks: Option<&Path>,
    template: &Path,
    template_landmarks: Option<&Path>,
    units: Units,
    truth: Option<&Path>,
    o: &RegisterOptions,
    out: &Path,
) -> Result<()> {
    bodyfit::io::output::check(out)?;
    let lt = LoadedTemplate::read(template, template_landmarks)?;
    let t = lt.template();
    let s = read_scan(scan, scan_landmarks, units)?;
    let reg = register(&t, &s, o)?;
    for w in &reg.report.warnings {
        eprintln!("warning: {w}");
    }
    let rep = write_registration(
        out,
        &t,
        &reg,
        scan,
        truth,
        Some(&item_options(&t, units, o)),
    )?;
    print_summary(&rep);
    println!("wrote {}", out.display());
    Ok(())
}

fn print_summary(rep: &serde_json::Value) {
    let q = &rep["quality"];
    let qi = &rep["quality_init"];
    println!(
        "quality: {:.1}% of vertices < 10 mm, {:.1}% < 20 mm, mean {:.2} mm (initialisation: {:.1}% / {:.2} mm)",
        100.0 * q["fraction_below_mm"]["10"].as_f64().unwrap_or(0.0),
        100.0 * q["fraction_below_mm"]["20"].as_f64().unwrap_or(0.0),
        q["mean_mm"].as_f64().unwrap_or(0.0),
        100.0 * qi["fraction_below_mm"]["10"].as_f64().unwrap_or(0.0),
        qi["mean_mm"].as_f64().unwrap_or(0.0),
    );
    if let Some(m) = rep["truth_error"]["mean_mm"].as_f64() {
        println!(
            "true correspondence error: mean {m:.2} mm (initialisation {:.2} mm)",
            rep["truth_error_init"]["mean_mm"].as_f64().unwrap_or(0.0)
        );
    }
    println!(
        "time: {:.2} s (align {:.3}, init {:.2}, setup {:.2}, NRD {:.2})",
        rep["seconds_total"].as_f64().unwrap_or(0.0),
        rep["seconds_align"].as_f64().unwrap_or(0.0),
        rep["seconds_init"].as_f64().unwrap_or(0.0),
        rep["seconds_setup"].as_f64().unwrap_or(0.0),
        rep["seconds_nrd"].as_f64().unwrap_or(0.0),
    );
}

/// `bodyfit quality`: the paper's measure of any registration against its scan.
pub fn run_quality(registered: &Path, scan: &Path, units: Units, out: Option<&Path>) -> Result<()> {
    let reg = read_mesh(registered)?;
    let mut s = read_mesh(scan)?;
    scale_to_mm(scan, &mut s, units)?;
    let q = quality(&reg, &s)?;
    println!(
        "{}: {} vertices, {:.1}% counted; below 5/10/15/20/30/50 mm: {}; mean {:.2} mm",
        registered.display(),
        q.vertices,
        100.0 * q.counted_fraction,
        ["5", "10", "15", "20", "30", "50"]
            .iter()
            .map(|k| format!("{:.1}%", 100.0 * q.fraction_below_mm[*k]))
            .collect::<Vec<_>>()
            .join(" / "),
        q.mean_mm
    );
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let mut rep = serde_json::to_value(&q).map_err(|e| Error::Invalid(e.to_string()))?;
        rep["registered"] = registered.display().to_string().into();
        rep["scan"] = scan.display().to_string().into();
        rep["units"] = "mm; fractions of all registered vertices".into();
        write_json_atomic(&dir.join("quality.json"), &rep)?;
        let mut csv = String::from("vertex,distance_mm,counted\n");
        for (i, d) in q.per_vertex.iter().enumerate() {
            match d {
                Some(d) => csv.push_str(&format!("{i},{d:.4},1\n")),
                None => csv.push_str(&format!("{i},,0\n")),
            }
        }
        write_bytes_atomic(&dir.join("quality.csv"), csv.as_bytes())?;
        println!("wrote {}", dir.display());
    }
    Ok(())
}

/// What a registration's result depends on besides its scan, as its report records it
/// (`options`): the options, the units, and the template (vertex count, landmark count and
/// a checksum of its positions). `register-batch` redoes items recorded with others.
pub fn item_options(template: &Template, units: Units, o: &RegisterOptions) -> serde_json::Value {
    let checksum: f64 = template
        .mesh
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| (i as f64 + 1.0) * (p.x + 2.0 * p.y + 3.0 * p.z))
        .sum();
    serde_json::json!({
        "register": o,
        "units": format!("{units:?}"),
        "template": {
            "vertices": template.mesh.len(),
            "landmarks": template.landmarks.len(),
            "checksum": format!("{checksum:.9e}"),
        },
    })
}

/// Register one batch item (used by `register-batch`).
pub fn register_item(
    template: &Template,
    job: &Job,
    units: Units,
    o: &RegisterOptions,
) -> Result<ItemResult> {
    let s = read_scan(&job.scan, job.landmarks.as_deref(), units)?;
    let reg = register(template, &s, o)?;
    let options = item_options(template, units, o);
    let rep = write_registration(
        &job.out,
        template,
        &reg,
        &job.scan,
        job.truth.as_deref(),
        Some(&options),
    )?;
    Ok(ItemResult::from_report(&rep))
}

/// `bodyfit register-batch`.
#[allow(clippy::too_many_arguments)]
pub fn run_batch(
    manifest: &Path,
    template: &Path,
    template_landmarks: Option<&Path>,
    o: &RegisterOptions,
    units: Units,
    jobs: Option<usize>,
    shard: Option<Shard>,
    out: &Path,
) -> Result<()> {
    bodyfit::io::output::check(out)?;
    let lt = LoadedTemplate::read(template, template_landmarks)?;
    let t = lt.template();
    t.validate(&template.display().to_string())?;
    let items = read_manifest(manifest, out)?;
    let threads =
        jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    // Each registration runs its own inner loops single-threaded: the batch's workers
    // share the cores.
    let outcomes = batch::run(
        &items,
        shard,
        threads,
        &item_options(&t, units, o),
        &crate::progress_cli::CliProgress::new(),
        |job| register_item(&t, job, units, o),
    )?;
    let table = batch::summary_table(&outcomes);
    print!("{table}");
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let stem = match shard {
        Some(s) => format!("summary-{}-of-{}", s.k, s.n),
        None => "summary".into(),
    };
    let rows: Vec<serde_json::Value> = outcomes
        .iter()
        .map(|(j, o)| serde_json::json!({"name": j.name, "scan": j.scan.display().to_string(), "outcome": o}))
        .collect();
    write_json_atomic(
        &out.join(format!("{stem}.json")),
        &serde_json::json!({"units": "mm; fractions of registered vertices", "items": rows}),
    )?;
    write_bytes_atomic(&out.join(format!("{stem}.txt")), table.as_bytes())?;
    let failed = outcomes
        .iter()
        .filter(|(_, o)| matches!(o, Outcome::Failed { .. }))
        .count();
    if failed > 0 {
        eprintln!(
            "{failed} of {} item(s) failed (see their error.txt); a re-run retries them",
            outcomes.len()
        );
        return Err(Error::Invalid(format!("{failed} item(s) failed")));
    }
    Ok(())
}

/// `bodyfit bootstrap`: passes of registration, review, and learning (paper §3.3).
///
/// Each pass registers every scan of the manifest with the current model as S-SCAPE
/// initialisation (`DIR/pass-K/NAME/`, the batch machinery: parallel, resumable), scores each
/// registration (quality, per-region quality, landmark residual, matched fraction), decides
/// accept/reject (`review` decisions first, else the automatic thresholds), normalizes the
/// accepted registrations' posture (NH, with the current model) and learns the next model
/// from them (`DIR/pass-K/model.npz`).
#[allow(clippy::too_many_arguments)]
pub fn run_bootstrap(
    manifest: &Path,
    init_model: &Path,
    passes: usize,
    review: Option<&Path>,
    min_quality: f64,
    max_landmark_mm: f64,
    o: &RegisterOptions,
    units: Units,
    jobs: Option<usize>,
    out: &Path,
) -> Result<()> {
    use bodyfit::learn::normalize::{normalize_nh, NhOptions};
    let decisions: std::collections::BTreeMap<String, String> = match review {
        Some(p) => {
            let b = bodyfit::io::atomic::read_limited(p, 16 << 20)?;
            let v: serde_json::Value = serde_json::from_slice(&b)
                .map_err(|e| Error::parse(p, e.line(), format!("not JSON: {e}")))?;
            let obj = v["decisions"]
                .as_object()
                .or(v.as_object())
                .ok_or_else(|| {
                    Error::parse(
                        p,
                        0,
                        "expected {\"decisions\": {\"SCAN\": \"accept\"|\"reject\"}}",
                    )
                })?;
            let mut m = std::collections::BTreeMap::new();
            for (k, d) in obj {
                match d.as_str() {
                    Some(s @ ("accept" | "reject")) => {
                        m.insert(k.clone(), s.to_string());
                    }
                    Some("skip") => {}
                    _ if d.is_null() => {}
                    _ => {
                        return Err(Error::parse(
                            p,
                            0,
                            format!("{k}: decision must be accept, reject or skip, got {d}"),
                        ))
                    }
                }
            }
            m
        }
        None => Default::default(),
    };
    let threads =
        jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let mut model_path = init_model.to_path_buf();
    let mut pass_reports = Vec::new();
    println!(
        "{:>4} {:>9} {:>9} {:>9} {:>11} {:>11} {:>14}",
        "pass", "scans", "accepted", "<10mm %", "quality mm", "truth mm", "model comps"
    );
    for pass in 1..=passes.max(1) {
        let model = model::read_model(&model_path)?;
        let used = model_path.display().to_string();
        let t = Template::from_model(&model);
        let dir = out.join(format!("pass-{pass}"));
        let items = read_manifest(manifest, &dir)?;
        let opts = RegisterOptions {
            components: o.components.min(model.n_components()),
            ..o.clone()
        };
        let outcomes = batch::run(
            &items,
            None,
            threads,
            &item_options(&t, units, &opts),
            &crate::progress_cli::CliProgress::new(),
            |job| register_item(&t, job, units, &opts),
        )?;
        // One bad scan is recorded and skipped; a pass where none registers is an error.
        if let Some((job, Outcome::Failed { error })) = outcomes.first().filter(|_| {
            outcomes
                .iter()
                .all(|(_, o)| matches!(o, Outcome::Failed { .. }))
        }) {
            return Err(Error::invalid(format!(
                "bootstrap pass {pass}: none of the {} scans of {} registered (first, {}: {error})",
                outcomes.len(),
                manifest.display(),
                job.name
            )));
        }
        let mut rows = Vec::new();
        let mut accepted_meshes = Vec::new();
        for (job, oc) in &outcomes {
            let (status, rep) = match oc {
                Outcome::Done(_) | Outcome::Skipped(_) => ("registered", Some(report(&job.out)?)),
                Outcome::Failed { .. } => ("failed", None),
            };
            let Some(rep) = rep else {
                rows.push(serde_json::json!({"scan": job.name, "status": status, "decision": "reject", "why": "registration failed"}));
                continue;
            };
            let q10 = rep["quality"]["fraction_below_mm"]["10"]
                .as_f64()
                .unwrap_or(0.0);
            let lm = rep["landmark_error_final_mm"]
                .as_f64()
                .unwrap_or(f64::INFINITY);
            let matched = rep["passes"]
                .as_array()
                .and_then(|p| p.last())
                .and_then(|p| p["matched_fraction"].as_f64())
                .unwrap_or(0.0);
            let reg = read_mesh(&job.out.join("registered.ply"))?;
            let q = quality(
                &reg,
                &read_scan(&job.scan, None, units).map(|s| Mesh {
                    positions: s.points,
                    normals: Some(s.normals),
                    faces: vec![],
                    colors: None,
                })?,
            )?;
            let mut by_region = serde_json::Map::new();
            for r in [
                bodyfit::model::Region::Body,
                bodyfit::model::Region::Head,
                bodyfit::model::Region::Hands,
                bodyfit::model::Region::Feet,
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
                    (d.iter().sum::<f64>() / d.len().max(1) as f64).into(),
                );
            }
            let (decision, why) = match decisions.get(&job.name) {
                Some(d) => (d.clone(), "review".to_string()),
                None if q10 >= min_quality && lm <= max_landmark_mm => ("accept".into(), "automatic".into()),
                None => ("reject".into(), format!("automatic: {:.1}% < 10 mm (min {:.0}%), landmarks {lm:.1} mm (max {max_landmark_mm})", 100.0 * q10, 100.0 * min_quality)),
            };
            if decision == "accept" {
                accepted_meshes.push(reg.positions.clone());
            }
            rows.push(serde_json::json!({
                "scan": job.name, "status": status, "decision": decision, "why": why,
                "below_10mm": q10, "quality_mean_mm": rep["quality"]["mean_mm"], "landmark_error_mm": lm,
                "matched_fraction": matched, "region_mean_mm": by_region,
                "truth_mean_mm": rep["truth_error"]["mean_mm"], "curve": rep["quality"]["curve"],
            }));
        }
        let acc: Vec<&serde_json::Value> =
            rows.iter().filter(|r| r["decision"] == "accept").collect();
        let mean = |k: &str| {
            let v: Vec<f64> = rows.iter().filter_map(|r| r[k].as_f64()).collect();
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        // Learn the next model from the accepted registrations, posture-normalized.
        let next = dir.join("model.npz");
        let mut comps = 0;
        if accepted_meshes.len() >= 3 {
            let normalized: Vec<Vec<bodyfit::geometry::Vec3>> = {
                use rayon::prelude::*;
                accepted_meshes
                    .par_iter()
                    .map(|m| {
                        normalize_nh(
                            &model,
                            m,
                            &NhOptions {
                                components: opts.components.max(1),
                                ..NhOptions::default()
                            },
                        )
                        .map(|r| r.rest)
                    })
                    .collect::<Result<_>>()?
            };
            let info = bodyfit::model::sscape::ModelInfo {
                source: format!(
                    "bodyfit bootstrap pass {pass}: {} accepted registrations of {}",
                    normalized.len(),
                    manifest.display()
                ),
                licence: model.info.licence.clone(),
                notes: "posture-normalized (NH) registrations".into(),
            };
            let m2 = bodyfit::learn::learn(
                &normalized,
                &bodyfit::learn::TemplateRig::from_model(&model),
                50,
                info,
            )?;
            comps = m2.n_components();
            model::write_model(&next, &m2)?;
            model_path = next.clone();
        } else {
            eprintln!("pass {pass}: only {} accepted registrations (3 needed to learn); the model is kept", accepted_meshes.len());
        }
        println!(
            "{pass:>4} {:>9} {:>9} {:>9.1} {:>11.2} {:>11.2} {:>14}",
            rows.len(),
            acc.len(),
            100.0 * mean("below_10mm"),
            mean("quality_mean_mm"),
            mean("truth_mean_mm"),
            comps
        );
        let curve = mean_curve(&rows);
        let band = if curve.len() > 30 {
            curve[10..=30].iter().sum::<f64>() / 21.0
        } else {
            f64::NAN
        };
        pass_reports.push(serde_json::json!({
            "pass": pass, "model_used": used, "model_learned": (comps > 0).then(|| next.display().to_string()), "scans": rows.len(), "accepted": acc.len(),
            "below_10mm_mean": mean("below_10mm"), "quality_mean_mm": mean("quality_mean_mm"),
            "truth_mean_mm": mean("truth_mean_mm"), "curve_mean": curve, "band_10_30_mean": band, "items": rows,
        }));
        write_json_atomic(
            &dir.join("pass.json"),
            pass_reports.last().expect("just pushed"),
        )?;
    }
    write_json_atomic(
        &out.join("report.json"),
        &serde_json::json!({"units": "mm; fractions of template vertices", "passes": pass_reports}),
    )?;
    println!("wrote {}", out.display());
    Ok(())
}

/// The mean over `rows` (bootstrap items with a `"curve"`: the quality measure's cumulative
/// fraction below 0, 1, .., 50 mm) of their curves; empty when no row has one.
fn mean_curve(rows: &[serde_json::Value]) -> Vec<f64> {
    let curves: Vec<Vec<f64>> = rows
        .iter()
        .filter_map(|r| r["curve"].as_array())
        .map(|c| c.iter().filter_map(|x| x.as_f64()).collect::<Vec<f64>>())
        .filter(|c| !c.is_empty())
        .collect();
    let len = curves.iter().map(Vec::len).min().unwrap_or(0);
    (0..len)
        .map(|k| curves.iter().map(|c| c[k]).sum::<f64>() / curves.len() as f64)
        .collect()
}

/// The `report.json` of a registration directory.
pub fn report(dir: &Path) -> Result<serde_json::Value> {
    let p = dir.join("report.json");
    let b = bodyfit::io::atomic::read_limited(&p, 64 << 20)?;
    serde_json::from_slice(&b).map_err(|e| Error::parse(&p, e.line(), format!("{e}")))
}
