//! Scan registration as library operations: `register` (one scan into a result
//! directory), `quality`, `register-batch` (a manifest, parallel and resumable).

use crate::error::{Error, Result};
use crate::fit::evaluate::{error_stats, vertex_errors, ErrorStats};
use crate::geometry::Mesh;
use crate::io::atomic::{write_bytes_atomic, write_json_atomic};
use crate::io::npy::{encode_npy, NpyArray};
use crate::io::units::{scale_to_mm, Units};
use crate::io::{read_mesh, write_mesh};
use crate::model::{self, SScape};
use crate::progress::Progress;
use crate::register::batch::{self, read_manifest, ItemResult, Job, Outcome, Shard};
use crate::register::{quality, register, Quality, RegisterOptions, Registration, Scan, Template};
use crate::sensor::lnd::read_landmarks_stating_units;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The files of a `register` result directory.
pub mod files {
    /// The registered template (template topology, scan frame, mm).
    pub const REGISTERED: &str = "registered.ply";
    /// The template after the alignment and the S-SCAPE initialisation (mm).
    pub const INITIAL: &str = "initial.ply";
    /// The per-vertex affines (N x 3 x 4, f8, `v = A [p; 1]`).
    pub const AFFINES: &str = "affines.npy";
    /// The report ([`crate::register::RegisterReport`] with the scan, units, the true
    /// correspondence error and the item options; read back as [`super::RegistrationSummary`]).
    pub const REPORT: &str = "report.json";
    /// A failed batch item's message.
    pub const ERROR: &str = "error.txt";
}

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
    let bytes = crate::io::atomic::read_limited(path, 16 << 20)?;
    crate::register::pipeline::parse_template_landmarks(path, &bytes, n_vertices)
}

/// Read a scan (mm after `units`) and its landmarks: a landmark file that states its units
/// is already in mm; one that does not (`.lnd`, JSON without `"units"`) is in the scan's
/// units and scaled with it. Points whose normals are not finite get normals from their
/// neighbours (see [`Scan::new`]); what was repaired or guessed is in the scan's warnings.
pub fn read_scan(path: &Path, landmarks: Option<&Path>, units: Units) -> Result<Scan> {
    let mut mesh = read_mesh(path)?;
    let mut notes = Vec::new();
    let factor = scale_to_mm(path, &mut mesh, units, &mut notes)?;
    let (mut lms, stated) = match landmarks {
        Some(p) => read_landmarks_stating_units(p)?,
        None => (Vec::new(), true),
    };
    if !stated {
        for p in lms.iter_mut().filter_map(|l| l.1.as_mut()) {
            *p *= factor;
        }
    }
    let mut scan = Scan::new(&path.display().to_string(), &mesh, lms)?;
    notes.append(&mut scan.warnings);
    scan.warnings = notes;
    Ok(scan)
}

/// The template a registration was made with, as its report records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TemplateId {
    pub vertices: usize,
    pub landmarks: usize,
    /// A checksum of its positions.
    pub checksum: String,
}

/// What a registration's result depends on besides its scan, as its report records it
/// (`options`): the options, the units, and the template. `register-batch` redoes items
/// recorded with others.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ItemOptions {
    pub register: RegisterOptions,
    pub units: String,
    pub template: TemplateId,
}

/// The [`ItemOptions`] of registering with `template`, `units` and `o`.
pub fn item_options(template: &Template, units: Units, o: &RegisterOptions) -> ItemOptions {
    let checksum: f64 = template
        .mesh
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| (i as f64 + 1.0) * (p.x + 2.0 * p.y + 3.0 * p.z))
        .sum();
    ItemOptions {
        register: o.clone(),
        units: format!("{units:?}"),
        template: TemplateId {
            vertices: template.mesh.len(),
            landmarks: template.landmarks.len(),
            checksum: format!("{checksum:.9e}"),
        },
    }
}

/// An NRD pass as a summary reads it.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PassSummary {
    pub matched_fraction: Option<f64>,
}

/// A registration's `report.json`, as much of it as summaries, bootstrapping and the viewer
/// read; read leniently (absent fields take their defaults: a report of another tool that
/// names only its `scan` still opens in the viewer).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct RegistrationSummary {
    /// The scan's path (absolute where it resolved).
    #[serde(default)]
    pub scan: Option<String>,
    pub quality: Quality,
    pub quality_init: Quality,
    #[serde(default)]
    pub truth_error: Option<ErrorStats>,
    #[serde(default)]
    pub truth_error_init: Option<ErrorStats>,
    /// The true correspondence error over the surface: each vertex weighted by its share
    /// of the true surface (mm), a figure that does not depend on where a template puts
    /// its vertices.
    #[serde(default)]
    pub truth_error_surface_mm: Option<f64>,
    /// The true correspondence error's mean per template region (mm).
    #[serde(default)]
    pub truth_error_regions: Vec<RegionError>,
    /// Mean landmark distance after NRD (mm; none without landmarks).
    pub landmark_error_final_mm: Option<f64>,
    #[serde(default)]
    pub passes: Vec<PassSummary>,
    pub seconds_align: Option<f64>,
    pub seconds_init: Option<f64>,
    pub seconds_setup: Option<f64>,
    pub seconds_nrd: Option<f64>,
    pub seconds_total: Option<f64>,
    #[serde(default)]
    pub warnings: Vec<String>,
}

impl RegistrationSummary {
    /// Read the `report.json` of a registration directory.
    pub fn read(dir: &Path) -> Result<RegistrationSummary> {
        crate::io::atomic::read_json(&dir.join(files::REPORT), 64 << 20)
    }

    /// The figures of a batch summary.
    pub fn item_result(&self) -> ItemResult {
        let q = |k: &str| {
            self.quality
                .fraction_below_mm
                .get(k)
                .copied()
                .unwrap_or(f64::NAN)
        };
        ItemResult {
            below_10mm: q("10"),
            below_20mm: q("20"),
            quality_mean_mm: self.quality.mean_mm,
            truth_mean_mm: self.truth_error.as_ref().map(|e| e.mean_mm),
            seconds: self.seconds_total.unwrap_or(f64::NAN),
        }
    }
}

/// Write the outputs of one registration (the [`files`]) into `out`, all or nothing; the
/// report records the scan, the true correspondence error (with `truth`, a mesh in template
/// topology) and `options`. Returns the report's summary, read off the report as written
/// (what [`RegistrationSummary::read`] gives later).
pub fn write_registration(
    out: &Path,
    template: &Template,
    reg: &Registration,
    scan: &Path,
    truth: Option<&Path>,
    options: &ItemOptions,
) -> Result<RegistrationSummary> {
    // All or nothing: a registration killed while writing leaves the earlier one.
    let set = crate::io::output::OutputSet::begin(out)?;
    let dir = set.dir().to_path_buf();
    let faces = template.mesh.faces.clone();
    write_mesh(
        &dir.join(files::REGISTERED),
        &Mesh::new(reg.positions.clone(), faces.clone()),
        "mm",
    )?;
    write_mesh(
        &dir.join(files::INITIAL),
        &Mesh::new(reg.initial.clone(), faces),
        "mm",
    )?;
    let flat: Vec<f64> = reg.affines.iter().flatten().flatten().copied().collect();
    write_bytes_atomic(
        &dir.join(files::AFFINES),
        &encode_npy(&NpyArray::f64(&[reg.affines.len(), 3, 4], flat)),
    )?;
    let (mut truth_error, mut truth_error_init) = (None, None);
    let (mut truth_error_surface_mm, mut truth_error_regions) = (None, Vec::new());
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
        let area = crate::geometry::mesh::vertex_areas(&tm.positions, &template.mesh.faces);
        truth_error_surface_mm = Some(
            e.iter().zip(&area).map(|(e, a)| e * a).sum::<f64>()
                / area.iter().sum::<f64>().max(f64::MIN_POSITIVE),
        );
        truth_error_regions = region_errors(&e, &template.regions);
        truth_error = Some(error_stats(&e));
        truth_error_init = Some(error_stats(&vertex_errors(&reg.initial, &tm.positions)));
    }
    // The registration's own report, with the item options in place of its options: one
    // untyped step, as the file's `options` is what a resumed batch compares.
    let mut report =
        serde_json::to_value(&reg.report).map_err(|e| Error::Invalid(e.to_string()))?;
    let extra = serde_json::to_value(RegistrationExtra {
        // The scan's path (absolute where it resolves), so a viewer can show the
        // registration over its scan.
        scan: std::fs::canonicalize(scan)
            .unwrap_or_else(|_| scan.to_path_buf())
            .display()
            .to_string(),
        units: "mm; affines.npy: N x 3 x 4, v = A [p; 1] with p the initial.ply vertex".into(),
        truth_error,
        truth_error_init,
        truth_error_surface_mm,
        truth_error_regions,
        options,
    })
    .map_err(|e| Error::Invalid(e.to_string()))?;
    if let (Some(r), serde_json::Value::Object(x)) = (report.as_object_mut(), extra) {
        r.extend(x);
    }
    write_json_atomic(&dir.join(files::REPORT), &report)?;
    set.commit()?;
    serde_json::from_value(report).map_err(|e| Error::Invalid(e.to_string()))
}

/// The fields a written registration report adds to [`crate::register::RegisterReport`].
#[derive(Serialize)]
struct RegistrationExtra<'a> {
    scan: String,
    units: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    truth_error: Option<ErrorStats>,
    #[serde(skip_serializing_if = "Option::is_none")]
    truth_error_init: Option<ErrorStats>,
    #[serde(skip_serializing_if = "Option::is_none")]
    truth_error_surface_mm: Option<f64>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    truth_error_regions: Vec<RegionError>,
    options: &'a ItemOptions,
}

/// One template region's mean error (mm) over its vertices.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RegionError {
    pub region: String,
    pub vertices: usize,
    pub mean_mm: f64,
}

/// Per-vertex errors' mean per region (body, head, hands, feet; regions with no vertex left
/// out).
fn region_errors(e: &[f64], regions: &[crate::model::Region]) -> Vec<RegionError> {
    if regions.len() != e.len() {
        return Vec::new();
    }
    crate::model::Region::group(regions, e)
        .into_iter()
        .map(|(r, v)| RegionError {
            region: r.name().to_string(),
            vertices: v.len(),
            mean_mm: v.iter().sum::<f64>() / v.len() as f64,
        })
        .collect()
}

/// Inputs of `register`.
#[derive(Clone, Debug)]
pub struct RegisterInputs {
    pub scan: PathBuf,
    pub scan_landmarks: Option<PathBuf>,
    pub template: PathBuf,
    pub template_landmarks: Option<PathBuf>,
    pub units: Units,
    pub truth: Option<PathBuf>,
    pub options: RegisterOptions,
    pub out: PathBuf,
}

/// Register one scan into `inp.out` ([`files`]).
pub fn register_scan(inp: &RegisterInputs) -> Result<RegistrationSummary> {
    crate::io::output::check(&inp.out)?;
    let lt = LoadedTemplate::read(&inp.template, inp.template_landmarks.as_deref())?;
    let t = lt.template();
    let s = read_scan(&inp.scan, inp.scan_landmarks.as_deref(), inp.units)?;
    let reg = register(&t, &s, &inp.options)?;
    write_registration(
        &inp.out,
        &t,
        &reg,
        &inp.scan,
        inp.truth.as_deref(),
        &item_options(&t, inp.units, &inp.options),
    )
}

/// `quality.json`: the paper's quality measure of a registration against its scan.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct QualityFile {
    #[serde(flatten)]
    pub quality: Quality,
    pub registered: String,
    pub scan: String,
    pub units: String,
}

/// The paper's measure of any registration (mesh, mm) against its scan; with `out`, writes
/// `quality.json` and `quality.csv` (per vertex) there. Returns the measure and what was
/// noted about the scan's units.
pub fn quality_of(
    registered: &Path,
    scan: &Path,
    units: Units,
    template: Option<&Path>,
    out: Option<&Path>,
) -> Result<(Quality, Vec<String>)> {
    let reg = read_mesh(registered)?;
    let mut s = read_mesh(scan)?;
    let mut notes = Vec::new();
    scale_to_mm(scan, &mut s, units, &mut notes)?;
    let mut q = quality(&reg, &s)?;
    if let Some(t) = template {
        let m = crate::model::read_model(t)?;
        if m.faces == reg.faces {
            q = q.with_regions(&m.regions);
        } else {
            notes.push(format!(
                "{} does not have the topology of {} ({} vertices): no per-region figures",
                registered.display(),
                t.display(),
                m.n_vertices()
            ));
        }
    }
    if let Some(dir) = out {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let file = QualityFile {
            quality: q.clone(),
            registered: registered.display().to_string(),
            scan: scan.display().to_string(),
            units: "mm; fractions of all registered vertices".into(),
        };
        write_json_atomic(&dir.join("quality.json"), &file)?;
        let mut csv = String::from("vertex,distance_mm,counted\n");
        for (i, d) in q.per_vertex.iter().enumerate() {
            match d {
                Some(d) => csv.push_str(&format!("{i},{d:.4},1\n")),
                None => csv.push_str(&format!("{i},,0\n")),
            }
        }
        write_bytes_atomic(&dir.join("quality.csv"), csv.as_bytes())?;
    }
    Ok((q, notes))
}

/// Register one batch item into its directory.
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
        &options,
    )?;
    Ok(rep.item_result())
}

/// The options of [`register_batch`].
#[derive(Clone, Debug)]
pub struct BatchInputs {
    pub manifest: PathBuf,
    pub template: PathBuf,
    pub template_landmarks: Option<PathBuf>,
    pub options: RegisterOptions,
    pub units: Units,
    /// Parallel registrations (None: all cores).
    pub jobs: Option<usize>,
    pub shard: Option<Shard>,
    pub out: PathBuf,
}

/// One item of `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct BatchRow {
    pub name: String,
    pub scan: String,
    pub outcome: Outcome,
}

/// `summary.json` of a batch.
#[derive(Clone, Debug, Serialize)]
pub struct BatchSummary {
    pub units: String,
    pub items: Vec<BatchRow>,
}

/// What a batch did: every item's outcome and the summary table (as `summary.txt`).
pub struct BatchResult {
    pub outcomes: Vec<(Job, Outcome)>,
    pub table: String,
    pub failed: usize,
}

/// The number of worker threads for `jobs` (None: all cores).
pub fn threads(jobs: Option<usize>) -> usize {
    jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// `register-batch`: every scan of a manifest, in parallel, resumable; a failed item is
/// recorded in its `error.txt` and the batch goes on. Writes `summary.json`/`summary.txt`
/// (`summary-K-of-N` for a shard).
pub fn register_batch(inp: &BatchInputs, progress: &dyn Progress) -> Result<BatchResult> {
    crate::io::output::check(&inp.out)?;
    let lt = LoadedTemplate::read(&inp.template, inp.template_landmarks.as_deref())?;
    let t = lt.template();
    t.validate(&inp.template.display().to_string())?;
    let items = read_manifest(&inp.manifest, &inp.out)?;
    let o = &inp.options;
    let options = item_options(&t, inp.units, o);
    // Each registration runs its own inner loops single-threaded: the batch's workers
    // share the cores.
    let outcomes = batch::run(
        &items,
        inp.shard,
        threads(inp.jobs),
        &options,
        progress,
        |job| register_item(&t, job, inp.units, o),
    )?;
    let table = batch::summary_table(&outcomes);
    std::fs::create_dir_all(&inp.out).map_err(|e| Error::io(&inp.out, e))?;
    let stem = match inp.shard {
        Some(s) => format!("summary-{}-of-{}", s.k, s.n),
        None => "summary".into(),
    };
    let summary = BatchSummary {
        units: "mm; fractions of registered vertices".into(),
        items: outcomes
            .iter()
            .map(|(j, o)| BatchRow {
                name: j.name.clone(),
                scan: j.scan.display().to_string(),
                outcome: o.clone(),
            })
            .collect(),
    };
    write_json_atomic(&inp.out.join(format!("{stem}.json")), &summary)?;
    write_bytes_atomic(&inp.out.join(format!("{stem}.txt")), table.as_bytes())?;
    let failed = outcomes
        .iter()
        .filter(|(_, o)| matches!(o, Outcome::Failed { .. }))
        .count();
    Ok(BatchResult {
        outcomes,
        table,
        failed,
    })
}
