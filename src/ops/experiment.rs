//! `bodyfit experiment paper`: the paper's experiments on the open population, with a
//! `REPORT.md` that says for each of the paper's five findings whether it is reproduced.

use crate::error::{Error, Result};
use crate::geometry::Vec3;
use crate::io::atomic::{write_bytes_atomic, write_json_atomic};
use crate::io::units::Units;
use crate::learn::normalize::{normalize_nh, NhOptions};
use crate::learn::procrustes::generalized_procrustes;
use crate::learn::statistics::{generalization, specificity};
use crate::learn::{learn, learn_with_joints};
use crate::model::{self, sscape::ModelInfo};
use crate::ops::bootstrap::{bootstrap, BootstrapInputs, PassReport};
use crate::ops::demo::run_demo;
use crate::ops::register::{item_options, register_item, RegistrationSummary};
use crate::population::capture::record_scan;
use crate::population::dataset::Generator;
use crate::population::sampler::{sample, Population};
use crate::progress::Progress;
use crate::register::batch::{self, read_manifest, Outcome};
use crate::register::{Init, RegisterOptions, Schedule, Template};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Generated scans of the full scale's bootstrapping database.
const BOOTSTRAP_SCANS: usize = 1000;

/// The name of the broad space learned from `n` bodies when `largest` is the biggest set:
/// "broad-n", or "broad-all (n)" for the biggest when it exceeds 1000.
pub fn size_model_name(n: usize, largest: usize) -> String {
    if n > 1000 && n == largest {
        format!("broad-all ({n})")
    } else {
        format!("broad-{n}")
    }
}

/// Broad spaces learned from the first n bodies of the generated broad population (seed 1:
/// the sampler is prefix-stable, so each smaller set is a subset of the larger), each with
/// min(50, n - 1) components, written to `out/broad{n}.npz`. (Until 2026-12-22 the 1000-body
/// set was `fixtures/models/broad.npz`, which is now learned from the ANSUR population.)
/// Returns (name, path) per size of `sizes` (ascending), named by [`size_model_name`].
pub fn training_size_models(
    g: &Generator,
    out: &Path,
    sizes: &[usize],
) -> Result<Vec<(String, PathBuf)>> {
    let largest = sizes.iter().copied().max().unwrap_or(0);
    let generated = largest;
    let population = sample(Population::Broad, generated, 1, &g.assets, &g.rig)?;
    let bodies = g.template_bodies(&population, false)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut models = Vec::new();
    for &n in sizes {
        let name = size_model_name(n, largest);
        if n < 2 {
            return Err(Error::invalid(format!(
                "a space needs 2 training bodies at least, not {n}"
            )));
        }
        let path = out.join(format!("broad{n}.npz"));
        let space = learn(
            &bodies[..n],
            &g.template_rig(),
            50.min(n - 1),
            ModelInfo::default(),
        )?;
        model::write_model(&path, &space)?;
        models.push((name, path));
    }
    Ok(models)
}

/// Sizes of the two scales.
struct Scale {
    scans: usize,
    bodies: usize,
    passes: usize,
    samples: usize,
    demo_components: Vec<usize>,
    /// Scans of the bootstrapping database: the first `scans` fixture scans when None,
    /// else this many generated broad-population laser scans (with truth).
    bootstrap_scans: Option<usize>,
    /// Also bootstrap from the narrow fixture space (the control start).
    bootstrap_control: bool,
    /// Training-set sizes of the broad spaces learned here (1000 is always among them);
    /// the largest is "all" when it exceeds 1000.
    sizes: Vec<usize>,
}

/// Generate `n` broad-population laser scans (seed 9090, as `bodyfit record`: points and
/// normals, landmarks, truth) under `dir` and return their manifest; scans already there
/// (a previous run's `scan.ply` and `truth.ply`) are kept.
fn generated_scans(g: &Generator, n: usize, dir: &Path) -> Result<PathBuf> {
    use rayon::prelude::*;
    let subjects = sample(Population::Broad, n, 9090, &g.assets, &g.rig)?;
    subjects
        .par_iter()
        .enumerate()
        .map(|(k, s)| {
            let d = dir.join(format!("G{:04}", k + 1));
            if d.join("truth.ply").exists() && d.join("scan.ply").exists() {
                return Ok(());
            }
            record_scan(
                g,
                s,
                &d,
                9090 + k as u64,
                crate::population::capture::RAW_SCAN_POINTS_PER_VERTEX * g.template.len(),
            )
        })
        .collect::<Result<Vec<()>>>()?;
    // Manifest paths are relative to the manifest's folder.
    let mut text = String::new();
    for k in 0..n {
        let id = format!("G{:04}", k + 1);
        let _ = writeln!(text, "{id}/scan.ply {id}/scan.lnd {id}/truth.ply");
    }
    let manifest = dir.join("manifest.txt");
    write_bytes_atomic(&manifest, text.as_bytes())?;
    Ok(manifest)
}

/// One space's curves in `posture_curves.json` (mm).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpaceCurves {
    pub space: String,
    pub generalization_mm: Vec<f64>,
    pub specificity_mm: Vec<f64>,
}

/// `posture_curves.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PostureCurves {
    pub units: String,
    pub generalization_index: String,
    pub specificity_index: String,
    pub spaces: Vec<SpaceCurves>,
}

/// Write the posture section's curves: `posture_curves.json` (mm; generalization entry k =
/// k components, 0 = the mean; specificity entry k-1 = k components) and two PNG plots of
/// the same values in mm.
fn write_posture_curves(curves: &[(&str, Vec<f64>, Vec<f64>)], out: &Path) -> Result<()> {
    use crate::render::plot::{plot, y_range_from_zero, Axes, Series, YFormat};
    write_json_atomic(
        &out.join("posture_curves.json"),
        &PostureCurves {
            units: "mm, mean per-vertex distance".into(),
            generalization_index: "entry k = k components (0 = the mean)".into(),
            specificity_index: "entry k-1 = k components".into(),
            spaces: curves
                .iter()
                .map(|(n, g, sp)| SpaceCurves {
                    space: n.to_string(),
                    generalization_mm: g.clone(),
                    specificity_mm: sp.clone(),
                })
                .collect(),
        },
    )?;
    let colors = [[200, 40, 40], [40, 90, 200], [40, 150, 60]];
    for (file, title, y_label, first) in [
        (
            "posture_generalization.png",
            "Generalization after posture normalization",
            "mean vertex error, held-out bodies (mm)",
            0usize,
        ),
        (
            "posture_specificity.png",
            "Specificity after posture normalization",
            "mean vertex distance, sampled bodies (mm)",
            1,
        ),
    ] {
        fn curve<'a>(c: &'a (&str, Vec<f64>, Vec<f64>), specificity: bool) -> &'a [f64] {
            if specificity {
                &c.2
            } else {
                &c.1
            }
        }
        let pick = |c| curve(c, first == 1);
        let kmax = curves.iter().map(|c| pick(c).len()).max().unwrap_or(1) + first - 1;
        let series: Vec<Series> = curves
            .iter()
            .zip(colors)
            .map(|(c, color)| Series {
                label: c.0.to_string(),
                color,
                points: pick(c)
                    .iter()
                    .enumerate()
                    .map(|(k, y)| ((k + first) as f64, *y))
                    .collect(),
            })
            .collect();
        plot(
            &series,
            &Axes {
                title,
                x_label: "shape components",
                y_label,
                x_range: (0.0, kmax.max(1) as f64),
                y_range: y_range_from_zero(&series),
                y_format: YFormat::Number(1),
            },
            820,
            460,
        )?
        .write_png(&out.join(file))?;
    }
    Ok(())
}

fn finding(finding: String, reproduced: bool, numbers: String) -> Finding {
    Finding {
        finding,
        reproduced,
        numbers,
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The registration section: its part of REPORT.md into `md`, its findings into `findings`.
fn registration_section(c: &Ctx, md: &mut String, findings: &mut Vec<Finding>) -> Result<()> {
    let (out, fixtures, manifest, threads, progress) =
        (c.out, c.fixtures, &c.manifest, c.threads, c.progress);
    let step = |what: &str| progress.step(c.t0, what);
    let narrow = model::read_model(&fixtures.join("models/narrow.npz"))?;
    let t = Template::from_model(&narrow);
    let mut variants = Vec::new();
    for (name, init, schedule) in [
        ("S-SCAPE + NRD, relaxed", Init::Sscape, Schedule::Relax),
        ("plain NRD, relaxed", Init::Static, Schedule::Relax),
        (
            "S-SCAPE + NRD, constant (CW)",
            Init::Sscape,
            Schedule::Constant,
        ),
    ] {
        step(&format!("registration: {name}"));
        let dir = out
            .join("registration")
            .join(name.replace([' ', ',', '+', '(', ')'], "_"));
        let _ = std::fs::remove_dir_all(&dir);
        let jobs = read_manifest(manifest, &dir)?;
        let o = RegisterOptions {
            init,
            schedule,
            ..Default::default()
        };
        let options = item_options(&t, Units::Auto, &o);
        let res = batch::run(&jobs, None, threads, &options, progress, |job| {
            register_item(&t, job, Units::Auto, &o)
        })?;
        let mut band = Vec::new();
        let mut truth = Vec::new();
        let mut b10 = Vec::new();
        for (job, oc) in &res {
            if matches!(oc, Outcome::Failed { .. }) {
                continue;
            }
            let r = RegistrationSummary::read(&job.out)?;
            let c = &r.quality.curve;
            if c.len() > 20 {
                band.push(mean(&c[10..=20]));
            }
            b10.push(r.item_result().below_10mm);
            truth.push(r.truth_error.map_or(f64::NAN, |e| e.mean_mm));
        }
        variants.push((name, mean(&band), mean(&b10), mean(&truth), res.len()));
    }
    *md += "## Registration (findings 1 and 2)\n\nNarrow model as initialisation, 20 components; quality = the paper's measure; \
       the 10-20 mm band is the mean of the cumulative curve over 10..20 mm.\n\n\
       | variant | scans | < 10 mm | 10-20 mm band | true correspondence error mm |\n|---|---|---|---|---|\n";
    for v in &variants {
        let _ = writeln!(
            md,
            "| {} | {} | {:.1}% | {:.1}% | {:.2} |",
            v.0,
            v.4,
            100.0 * v.2,
            100.0 * v.1,
            v.3
        );
    }
    findings.push(finding(
        "1. S-SCAPE initialisation before NRD improves the 10-20 mm range over plain NRD".into(),
        variants[0].1 > variants[1].1,
        format!(
            "band {:.1}% vs {:.1}%; true error {:.2} vs {:.2} mm",
            100.0 * variants[0].1,
            100.0 * variants[1].1,
            variants[0].3,
            variants[1].3
        ),
    ));
    findings.push(finding(
        "2. Relaxing the weights beats constant weights".into(),
        // The quality band can tie to the display precision; then the true correspondence
        // error decides (the numbers show both).
        variants[0].1 > variants[2].1 + 1e-3
            || ((variants[0].1 - variants[2].1).abs() <= 1e-3 && variants[0].3 < variants[2].3),
        format!(
            "band {:.2}% vs {:.2}%; true error {:.2} vs {:.2} mm",
            100.0 * variants[0].1,
            100.0 * variants[2].1,
            variants[0].3,
            variants[2].3
        ),
    ));

    Ok(())
}

/// The bootstrap section: its part of REPORT.md into `md`, its findings into `findings`.
fn bootstrap_section(c: &Ctx, md: &mut String, findings: &mut Vec<Finding>) -> Result<()> {
    let (sc, out, fixtures, manifest, g, progress) =
        (&c.sc, c.out, c.fixtures, &c.manifest, &c.g, c.progress);
    let step = |what: &str| progress.step(c.t0, what);
    // 3. Bootstrapping, from two starts: the narrow fixture space (111 bodies) and a weak
    // space learned from 10 narrow bodies (bootstrapping's use: a small hand-checked start).
    let weak = out.join("narrow10.npz");
    {
        let subj = sample(Population::Narrow, 10, 1, &g.assets, &g.rig)?;
        let data = g.template_bodies(&subj, false)?;
        model::write_model(
            &weak,
            &learn(&data, &g.template_rig(), 9, ModelInfo::default())?,
        )?;
    }
    *md += &format!("\n## Bootstrapping (finding 3)\n\nEach pass registers every scan with the current space (S-SCAPE + NRD), accepts it \
       when at least 85% of vertices are within 10 mm and the landmark residual is at most 30 mm (the automatic review), \
       and learns the next space from the accepted registrations after NH normalization. Starting spaces: a weak one \
       learned from 10 narrow bodies (bootstrapping's use: a small start) on the database (at full scale {BOOTSTRAP_SCANS} generated \
       broad-population laser scans, else the registration scans), and, at full scale, the narrow fixture space \
       (111 bodies) on the 16 fixture scans as a control. The 10-30 mm band is the mean of the \
       cumulative quality curve over 10..30 mm, averaged over the registered scans.\n\n\
       | start | pass | scans | accepted | < 10 mm | 10-30 mm band | quality mean mm | true correspondence error mm |\n|---|---|---|---|---|---|---|---|\n");
    // The database: the registration scans, or generated ones (full scale).
    let bootstrap_manifest = match sc.bootstrap_scans {
        None => manifest.clone(),
        Some(n) => generated_scans(g, n, &out.join("bootstrap-scans"))?,
    };
    let mut starts = Vec::new();
    let mut start_list = vec![("narrow-10", weak.clone(), &bootstrap_manifest)];
    if sc.bootstrap_control {
        start_list.push(("narrow-111", fixtures.join("models/narrow.npz"), manifest));
    }
    for (start, init, database) in start_list {
        step(&format!("bootstrap from {start}: {} passes", sc.passes));
        let bdir = out.join("bootstrap").join(start);
        let _ = std::fs::remove_dir_all(&bdir);
        let passes = bootstrap(
            &BootstrapInputs {
                manifest: database.clone(),
                init_model: init,
                passes: sc.passes,
                review: None,
                min_quality: 0.85,
                max_landmark_mm: 30.0,
                options: RegisterOptions::default(),
                units: Units::Auto,
                jobs: None,
                out: bdir,
            },
            progress,
            &|_| {},
        )?
        .passes;
        let nan = |x: Option<f64>| x.unwrap_or(f64::NAN);
        for p in &passes {
            let _ = writeln!(
                md,
                "| {start} | {} | {} | {} | {:.1}% | {:.1}% | {:.2} | {:.2} |",
                p.pass,
                p.scans,
                p.accepted,
                100.0 * nan(p.below_10mm_mean),
                100.0 * nan(p.band_10_30_mean),
                nan(p.quality_mean_mm),
                nan(p.truth_mean_mm)
            );
        }
        starts.push((start, passes));
    }
    let acc = |p: Option<&PassReport>| p.map_or(0, |p| p.accepted);
    let band = |p: Option<&PassReport>| p.and_then(|p| p.band_10_30_mean).unwrap_or(f64::NAN);
    let summary = |(start, passes): &(&str, Vec<PassReport>)| {
        let (first, last) = (passes.first(), passes.last());
        format!(
            "from {start}: accepted {} -> {}, 10-30 mm band {:.1}% -> {:.1}%",
            acc(first),
            acc(last),
            100.0 * band(first),
            100.0 * band(last)
        )
    };
    // Judged on the weak start, where the first pass leaves scans to gain.
    let (first, last) = (starts[0].1.first(), starts[0].1.last());
    findings.push(finding(
        "3. Bootstrapping registers more scans and slightly improves the 10-30 mm range".into(),
        acc(last) > acc(first) && band(last) > band(first),
        format!(
            "{} scans; {}",
            starts[0].1.first().map_or(0, |p| p.scans),
            starts.iter().map(summary).collect::<Vec<_>>().join("; ")
        ),
    ));
    Ok(())
}

/// `f` on every body of `bodies` in parallel, each reported to `progress` under `what`.
fn each_body(
    progress: &dyn Progress,
    what: &str,
    bodies: &[Vec<Vec3>],
    f: impl Fn(&[Vec3]) -> Result<Vec<Vec3>> + Sync,
) -> Result<Vec<Vec<Vec3>>> {
    use rayon::prelude::*;
    progress.begin(what, bodies.len());
    let r = bodies
        .par_iter()
        .enumerate()
        .map(|(i, m)| {
            let r = f(m);
            progress.item(
                &format!("body {}", i + 1),
                if r.is_ok() { "ok" } else { "FAILED" },
            );
            r
        })
        .collect::<Result<_>>();
    progress.end();
    r
}

/// The posture section: its part of REPORT.md into `md`, its findings into `findings`.
fn posture_section(c: &Ctx, md: &mut String, findings: &mut Vec<Finding>) -> Result<()> {
    let (sc, out, g, progress) = (&c.sc, c.out, &c.g, c.progress);
    let step = |what: &str| progress.step(c.t0, what);
    // 4. Posture normalization: spaces from posed bodies, unnormalized vs NH-normalized.
    step("posture: the reference space (200 bodies)");
    let ref_subjects = sample(Population::Broad, 200, 31, &g.assets, &g.rig)?;
    let (rm, rj) = g.template_bodies_with_joints(&ref_subjects)?;
    let (reference, _) =
        learn_with_joints(&rm, Some(&rj), &g.template_rig(), 50, ModelInfo::default())?;
    let subjects = sample(Population::Broad, sc.bodies, 32, &g.assets, &g.rig)?;
    let posed = g.template_bodies_reporting(&subjects, true, progress)?;
    let normalized = each_body(progress, "NH normalization", &posed, |m| {
        normalize_nh(&reference, m, &NhOptions::default()).map(|r| r.rest)
    })?;
    let mean_mesh = reference.posed(&[], &reference.zero_pose());
    let wsx_normalized = each_body(progress, "WSX normalization", &posed, |m| {
        use crate::learn::wsx::{normalize_wsx, WsxOptions};
        normalize_wsx(&mean_mesh, &reference.faces, m, &WsxOptions::default())
    })?;
    let kmax = 30.min(sc.bodies - 2);
    let mut curves = Vec::new();
    for (name, data) in [
        ("unnormalized (posed)", &posed),
        ("NH-normalized", &normalized),
        ("WSX-normalized", &wsx_normalized),
    ] {
        step(&format!(
            "posture: {name}: generalization and specificity ({} samples)",
            sc.samples
        ));
        let aligned = generalized_procrustes(data, 10, 1e-6)?;
        let gen = generalization(&aligned, kmax)?;
        let m = learn(data, &g.template_rig(), kmax, ModelInfo::default())?;
        let spec = specificity(&m, &aligned, kmax, sc.samples, 3)?;
        curves.push((name, gen, spec));
    }
    write_posture_curves(&curves, out)?;
    *md += &format!(
    "\n## Posture normalization (finding 4)\n\n{} generated bodies in sampled postures; each space learned from them as they are, or after NH \
     normalization (pose fit, inverse skinning with a learned joint regressor, Laplacian repair), or after WSX normalization \
     (the reference space's mean given each body's per-triangle stretches, `src/learn/wsx.rs`). \
     Generalization: leave-one-out, mean vertex error; specificity: {} random shapes vs the nearest training mesh.\n\n\
     | space | generalization k=5 | k=10 | k=20 | specificity k=5 | k=10 | k=20 |\n|---|---|---|---|---|---|---|\n",
    sc.bodies, sc.samples
);
    for (name, gen, spec) in &curves {
        let gk = |k: usize| gen.get(k).copied().unwrap_or(f64::NAN);
        let sk = |k: usize| spec.get(k - 1).copied().unwrap_or(f64::NAN);
        let _ = writeln!(
            md,
            "| {name} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
            gk(5),
            gk(10),
            gk(20),
            sk(5),
            sk(10),
            sk(20)
        );
    }
    *md += "\nThe whole curves (1 to the largest component count; `posture_curves.json`, mm):\n\n\
           ![generalization](posture_generalization.png) ![specificity](posture_specificity.png)\n";
    let better = (1..=kmax.min(20)).all(|k| curves[1].1[k] < curves[0].1[k])
        && curves[1].2[9.min(kmax - 1)] < curves[0].2[9.min(kmax - 1)];
    findings.push(finding(
    "4. Posture normalization improves generalization and specificity".into(),
    better,
    format!(
        "generalization at 10 components {:.2} vs {:.2} mm, specificity {:.2} vs {:.2} mm (NH vs unnormalized); \
         WSX {:.2} / {:.2} mm (the paper finds WSX best{})",
        curves[1].1[10.min(kmax)], curves[0].1[10.min(kmax)], curves[1].2[9.min(kmax - 1)], curves[0].2[9.min(kmax - 1)],
        curves[2].1[10.min(kmax)], curves[2].2[9.min(kmax - 1)],
        if curves[2].1[10.min(kmax)] < curves[1].1[10.min(kmax)] { "; here too" } else { "; here NH is better" }
    ),
));

    Ok(())
}

/// The training-set size table of REPORT.md into `md`: each space of `models` (trained on
/// `sizes` bodies, then the narrow 111) fitted to 100 held-out broad bodies (seed 777, as
/// `bodyfit model holdout`). Returns each space's error at 20 components (mm).
fn held_out_table(
    g: &Generator,
    models: &[(String, PathBuf)],
    sizes: &[usize],
    md: &mut String,
) -> Result<Vec<(String, f64)>> {
    let held_out_subjects = sample(Population::Broad, 100, 777, &g.assets, &g.rig)?;
    let held_out = g.template_bodies(&held_out_subjects, false)?;
    *md += "\n## Training-set size (paper §4)\n\nBroad spaces learned from the first n bodies of one broad population \
       (each set contains the smaller ones), and the narrow fixture \
       space. Held-out error: the space fitted to 100 other broad bodies (known correspondences, rest posture), mean \
       vertex error in mm.\n\n| space | training bodies | held-out k=5 | k=10 | k=20 | k=50 |\n|---|---|---|---|---|---|\n";
    let mut held_out_of = Vec::new();
    let training = sizes.iter().copied().chain([111]);
    for ((name, path), n_training) in models.iter().zip(training) {
        let m = model::read_model(path)?;
        let curve = crate::learn::evaluate::reconstruction_curve(&m, &held_out, 50)?;
        let at = |k: usize| {
            curve
                .get(k.min(curve.len().saturating_sub(1)))
                .copied()
                .unwrap_or(f64::NAN)
        };
        let _ = writeln!(
            md,
            "| {name} | {} | {:.2} | {:.2} | {:.2} | {:.2} |",
            n_training,
            at(5),
            at(10),
            at(20),
            at(50)
        );
        held_out_of.push((name.clone(), at(20)));
    }
    Ok(held_out_of)
}

/// The depth section: its part of REPORT.md into `md`, its findings into `findings`.
/// `section` marks the end of the training-set size part.
fn depth_section(
    c: &Ctx,
    md: &mut String,
    findings: &mut Vec<Finding>,
    section: &mut dyn FnMut(&'static str),
) -> Result<()> {
    let (sc, out, fixtures, g, progress) = (&c.sc, c.out, c.fixtures, &c.g, c.progress);
    let step = |what: &str| progress.step(c.t0, what);
    // 5. Depth reconstruction and training-set size: broad spaces from the first n bodies
    // of one population ([`training_size_models`]), and the narrow fixture space (111
    // bodies).
    let mut sizes: Vec<usize> = sc.sizes.iter().copied().chain([111, 1000]).collect();
    sizes.sort_unstable();
    sizes.dedup();
    let largest = sizes.last().copied().unwrap_or(1000);
    let name_of = |n: usize| size_model_name(n, largest);
    step(&format!("depth: spaces from {sizes:?} bodies"));
    let mut models = training_size_models(g, out, &sizes)?;
    models.push(("narrow-111".to_string(), fixtures.join("models/narrow.npz")));
    let held_out_of = held_out_table(g, &models, &sizes, md)?;
    section("training-set size (learning, held-out error)");
    step("depth: reconstructing the recorded subjects with every space (a line each)");
    let rows = run_demo(
        fixtures,
        &models,
        &sc.demo_components,
        false,
        &out.join("depth"),
        progress,
        &|r, secs| progress.note(&crate::ops::demo::row_line(r, secs)),
    )?;
    *md += "\n## Depth reconstruction (finding 5)\n\nThe Helten protocol on the recorded subjects; mean per-vertex error in the standard posture \
       against the same space fitted to the laser scan (the paper's protocol) and against the true body.\n\n\
       | space | components | vs laser-scan fit mm | vs true body mm |\n|---|---|---|---|\n";
    let mut truth_of = std::collections::BTreeMap::new();
    for (mname, _) in &models {
        for &k in &sc.demo_components {
            let r: Vec<_> = rows
                .iter()
                .filter(|r| &r.model == mname && r.components == k)
                .collect();
            if r.is_empty() {
                // E.g. a 50-body space has 49 components: nothing ran (run_demo reports why).
                let _ = writeln!(md, "| {mname} | {k} | n/a (no subject ran) | n/a |");
                continue;
            }
            let gt = mean(&r.iter().map(|r| r.mean_mm).collect::<Vec<_>>());
            let tr = mean(&r.iter().filter_map(|r| r.truth_mean_mm).collect::<Vec<_>>());
            truth_of.insert((mname.clone(), k), tr);
            let _ = writeln!(md, "| {mname} | {k} | {gt:.2} | {tr:.2} |");
        }
    }
    let k0 = sc.demo_components[0];
    let truth = |n: &str| {
        truth_of
            .get(&(n.to_string(), k0))
            .copied()
            .unwrap_or(f64::NAN)
    };
    let (b, b1, n) = (truth("broad-1000"), truth("broad-111"), truth("narrow-111"));
    // "1000 samples already give a good space": within 5% of the largest space, on depth
    // reconstruction against the true body.
    let big_name = name_of(largest);
    let big = truth(&big_name);
    let size_text = sizes
        .iter()
        .map(|&s| format!("{} {:.2}", name_of(s), truth(&name_of(s))))
        .collect::<Vec<_>>()
        .join(", ");
    findings.push(finding(
    "5. A broad space beats a narrow one on depth reconstruction, even at equal training-set size; 1000 samples already give a good space".into(),
    b < n && b1 < n && b <= 1.05 * big,
    format!(
        "vs the true body at {k0} components: {size_text}, narrow-111 {n:.2} mm; {}; held-out error at 20 components: {}",
        if largest > 1000 {
            format!("broad-1000 vs {big_name}: {:+.1}%", 100.0 * (b / big - 1.0))
        } else {
            "no space above 1000 bodies at this scale".to_string()
        },
        held_out_of
            .iter()
            .map(|(m, e)| format!("{m} {e:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    ),
));

    Ok(())
}

/// The report's sections, in order; `run` takes any subset (the findings of the others are
/// left out).
pub const SECTIONS: [&str; 4] = ["registration", "bootstrap", "posture", "depth"];

/// A finding of the paper: its statement, whether it is reproduced here, the numbers.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Finding {
    pub finding: String,
    pub reproduced: bool,
    pub numbers: String,
}

/// `findings.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Findings {
    pub scale: String,
    pub findings: Vec<Finding>,
    pub seconds: f64,
}

/// What an experiment run gives: REPORT.md's text and the findings.
pub struct ExperimentReport {
    pub markdown: String,
    pub findings: Findings,
}

/// What the sections share.
struct Ctx<'a> {
    sc: Scale,
    fixtures: &'a Path,
    out: &'a Path,
    /// The registration scans' manifest (absolute paths).
    manifest: PathBuf,
    threads: usize,
    g: Generator,
    progress: &'a dyn Progress,
    t0: Instant,
}

/// The sizes of `scale` ("small" or "full").
fn scale_of(scale: &str) -> Result<Scale> {
    Ok(match scale {
        "small" => Scale {
            scans: 8,
            bodies: 60,
            passes: 2,
            samples: 1000,
            demo_components: vec![20],
            bootstrap_scans: None,
            bootstrap_control: false,
            sizes: vec![50, 100],
        },
        "full" => Scale {
            scans: usize::MAX,
            bodies: 400,
            passes: 5,
            samples: 10000,
            demo_components: vec![20, 30, 40, 50],
            bootstrap_scans: Some(BOOTSTRAP_SCANS),
            bootstrap_control: true,
            sizes: vec![50, 100, 2000],
        },
        s => {
            return Err(Error::invalid(format!(
                "unknown --scale {s:?}: small or full"
            )))
        }
    })
}

/// Write the first `n` scans of the fixture manifest with absolute paths to `manifest`.
fn write_scan_manifest(fixtures: &Path, n: usize, out: &Path, manifest: &Path) -> Result<()> {
    let all = read_manifest(&fixtures.join("scans/manifest.txt"), out)?;
    let mut mtext = String::new();
    let abs = |p: &Path| {
        std::fs::canonicalize(p)
            .unwrap_or(p.to_path_buf())
            .display()
            .to_string()
    };
    for j in &all[..all.len().min(n)] {
        let p = |x: &Option<PathBuf>| x.as_deref().map(abs).unwrap_or_default();
        let _ = writeln!(
            mtext,
            "{} {} {}",
            abs(&j.scan),
            p(&j.landmarks),
            p(&j.truth)
        );
    }
    write_bytes_atomic(manifest, mtext.as_bytes())
}

/// Run the experiments; `fixtures` holds models/, scans/ and kinect/; `sections`: a
/// comma-separated subset of [`SECTIONS`] or "all" ("depth" includes the training-set size
/// study, whose spaces it fits). Writes `REPORT.md`, `findings.json` and each section's
/// outputs into `out`; each step goes to `progress` (a long run is otherwise silent for
/// minutes).
pub fn run(
    scale: &str,
    sections: &str,
    fixtures: &Path,
    wheel: &Path,
    out: &Path,
    progress: &dyn Progress,
) -> Result<ExperimentReport> {
    let chosen: Vec<&str> = if sections == "all" {
        SECTIONS.to_vec()
    } else {
        sections.split(',').map(str::trim).collect()
    };
    if let Some(bad) = chosen.iter().find(|s| !SECTIONS.contains(s)) {
        return Err(Error::invalid(format!(
            "unknown --sections entry {bad:?}: all, or a comma-separated list of {}",
            SECTIONS.join(", ")
        )));
    }
    let want = |s: &str| chosen.contains(&s);
    let sc = scale_of(scale)?;
    let t0 = Instant::now();
    let mut times: Vec<(&str, f64)> = Vec::new();
    let mut last = Instant::now();
    let mut section = |name: &'static str| {
        times.push((name, last.elapsed().as_secs_f64()));
        progress.step(
            t0,
            &format!("{name}: done in {:.0} s", last.elapsed().as_secs_f64()),
        );
        last = Instant::now();
    };
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut md = format!(
        "# bodyfit: the paper's experiments on the open population ({scale} scale)\n\n\
         Command: `bodyfit experiment paper --scale {scale}{} --out {}`. Data: `{}/scans` (generated \
         laser scans with known truth), `{}/kinect` (the recorded Helten-style subjects), and \
         bodies generated from the MakeHuman assets. Units: mm.\n\n",
        if sections == "all" {
            String::new()
        } else {
            format!(" --sections {sections}")
        },
        out.display(),
        fixtures.display(),
        fixtures.display()
    );
    let mut findings: Vec<Finding> = Vec::new();
    let manifest = out.join("scans_manifest.txt");
    write_scan_manifest(fixtures, sc.scans, out, &manifest)?;
    let threads = crate::ops::register::threads(None);
    let ctx = Ctx {
        sc,
        fixtures,
        out,
        manifest,
        threads,
        g: Generator::load(wheel)?,
        progress,
        t0,
    };
    if want("registration") {
        registration_section(&ctx, &mut md, &mut findings)?;
        section("registration variants");
    }

    if want("bootstrap") {
        bootstrap_section(&ctx, &mut md, &mut findings)?;
        section("bootstrapping");
    }

    if want("posture") {
        posture_section(&ctx, &mut md, &mut findings)?;
        section("posture normalization");
    }

    if want("depth") {
        depth_section(&ctx, &mut md, &mut findings, &mut section)?;
        section("depth reconstruction");
    }

    md += "\n## The paper's findings\n\n| finding | here | numbers |\n|---|---|---|\n";
    for f in &findings {
        let _ = writeln!(
            md,
            "| {} | {} | {} |",
            f.finding,
            if f.reproduced {
                "reproduced"
            } else {
                "not reproduced"
            },
            f.numbers
        );
    }
    let _ = writeln!(
        md,
        "\nRun time: {:.0} s on {threads} threads ({}).",
        t0.elapsed().as_secs_f64(),
        times
            .iter()
            .map(|(n, t)| format!("{n} {t:.0} s"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    write_bytes_atomic(&out.join("REPORT.md"), md.as_bytes())?;
    let findings = Findings {
        scale: scale.into(),
        findings,
        seconds: t0.elapsed().as_secs_f64(),
    };
    write_json_atomic(&out.join("findings.json"), &findings)?;
    Ok(ExperimentReport {
        markdown: md,
        findings,
    })
}
