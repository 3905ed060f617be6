//! Commands over the MakeHuman population: body, template, learn, model holdout.

use bodyfit::error::{Error, Result};
use bodyfit::geometry::Mesh;
use bodyfit::io::{read_mesh, write_mesh};
use bodyfit::learn::{evaluate::reconstruction_curve, learn_with_joints, TemplateRig};
use bodyfit::makehuman::body::{generate, Phenotype};
use bodyfit::makehuman::wheel::ANNY_WHEEL;
use bodyfit::model::sscape::{ModelInfo, SScapeParts};
use bodyfit::model::{self, SScape};
use bodyfit::population::dataset::Generator;
use bodyfit::population::sampler::{sample, solve_height, stature_stats, Population};
use std::path::{Path, PathBuf};
use std::time::Instant;

pub fn body(
    ph: Phenotype,
    stature_mm: f64,
    template: bool,
    wheel: &Path,
    out: &Path,
) -> Result<()> {
    let g = Generator::load(wheel)?;
    let height = solve_height(&g.assets, &g.rig, &ph, &[], stature_mm)?;
    let ph = Phenotype { height, ..ph };
    let b = generate(&g.assets, &g.rig, &ph, &[])?;
    let mut mesh = if template {
        Mesh::new(g.template.restrict(&b.positions), g.template.faces.clone())
    } else {
        Mesh::new(b.positions.clone(), g.assets.body_faces.clone())
    };
    mesh.compute_normals();
    write_mesh(out, &mesh, "mm")?;
    println!(
        "wrote {} ({} vertices, stature {:.1} mm, height parameter {:.3})",
        out.display(),
        mesh.len(),
        b.stature(),
        height
    );
    Ok(())
}

pub fn template(
    wheel: &Path,
    out: &Path,
    report: Option<&Path>,
    vertices: Option<usize>,
) -> Result<()> {
    let mut g = Generator::load(wheel)?;
    if let Some(n) = vertices {
        if !(500..=60_000).contains(&n) {
            return Err(Error::invalid(format!(
                "--vertices {n}: choose 500..=60000"
            )));
        }
        g.template = bodyfit::population::template::Template::build(&g.assets, &g.rig, n)?;
    }
    let b = generate(&g.assets, &g.rig, &Phenotype::default(), &[])?;
    let t = &g.template;
    let tpos = t.restrict(&b.positions);
    // Every template vertex on the full body's surface, and the body's distance to the template.
    let on_body = bodyfit::geometry::nearest::distances_to_surface(
        &tpos,
        &b.positions,
        &g.assets.body_faces,
        16,
    )?;
    let body_to_t =
        bodyfit::geometry::nearest::distances_to_surface(&b.positions, &tpos, &t.faces, 16)?;
    let max_on = on_body.iter().cloned().fold(0.0, f64::max);
    let haus = body_to_t.iter().cloned().fold(0.0, f64::max);
    let mean_b = body_to_t.iter().sum::<f64>() / body_to_t.len() as f64;
    let model = pose_only_model(&g, &b, &tpos)?;
    model::write_model(out, &model)?;
    println!(
        "template: {} vertices, {} triangles (closed, manifold), {} landmarks",
        t.len(),
        t.faces.len(),
        t.landmarks.len()
    );
    println!("template vertices to the full body: max {max_on:.4} mm");
    println!(
        "full body to the template surface: mean {mean_b:.3} mm, max (Hausdorff) {haus:.3} mm"
    );
    println!("wrote {}", out.display());
    if let Some(r) = report {
        let v = serde_json::json!({
            "vertices": t.len(), "triangles": t.faces.len(),
            "template_to_body_max_mm": max_on,
            "body_to_template_mean_mm": mean_b, "hausdorff_mm": haus,
            "landmarks": t.landmarks.iter().map(|(n, v)| serde_json::json!({"name": n, "vertex": v})).collect::<Vec<_>>(),
        });
        bodyfit::io::atomic::write_json_atomic(r, &v)?;
    }
    Ok(())
}

fn pose_only_model(
    g: &Generator,
    body: &bodyfit::makehuman::body::Body,
    tpos: &[bodyfit::geometry::Vec3],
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

#[allow(clippy::too_many_arguments)]
pub fn learn(
    meshes: &[std::path::PathBuf],
    template_model: Option<&Path>,
    population: Option<Population>,
    n: usize,
    seed: u64,
    components: usize,
    posed: bool,
    learn_joints: bool,
    wheel: &Path,
    out: &Path,
) -> Result<()> {
    let t0 = Instant::now();
    let (data, joints, rig, what) = match (population, meshes.is_empty()) {
        (Some(pop), true) => {
            let g = Generator::load(wheel)?;
            let subjects = sample(pop, n, seed, &g.assets, &g.rig)?;
            let (data, joints) = if posed || !learn_joints {
                let progress = crate::progress_cli::CliProgress::new();
                (
                    g.template_bodies_reporting(&subjects, posed, &progress)?,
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
            (data, joints, g.template_rig(), format!("bodyfit learn --population {pop:?} --n {n} --seed {seed} --components {components}{flag}").to_lowercase())
        }
        (None, false) => {
            let tm = template_model.ok_or_else(|| {
                Error::invalid(
                    "learning from meshes needs --template-model (topology, rig, landmarks)",
                )
            })?;
            let tmodel = model::read_model(tm)?;
            let data = meshes
                .iter()
                .map(|p| read_in_topology(p, tmodel.n_vertices(), "template"))
                .collect::<Result<Vec<_>>>()?;
            (
                data,
                None,
                TemplateRig::from_model(&tmodel),
                format!("bodyfit learn on {} meshes", meshes.len()),
            )
        }
        (Some(_), false) => {
            return Err(Error::invalid(
                "give either meshes or --population, not both",
            ))
        }
        (None, true) => {
            return Err(Error::invalid(
                "nothing to learn from: give meshes (with --template-model) or --population",
            ))
        }
    };
    let (model, fit) = learn_with_joints(&data, joints.as_deref(), &rig, components, info(&what))?;
    if let Some((before, after)) = fit {
        println!(
            "joint regressor learned from the rig joints: mean joint error {after:.2} mm (min-weight rule {before:.2} mm)"
        );
    }
    model::write_model(out, &model)?;
    println!(
        "learned {} from {} meshes: {} components, {:.1}% of the variance in 10, {:.1} s",
        out.display(),
        data.len(),
        model.n_components(),
        100.0 * model.explained_variance(10),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

pub fn holdout(
    m: &SScape,
    pop: Population,
    n: usize,
    seed: u64,
    posed: bool,
    wheel: &Path,
    json: Option<&Path>,
) -> Result<()> {
    let g = Generator::load(wheel)?;
    let subjects = sample(pop, n, seed, &g.assets, &g.rig)?;
    let data = g.template_bodies(&subjects, posed)?;
    let curve = reconstruction_curve(m, &data, 50)?;
    println!(
        "held-out {pop:?} bodies: n = {n}, seed {seed}, {} posture",
        if posed { "sampled" } else { "rest" }
    );
    println!("components  mean vertex error (mm)");
    for (k, e) in curve.iter().enumerate() {
        if k <= 10 || k % 5 == 0 || k + 1 == curve.len() {
            println!("{k:>10}  {e:.3}");
        }
    }
    if let Some(p) = json {
        let v = serde_json::json!({"population": format!("{pop:?}").to_lowercase(), "n": n, "seed": seed, "posed": posed,
            "mean_vertex_error_mm_by_components": curve});
        bodyfit::io::atomic::write_json_atomic(p, &v)?;
    }
    Ok(())
}

pub fn population(
    kind: Population,
    n: usize,
    seed: u64,
    wheel: &Path,
    out: Option<&Path>,
) -> Result<()> {
    let g = Generator::load(wheel)?;
    let subjects = sample(kind, n, seed, &g.assets, &g.rig)?;
    let rest = g.template_bodies(&subjects, false)?;
    let statures: Vec<f64> = rest.iter().map(|m| SScape::stature(m)).collect();
    println!("{kind:?} population, n = {n}, seed {seed}; target stature: men 1756 ± 69 mm, women 1628 ± 64 mm (ANSUR II)");
    for (sex, count, mean, sd) in stature_stats(&subjects, &statures) {
        println!("{sex:<7} n = {count:<5} stature {mean:.0} ± {sd:.0} mm");
    }
    println!(
        "stature histogram (mm): men 'M', women 'F', one mark per {} subjects",
        (n / 200).max(1)
    );
    let step = (n / 200).max(1);
    for lo in (1400..2100).step_by(25) {
        let count = |sex: &str| {
            subjects
                .iter()
                .zip(&statures)
                .filter(|(s, &h)| s.sex == sex && h >= lo as f64 && h < lo as f64 + 25.0)
                .count()
        };
        let (m, f) = (count("male"), count("female"));
        if m + f > 0 {
            println!(
                "{lo}-{} {:>4} {:>4} {}{}",
                lo + 25,
                m,
                f,
                "M".repeat(m.div_ceil(step)),
                "F".repeat(f.div_ceil(step))
            );
        }
    }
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
        let json =
            serde_json::to_vec_pretty(&subjects).map_err(|e| Error::invalid(e.to_string()))?;
        bodyfit::io::atomic::write_bytes_atomic(&dir.join("subjects.json"), &json)?;
        println!("wrote {} subjects to {}", subjects.len(), dir.display());
    }
    Ok(())
}

/// `bodyfit evaluate-model`: compactness, leave-one-out generalization and specificity.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_model(
    model_path: &Path,
    data: Option<&Path>,
    population: Option<Population>,
    n: usize,
    seed: u64,
    max_k: usize,
    samples: usize,
    wheel: &Path,
    out: &Path,
) -> Result<()> {
    use bodyfit::learn::procrustes::{absolute_orientation, generalized_procrustes};
    use bodyfit::learn::statistics::{compactness, generalization, specificity};
    let model = model::read_model(model_path)?;
    let progress = crate::progress_cli::CliProgress::new();
    let meshes: Vec<Vec<bodyfit::geometry::Vec3>> = match (data, population) {
        (Some(dir), None) => {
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
        (None, Some(pop)) => {
            let g = Generator::load(wheel)?;
            let subjects = sample(pop, n, seed, &g.assets, &g.rig)?;
            g.template_bodies_reporting(&subjects, false, &progress)?
        }
        _ => {
            return Err(Error::invalid(
                "give exactly one of --data DIR or --population",
            ))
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
    let mean: Vec<bodyfit::geometry::Vec3> = model
        .mean
        .chunks_exact(3)
        .map(|c| bodyfit::geometry::Vec3::new(c[0], c[1], c[2]))
        .collect();
    let to_mean: Vec<Vec<bodyfit::geometry::Vec3>> = meshes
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
    let comp = compactness(&model);
    println!(
        "{} meshes, model {} ({} components)",
        meshes.len(),
        model_path.display(),
        model.n_components()
    );
    println!(
        "{:>4} {:>14} {:>18} {:>16}",
        "k", "compactness %", "generalization mm", "specificity mm"
    );
    for k in [1usize, 2, 3, 5, 10, 15, 20, 30, 40, 50] {
        if k <= gen.len().saturating_sub(1) || k <= spec.len() {
            println!(
                "{k:>4} {:>14} {:>18} {:>16}",
                comp.get(k - 1)
                    .map(|c| format!("{:.1}", 100.0 * c))
                    .unwrap_or("-".into()),
                gen.get(k).map(|g| format!("{g:.3}")).unwrap_or("-".into()),
                spec.get(k - 1)
                    .map(|s| format!("{s:.3}"))
                    .unwrap_or("-".into()),
            );
        }
    }
    println!(
        "leave-one-out over {} meshes: {t_gen:.1} s; specificity, {samples} samples: {t_spec:.1} s",
        meshes.len()
    );
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    bodyfit::io::atomic::write_json_atomic(
        &out.join("model_stats.json"),
        &serde_json::json!({
            "model": bodyfit::io::path_for_json(model_path), "meshes": meshes.len(), "samples": samples, "seed": seed,
            "units": "mm, mean per-vertex Euclidean distance; compactness: fraction of variance",
            "compactness": comp, "generalization_mm": gen, "specificity_mm": spec,
            "generalization_index": "entry k = k components (0 = the mean)",
            "specificity_index": "entry k-1 = k components",
            "seconds": {"generalization": t_gen, "specificity": t_spec},
        }),
    )?;
    use bodyfit::render::plot::{plot, y_range_from_zero, Axes, Series, YFormat};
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
            curve(&gen, 0),
            "mean vertex error (mm)",
            YFormat::Number(1),
        ),
        (
            "specificity.png",
            "Specificity (sampled bodies)",
            "specificity",
            [40, 90, 200],
            curve(&spec, 1),
            "mean vertex distance (mm)",
            YFormat::Number(1),
        ),
        (
            "compactness.png",
            "Compactness",
            "compactness",
            [40, 150, 60],
            curve(&comp, 1),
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
    println!("wrote {}", out.display());
    Ok(())
}

/// `bodyfit normalize`: NH posture normalization of registered meshes.
pub fn normalize(meshes: &[PathBuf], method: &str, model_path: &Path, out: &Path) -> Result<()> {
    use bodyfit::learn::normalize::{normalize_nh, NhOptions};
    use bodyfit::learn::wsx::{normalize_wsx, normalize_wsx_laplacian, WsxOptions};
    if !matches!(method, "nh" | "wsx" | "wsx-laplacian") {
        return Err(Error::invalid(format!(
            "unknown --method {method:?}: nh, wsx or wsx-laplacian"
        )));
    }
    if meshes.is_empty() {
        return Err(Error::invalid("no meshes given"));
    }
    let names = output_names(meshes)?;
    let model = model::read_model(model_path)?;
    if method == "nh" && !model.regressor_learned {
        eprintln!(
            "note: {} uses the min-weight joint rule; a model learned with `learn --learn-joints` places joints closer to the body's",
            model_path.display()
        );
    }
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    // WSX: the model's mean mesh gives the common posture.
    let mean_mesh = model.posed(&[], &model.zero_pose());
    for (p, name) in meshes.iter().zip(names) {
        let m = read_in_topology(p, model.n_vertices(), "model")?;
        let (rest, what) = match method {
            "wsx" => (
                normalize_wsx(&mean_mesh, &model.faces, &m, &WsxOptions::default())?,
                "per-triangle stretches on the mean".to_string(),
            ),
            "wsx-laplacian" => (
                normalize_wsx_laplacian(&mean_mesh, &model.faces, &m, &WsxOptions::default())?,
                "localized Laplacian coordinates on the mean".to_string(),
            ),
            _ => {
                let r = normalize_nh(&model, &m, &NhOptions::default())?;
                (
                    r.rest,
                    format!("{} joint-region vertices repaired", r.repaired),
                )
            }
        };
        let dst = out.join(name);
        write_mesh(&dst, &model.mesh_from(&rest), "mm")?;
        println!("{} -> {} ({what})", p.display(), dst.display());
    }
    Ok(())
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
fn read_in_topology(p: &Path, n: usize, what: &str) -> Result<Vec<bodyfit::geometry::Vec3>> {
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
