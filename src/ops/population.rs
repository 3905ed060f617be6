//! Operations over the MakeHuman population and learned spaces: one body, the registration
//! template, a population sample, learning a space, held-out reconstruction, shape-space
//! statistics (evaluate-model) and posture normalization.

use crate::error::{Error, Result};
use crate::geometry::{Mesh, Vec3};
use crate::io::atomic::write_json_atomic;
use crate::io::{read_mesh, write_mesh};
use crate::learn::{evaluate::reconstruction_curve, learn_with_joints, TemplateRig};
use crate::makehuman::body::{generate, Phenotype};
use crate::makehuman::wheel::ANNY_WHEEL;
use crate::model::sscape::{ModelInfo, SScapeParts};
use crate::model::{self, Region, SScape};
use crate::population::dataset::Generator;
use crate::population::sampler::{sample, solve_height, Population, Subject};
use crate::progress::Progress;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A generated body as written.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BodySummary {
    pub vertices: usize,
    pub stature_mm: f64,
    /// The MakeHuman height parameter solved for the stature.
    pub height_parameter: f64,
}

/// One MakeHuman body of phenotype `ph` at `stature_mm` (the height parameter solved for
/// it), written to `out` (mm, z up); `template`: in the template topology instead of the
/// full body.
pub fn body(
    g: &Generator,
    ph: Phenotype,
    stature_mm: f64,
    template: bool,
    out: &Path,
) -> Result<BodySummary> {
    for (name, v) in [
        ("gender", ph.gender),
        ("age", ph.age),
        ("muscle", ph.muscle),
        ("weight", ph.weight),
        ("proportions", ph.proportions),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(Error::invalid(format!(
                "{name} {v}: MakeHuman's parameters run from 0 to 1"
            )));
        }
    }
    if !(stature_mm.is_finite() && stature_mm > 0.0) {
        return Err(Error::invalid(format!(
            "stature {stature_mm} mm: not a stature"
        )));
    }
    let height = solve_height(&g.assets, &g.rig, &ph, &[], stature_mm)?;
    let ph = Phenotype { height, ..ph };
    let b = generate(&g.assets, &g.rig, &ph, &[])?;
    // The height parameter stops at its ends: a stature beyond them is not reached.
    if (b.stature() - stature_mm).abs() > 5.0 {
        return Err(Error::invalid(format!(
            "stature {stature_mm:.0} mm is out of reach for this phenotype: the nearest its height parameter comes is {:.0} mm (height {height:.2})",
            b.stature()
        )));
    }
    let mut mesh = if template {
        Mesh::new(g.template.restrict(&b.positions), g.template.faces.clone())
    } else {
        Mesh::new(b.positions.clone(), g.assets.body_faces.clone())
    };
    mesh.compute_normals();
    write_mesh(out, &mesh, "mm")?;
    Ok(BodySummary {
        vertices: mesh.len(),
        stature_mm: b.stature(),
        height_parameter: height,
    })
}

/// A landmark of the template: its name and 0-based vertex.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct NamedVertex {
    pub name: String,
    pub vertex: u32,
}

/// How well the registration template covers the full body (mm).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TemplateReport {
    pub vertices: usize,
    pub triangles: usize,
    /// Largest distance of a template vertex to the full body's surface.
    pub template_to_body_max_mm: f64,
    /// The full body's vertices to the template surface: mean and max (Hausdorff).
    pub body_to_template_mean_mm: f64,
    pub hausdorff_mm: f64,
    /// Head, hands, feet and body: their shares of the vertices and of the surface.
    pub regions: Vec<RegionShare>,
    pub landmarks: Vec<NamedVertex>,
}

/// One region's share of the template's vertices and of its surface (fractions of 1; the
/// area is the template's own, a third of each triangle to each of its vertices).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RegionShare {
    pub region: String,
    pub vertices: usize,
    pub vertex_share: f64,
    pub area_share: f64,
}

/// Build the registration template (`vertices`, default 6,500) from the default MakeHuman
/// body and write it to `out` as a pose-only model (0 components); `report`: also its
/// coverage report.
pub fn template(
    g: &mut Generator,
    out: &Path,
    report: Option<&Path>,
    vertices: Option<usize>,
) -> Result<TemplateReport> {
    if let Some(n) = vertices {
        if !(500..=60_000).contains(&n) {
            return Err(Error::invalid(format!(
                "--vertices {n}: choose 500..=60000"
            )));
        }
        g.template = crate::population::template::Template::build(&g.assets, &g.rig, n)?;
    }
    let b = generate(&g.assets, &g.rig, &Phenotype::default(), &[])?;
    let t = &g.template;
    let tpos = t.restrict(&b.positions);
    // Every template vertex on the full body's surface, and the body's distance to the template.
    let on_body = crate::geometry::nearest::distances_to_surface(
        &tpos,
        &b.positions,
        &g.assets.body_faces,
        16,
    )?;
    let body_to_t =
        crate::geometry::nearest::distances_to_surface(&b.positions, &tpos, &t.faces, 16)?;
    let model = pose_only_model(g, &b, &tpos)?;
    model::write_model(out, &model)?;
    let area = crate::population::template::area_shares(&tpos, &t.faces, &t.regions);
    let regions = Region::ALL
        .iter()
        .map(|&r| {
            let n = t.regions.iter().filter(|&&q| q == r).count();
            RegionShare {
                region: r.name().to_string(),
                vertices: n,
                vertex_share: n as f64 / t.len() as f64,
                area_share: area[r as usize],
            }
        })
        .collect();
    let rep = TemplateReport {
        vertices: t.len(),
        triangles: t.faces.len(),
        template_to_body_max_mm: on_body.iter().cloned().fold(0.0, f64::max),
        body_to_template_mean_mm: body_to_t.iter().sum::<f64>() / body_to_t.len() as f64,
        hausdorff_mm: body_to_t.iter().cloned().fold(0.0, f64::max),
        regions,
        landmarks: t
            .landmarks
            .iter()
            .map(|(n, v)| NamedVertex {
                name: n.clone(),
                vertex: *v,
            })
            .collect(),
    };
    if let Some(r) = report {
        write_json_atomic(r, &rep)?;
    }
    Ok(rep)
}

fn pose_only_model(
    g: &Generator,
    body: &crate::makehuman::body::Body,
    tpos: &[Vec3],
) -> Result<SScape> {
    let rig = g.template_rig();
    let mean: Vec<f64> = tpos.iter().flat_map(|p| p.iter().copied()).collect();
    SScape::new(SScapeParts {
        mean,
        basis: Vec::new(),
        eigenvalues: Vec::new(),
        faces: rig.faces,
        skeleton: body.skeleton(),
        weights: rig.weights,
        landmarks: rig.landmarks,
        regions: rig.regions,
        info: info("the MakeHuman template (default body), pose-only"),
        regressor: None,
    })
}

fn info(what: &str) -> ModelInfo {
    ModelInfo {
        source: format!("{what}; MakeHuman assets from {ANNY_WHEEL}"),
        licence: "CC0-1.0 (derived from the CC0 MakeHuman assets)".into(),
        notes: String::new(),
    }
}

/// What to learn a space from.
pub enum LearnFrom<'a> {
    /// A generated population: kind, size, seed; in the sampled postures (`posed`) or the
    /// rest posture, with a learned joint regressor (`learn_joints`, rest posture only).
    Population {
        g: &'a Generator,
        kind: Population,
        n: usize,
        seed: u64,
        posed: bool,
        learn_joints: bool,
    },
    /// Registered meshes in the topology of `template_model`.
    Meshes {
        meshes: &'a [PathBuf],
        template_model: &'a Path,
    },
}

/// A learned space as written.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct LearnSummary {
    pub meshes: usize,
    pub components: usize,
    /// Fraction of the variance in the first 10 components.
    pub explained_10: f64,
    /// Mean joint error of the learned regressor and of the min-weight rule (mm), with
    /// `learn_joints`.
    pub joint_error_mm: Option<f64>,
    pub joint_error_min_weight_mm: Option<f64>,
    pub seconds: f64,
}

/// Learn a space (Procrustes + PCA, `components` kept) and write it to `out`.
pub fn learn(
    from: LearnFrom,
    components: usize,
    out: &Path,
    progress: &dyn Progress,
) -> Result<LearnSummary> {
    let t0 = Instant::now();
    let (data, joints, rig, what) = match from {
        LearnFrom::Population {
            g,
            kind,
            n,
            seed,
            posed,
            learn_joints,
        } => {
            let subjects = sample(kind, n, seed, &g.assets, &g.rig)?;
            let (data, joints) = if posed || !learn_joints {
                (
                    g.template_bodies_reporting(&subjects, posed, progress)?,
                    None,
                )
            } else {
                let (d, j) = g.template_bodies_with_joints(&subjects)?;
                (d, Some(j))
            };
            let flag = match (posed, learn_joints) {
                (true, _) => " --posed",
                (false, true) => " --learn-joints",
                _ => "",
            };
            let what = format!("bodyfit learn --population {kind:?} --n {n} --seed {seed} --components {components}{flag}").to_lowercase();
            (data, joints, g.template_rig(), what)
        }
        LearnFrom::Meshes {
            meshes,
            template_model,
        } => {
            let tmodel = model::read_model(template_model)?;
            let data = meshes
                .iter()
                .map(|p| read_in_topology(p, tmodel.n_vertices(), "template"))
                .collect::<Result<Vec<_>>>()?;
            let what = format!("bodyfit learn on {} meshes", meshes.len());
            (data, None, TemplateRig::from_model(&tmodel), what)
        }
    };
    let (model, fit) = learn_with_joints(&data, joints.as_deref(), &rig, components, info(&what))?;
    model::write_model(out, &model)?;
    Ok(LearnSummary {
        meshes: data.len(),
        components: model.n_components(),
        explained_10: model.explained_variance(10),
        joint_error_mm: fit.map(|f| f.1),
        joint_error_min_weight_mm: fit.map(|f| f.0),
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// `model holdout --json`: reconstruction error of held-out bodies by components.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct HoldoutReport {
    pub population: String,
    pub n: usize,
    pub seed: u64,
    pub posed: bool,
    /// Entry k: k components (mm, mean per vertex).
    pub mean_vertex_error_mm_by_components: Vec<f64>,
}

/// Reconstruction error of `n` held-out generated bodies (seed `seed`, rest posture unless
/// `posed`) by number of components (0 to all of the model's); `json`: also written there.
pub fn holdout(
    m: &SScape,
    g: &Generator,
    pop: Population,
    n: usize,
    seed: u64,
    posed: bool,
    json: Option<&Path>,
) -> Result<HoldoutReport> {
    let subjects = sample(pop, n, seed, &g.assets, &g.rig)?;
    let data = g.template_bodies(&subjects, posed)?;
    let rep = HoldoutReport {
        population: format!("{pop:?}").to_lowercase(),
        n,
        seed,
        posed,
        mean_vertex_error_mm_by_components: reconstruction_curve(m, &data, m.n_components())?,
    };
    if let Some(p) = json {
        write_json_atomic(p, &rep)?;
    }
    Ok(rep)
}

/// A sampled population with each subject's rest-posture stature (mm).
pub struct PopulationSample {
    pub subjects: Vec<Subject>,
    pub statures_mm: Vec<f64>,
}

/// Sample `n` subjects of `kind` (seed `seed`); with `out`, write `subjects.json` and
/// `meshes/ID.ply` (template topology, sampled posture, mm) there.
pub fn population(
    g: &Generator,
    kind: Population,
    n: usize,
    seed: u64,
    out: Option<&Path>,
) -> Result<PopulationSample> {
    if n == 0 {
        return Err(Error::invalid("population --n 0: at least one subject"));
    }
    let subjects = sample(kind, n, seed, &g.assets, &g.rig)?;
    let rest = g.template_bodies(&subjects, false)?;
    let statures_mm: Vec<f64> = rest.iter().map(|m| SScape::stature(m)).collect();
    if let Some(dir) = out {
        let meshes = g.template_bodies(&subjects, true)?;
        std::fs::create_dir_all(dir.join("meshes")).map_err(|e| Error::io(dir, e))?;
        for (s, m) in subjects.iter().zip(&meshes) {
            let mut mesh = Mesh::new(m.clone(), g.template.faces.clone());
            mesh.compute_normals();
            write_mesh(
                &dir.join("meshes").join(format!("{}.ply", s.id)),
                &mesh,
                "mm",
            )?;
        }
        write_json_atomic(&dir.join("subjects.json"), &subjects)?;
    }
    Ok(PopulationSample {
        subjects,
        statures_mm,
    })
}

/// Where `evaluate-model`'s meshes come from.
pub enum StatsData<'a> {
    /// PLY/OBJ files in a directory, in the model's topology (mm).
    Dir(&'a Path),
    /// A generated population in the rest posture.
    Population {
        g: &'a Generator,
        kind: Population,
        n: usize,
    },
}

/// Seconds of each statistic.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct StatsSeconds {
    pub generalization: f64,
    pub specificity: f64,
}

/// `model_stats.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ModelStats {
    pub model: String,
    pub meshes: usize,
    pub samples: usize,
    pub seed: u64,
    pub units: String,
    /// Entry k-1: fraction of variance in k components.
    pub compactness: Vec<f64>,
    /// Entry k: leave-one-out error with k components (0: the mean), mm.
    pub generalization_mm: Vec<f64>,
    /// Entry k-1: mean distance of sampled bodies to the nearest mesh, k components, mm.
    pub specificity_mm: Vec<f64>,
    pub generalization_index: String,
    pub specificity_index: String,
    pub seconds: StatsSeconds,
}

/// Shape-space statistics of the model at `model_path` over `data`: compactness,
/// leave-one-out generalization, specificity (`samples` random shapes, seed `seed`) up to
/// `max_k` components; writes `model_stats.json` and the three curves (PNG) into `out`.
pub fn evaluate_model(
    model_path: &Path,
    data: StatsData,
    seed: u64,
    max_k: usize,
    samples: usize,
    out: &Path,
    progress: &dyn Progress,
) -> Result<ModelStats> {
    use crate::learn::procrustes::{absolute_orientation, generalized_procrustes};
    use crate::learn::statistics::{compactness, generalization, specificity};
    let model = model::read_model(model_path)?;
    let meshes: Vec<Vec<Vec3>> = match data {
        StatsData::Dir(dir) => {
            let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
                .map_err(|e| Error::io(dir, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.extension().is_some_and(|e| {
                        e.eq_ignore_ascii_case("ply") || e.eq_ignore_ascii_case("obj")
                    })
                })
                .collect();
            files.sort();
            files
                .iter()
                .map(|p| read_in_topology(p, model.n_vertices(), "model"))
                .collect::<Result<_>>()?
        }
        StatsData::Population { g, kind, n } => {
            let subjects = sample(kind, n, seed, &g.assets, &g.rig)?;
            g.template_bodies_reporting(&subjects, false, progress)?
        }
    };
    if meshes.len() < 3 {
        return Err(Error::invalid(format!(
            "{} meshes: at least 3 are needed",
            meshes.len()
        )));
    }
    let t0 = Instant::now();
    progress.step(
        t0,
        &format!("leave-one-out generalization over {} meshes", meshes.len()),
    );
    let aligned = generalized_procrustes(&meshes, 10, 1e-6)?;
    let gen = generalization(&aligned, max_k)?;
    let t_gen = t0.elapsed().as_secs_f64();
    let mean: Vec<Vec3> = model
        .mean
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    let to_mean: Vec<Vec<Vec3>> = meshes
        .iter()
        .map(|m| {
            let t = absolute_orientation(m, &mean, None, false)?;
            Ok(m.iter().map(|p| t.apply(p)).collect())
        })
        .collect::<Result<_>>()?;
    let t1 = Instant::now();
    progress.step(t0, &format!("specificity: {samples} sampled bodies"));
    let spec = specificity(&model, &to_mean, max_k, samples, seed)?;
    let t_spec = t1.elapsed().as_secs_f64();
    let stats = ModelStats {
        model: crate::io::path_for_json(model_path),
        meshes: meshes.len(),
        samples,
        seed,
        units: "mm, mean per-vertex Euclidean distance; compactness: fraction of variance".into(),
        compactness: compactness(&model),
        generalization_mm: gen,
        specificity_mm: spec,
        generalization_index: "entry k = k components (0 = the mean)".into(),
        specificity_index: "entry k-1 = k components".into(),
        seconds: StatsSeconds {
            generalization: t_gen,
            specificity: t_spec,
        },
    };
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    write_json_atomic(&out.join("model_stats.json"), &stats)?;
    stats_plots(&stats, max_k, out)?;
    Ok(stats)
}

/// The three curves of `evaluate-model` as PNG plots.
fn stats_plots(stats: &ModelStats, max_k: usize, out: &Path) -> Result<()> {
    use crate::render::plot::{plot, y_range_from_zero, Axes, Series, YFormat};
    let kx = max_k.max(1) as f64;
    let curve = |v: &[f64], x0: usize| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(k, y)| ((k + x0) as f64, *y))
            .collect()
    };
    for (file, title, label, color, points, y_label, y_format) in [
        (
            "generalization.png",
            "Generalization (held-out bodies)",
            "generalization",
            [200, 40, 40],
            curve(&stats.generalization_mm, 0),
            "mean vertex error (mm)",
            YFormat::Number(1),
        ),
        (
            "specificity.png",
            "Specificity (sampled bodies)",
            "specificity",
            [40, 90, 200],
            curve(&stats.specificity_mm, 1),
            "mean vertex distance (mm)",
            YFormat::Number(1),
        ),
        (
            "compactness.png",
            "Compactness",
            "compactness",
            [40, 150, 60],
            curve(&stats.compactness, 1),
            "variance explained (%)",
            YFormat::Percent,
        ),
    ] {
        let series = [Series {
            label: label.into(),
            color,
            points,
        }];
        let y_range = match y_format {
            YFormat::Percent => (0.0, 1.03),
            YFormat::Number(_) => y_range_from_zero(&series),
        };
        plot(
            &series,
            &Axes {
                title,
                x_label: "shape components",
                y_label,
                x_range: (0.0, kx),
                y_range,
                y_format,
            },
            720,
            440,
        )?
        .write_png(&out.join(file))?;
    }
    Ok(())
}

/// A posture normalization method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum NormalizeMethod {
    /// Skeleton fit, inverse skinning, Laplacian repair of the joint regions.
    Nh,
    /// The model's mean takes each mesh's per-triangle stretches.
    Wsx,
    /// The same with localized Laplacian coordinates.
    WsxLaplacian,
}

/// One normalized mesh: input, output, and what was done.
#[derive(Clone, Debug)]
pub struct Normalized {
    pub input: PathBuf,
    pub output: PathBuf,
    pub what: String,
}

/// Posture normalization of `meshes` (model topology, mm) to the model's rest posture,
/// each written into `out` under its file name (see [`output_names`]); `on_mesh` gets each
/// as it is written. Returns the notes (e.g. an NH model without a learned regressor).
pub fn normalize(
    meshes: &[PathBuf],
    method: NormalizeMethod,
    model_path: &Path,
    out: &Path,
    on_mesh: &dyn Fn(&Normalized),
) -> Result<Vec<String>> {
    use crate::learn::normalize::{normalize_nh, NhOptions};
    use crate::learn::wsx::{normalize_wsx, normalize_wsx_laplacian, WsxOptions};
    if meshes.is_empty() {
        return Err(Error::invalid("no meshes given"));
    }
    let names = output_names(meshes)?;
    let model = model::read_model(model_path)?;
    let mut notes = Vec::new();
    if method == NormalizeMethod::Nh && !model.regressor_learned {
        notes.push(format!(
            "{} uses the min-weight joint rule; a model learned with `learn --learn-joints` places joints closer to the body's",
            model_path.display()
        ));
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    // WSX: the model's mean mesh gives the common posture.
    let mean_mesh = model.posed(&[], &model.zero_pose());
    for (p, name) in meshes.iter().zip(names) {
        let m = read_checked(p, &model, &mut notes)?;
        let (rest, what) = match method {
            NormalizeMethod::Wsx => (
                normalize_wsx(&mean_mesh, &model.faces, &m, &WsxOptions::default())?,
                "per-triangle stretches on the mean".to_string(),
            ),
            NormalizeMethod::WsxLaplacian => (
                normalize_wsx_laplacian(&mean_mesh, &model.faces, &m, &WsxOptions::default())?,
                "localized Laplacian coordinates on the mean".to_string(),
            ),
            NormalizeMethod::Nh => {
                let r = normalize_nh(&model, &m, &NhOptions::default())?;
                (
                    r.rest,
                    format!("{} joint-region vertices repaired", r.repaired),
                )
            }
        };
        let dst = out.join(name);
        write_mesh(&dst, &model.mesh_from(&rest), "mm")?;
        on_mesh(&Normalized {
            input: p.clone(),
            output: dst,
            what,
        });
    }
    Ok(notes)
}
/// Output file names for `normalize`'s inputs: each input's file name, or, where two
/// inputs share one (`a/scan.ply`, `b/scan.ply`), its folder's name and the file name
/// (`a_scan.ply`, `b_scan.ply`); an error when that still leaves two alike.
fn output_names(inputs: &[PathBuf]) -> Result<Vec<std::ffi::OsString>> {
    let file = |p: &PathBuf| {
        p.file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_else(|| "normalized.ply".into())
    };
    let count = |n: &std::ffi::OsString| inputs.iter().filter(|q| file(q) == *n).count();
    let names: Vec<std::ffi::OsString> = inputs
        .iter()
        .map(|p| {
            let n = file(p);
            if count(&n) < 2 {
                return n;
            }
            let dir = p
                .parent()
                .and_then(|d| d.file_name())
                .map(|d| d.to_os_string())
                .unwrap_or_default();
            let mut both = dir;
            both.push("_");
            both.push(&n);
            both
        })
        .collect();
    for (i, n) in names.iter().enumerate() {
        if let Some(j) = names[..i].iter().position(|m| m == n) {
            return Err(Error::invalid(format!(
                "{} and {} would both be written as {}: rename one, or normalize them in two runs",
                inputs[j].display(),
                inputs[i].display(),
                n.to_string_lossy()
            )));
        }
    }
    Ok(names)
}

/// Read a mesh that must have the `n` vertices of the `what` (template or model) it is
/// used with; returns its vertex positions (mm).
/// A mesh in `model`'s topology in mm: its stated units honoured, an unstated metres or
/// centimetres mesh scaled with a note, a re-ordered or non-finite one refused
/// ([`crate::measure::check::check_order_and_units`]).
fn read_checked(
    p: &Path,
    model: &crate::model::SScape,
    notes: &mut Vec<String>,
) -> Result<Vec<Vec3>> {
    let mut m = read_mesh(p)?;
    let stated = crate::io::stated_units(p).is_some();
    if stated && !m.positions.is_empty() {
        crate::io::units::scale_to_mm(p, &mut m, crate::io::units::Units::Auto, notes)?;
    }
    let (v, n) = crate::measure::check::check_order_and_units(
        model,
        m.positions,
        stated,
        &p.display().to_string(),
    )?;
    notes.extend(n);
    Ok(v)
}

fn read_in_topology(p: &Path, n: usize, what: &str) -> Result<Vec<Vec3>> {
    let m = read_mesh(p)?;
    if m.len() != n {
        return Err(Error::parse(
            p,
            0,
            format!("{} vertices, the {what} has {n}", m.len()),
        ));
    }
    Ok(m.positions)
}
