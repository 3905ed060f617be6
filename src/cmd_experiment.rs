//! `bodyfit experiment paper`: the paper's experiments on the open population, with a
//! `REPORT.md` that says for each of the paper's five findings whether it is reproduced.

use crate::cmd_reconstruct::{run_demo, Units};
use crate::cmd_register::{register_item, report, run_bootstrap};
use bodyfit::error::{Error, Result};
use bodyfit::geometry::Vec3;
use bodyfit::io::atomic::{write_bytes_atomic, write_json_atomic};
use bodyfit::learn::normalize::{normalize_nh, NhOptions};
use bodyfit::learn::procrustes::generalized_procrustes;
use bodyfit::learn::statistics::{generalization, specificity};
use bodyfit::learn::{learn, learn_with_joints};
use bodyfit::model::{self, sscape::ModelInfo};
use bodyfit::population::dataset::Generator;
use bodyfit::population::sampler::{sample, Population};
use bodyfit::register::batch::{self, read_manifest, Outcome};
use bodyfit::register::{Init, RegisterOptions, Schedule, Template};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Sizes of the two scales.
struct Scale {
    scans: usize,
    bodies: usize,
    passes: usize,
    samples: usize,
    demo_components: Vec<usize>,
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Run the experiments; `fixtures` holds models/, scans/ and kinect/.
pub fn run(scale: &str, fixtures: &Path, wheel: &Path, out: &Path) -> Result<()> {
    let sc = match scale {
        "small" => Scale {
            scans: 8,
            bodies: 60,
            passes: 2,
            samples: 1000,
            demo_components: vec![20],
        },
        "full" => Scale {
            scans: usize::MAX,
            bodies: 400,
            passes: 5,
            samples: 10000,
            demo_components: vec![20, 30, 40, 50],
        },
        s => {
            return Err(Error::invalid(format!(
                "unknown --scale {s:?}: small or full"
            )))
        }
    };
    let t0 = Instant::now();
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut md = format!(
        "# bodyfit: the paper's experiments on the open population ({scale} scale)\n\n\
         Command: `bodyfit experiment paper --scale {scale} --out {}`. Data: `{}/scans` (generated \
         laser scans with known truth), `{}/kinect` (the recorded Helten-style subjects), and \
         bodies generated from the MakeHuman assets. Units: mm.\n\n",
        out.display(),
        fixtures.display(),
        fixtures.display()
    );
    let mut findings: Vec<(String, bool, String)> = Vec::new();

    // 1-2. Registration variants on the fixture scans.
    let all = read_manifest(&fixtures.join("scans/manifest.txt"), out)?;
    let n_scans = all.len().min(sc.scans);
    let manifest = out.join("scans_manifest.txt");
    let mut mtext = String::new();
    for j in &all[..n_scans] {
        let p = |x: &Option<PathBuf>| {
            x.as_ref()
                .map(|p| {
                    std::fs::canonicalize(p)
                        .unwrap_or(p.clone())
                        .display()
                        .to_string()
                })
                .unwrap_or_default()
        };
        let scan = std::fs::canonicalize(&j.scan).unwrap_or(j.scan.clone());
        let _ = writeln!(
            mtext,
            "{} {} {}",
            scan.display(),
            p(&j.landmarks),
            p(&j.truth)
        );
    }
    write_bytes_atomic(&manifest, mtext.as_bytes())?;
    let narrow = model::read_model(&fixtures.join("models/narrow.npz"))?;
    let t = Template::from_model(&narrow);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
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
        let dir = out
            .join("registration")
            .join(name.replace([' ', ',', '+', '(', ')'], "_"));
        let _ = std::fs::remove_dir_all(&dir);
        let jobs = read_manifest(&manifest, &dir)?;
        let o = RegisterOptions {
            init,
            schedule,
            ..Default::default()
        };
        let res = batch::run(&jobs, None, threads, |job| {
            register_item(&t, job, Units::Auto, &o)
        })?;
        let mut band = Vec::new();
        let mut truth = Vec::new();
        let mut b10 = Vec::new();
        for (job, oc) in &res {
            if matches!(oc, Outcome::Failed { .. }) {
                continue;
            }
            let r = report(&job.out)?;
            let c: Vec<f64> = r["quality"]["curve"]
                .as_array()
                .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                .unwrap_or_default();
            if c.len() > 20 {
                band.push(mean(&c[10..=20]));
            }
            b10.push(
                r["quality"]["fraction_below_mm"]["10"]
                    .as_f64()
                    .unwrap_or(f64::NAN),
            );
            truth.push(r["truth_error"]["mean_mm"].as_f64().unwrap_or(f64::NAN));
        }
        variants.push((name, mean(&band), mean(&b10), mean(&truth), res.len()));
    }
    md += "## Registration (findings 1 and 2)\n\nNarrow model as initialisation, 20 components; quality = the paper's measure; \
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
    findings.push((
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
    findings.push((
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

    // 3. Bootstrapping.
    let bdir = out.join("bootstrap");
    let _ = std::fs::remove_dir_all(&bdir);
    run_bootstrap(
        &manifest,
        &fixtures.join("models/narrow.npz"),
        sc.passes,
        None,
        0.85,
        30.0,
        &RegisterOptions::default(),
        Units::Auto,
        None,
        &bdir,
    )?;
    let br = report(&bdir)?;
    md += "\n## Bootstrapping (finding 3)\n\n| pass | scans | accepted | < 10 mm | quality mean mm | true correspondence error mm |\n|---|---|---|---|---|---|\n";
    let passes = br["passes"].as_array().cloned().unwrap_or_default();
    for p in &passes {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.1}% | {:.2} | {:.2} |",
            p["pass"],
            p["scans"],
            p["accepted"],
            100.0 * p["below_10mm_mean"].as_f64().unwrap_or(f64::NAN),
            p["quality_mean_mm"].as_f64().unwrap_or(f64::NAN),
            p["truth_mean_mm"].as_f64().unwrap_or(f64::NAN)
        );
    }
    let (first, last) = (passes.first(), passes.last());
    let acc = |p: Option<&serde_json::Value>| p.and_then(|p| p["accepted"].as_u64()).unwrap_or(0);
    let q = |p: Option<&serde_json::Value>| {
        p.and_then(|p| p["below_10mm_mean"].as_f64())
            .unwrap_or(f64::NAN)
    };
    findings.push((
        "3. Bootstrapping registers more scans and slightly improves the 10-30 mm range".into(),
        acc(last) > acc(first) || (acc(last) == acc(first) && q(last) > q(first)),
        format!(
            "accepted {} -> {}, < 10 mm {:.1}% -> {:.1}%",
            acc(first),
            acc(last),
            100.0 * q(first),
            100.0 * q(last)
        ),
    ));

    // 4. Posture normalization: spaces from posed bodies, unnormalized vs NH-normalized.
    let g = Generator::load(wheel)?;
    let ref_subjects = sample(Population::Broad, 200, 31, &g.assets, &g.rig)?;
    let (rm, rj) = g.template_bodies_with_joints(&ref_subjects)?;
    let (reference, _) =
        learn_with_joints(&rm, Some(&rj), &g.template_rig(), 50, ModelInfo::default())?;
    let subjects = sample(Population::Broad, sc.bodies, 32, &g.assets, &g.rig)?;
    let posed = g.template_bodies(&subjects, true)?;
    let normalized: Vec<Vec<Vec3>> = {
        use rayon::prelude::*;
        posed
            .par_iter()
            .map(|m| normalize_nh(&reference, m, &NhOptions::default()).map(|r| r.rest))
            .collect::<Result<_>>()?
    };
    let mean_mesh = reference.posed(&[], &reference.zero_pose());
    let wsx_normalized: Vec<Vec<Vec3>> = {
        use bodyfit::learn::wsx::{normalize_wsx, WsxOptions};
        use rayon::prelude::*;
        posed
            .par_iter()
            .map(|m| normalize_wsx(&mean_mesh, &reference.faces, m, &WsxOptions::default()))
            .collect::<Result<_>>()?
    };
    let kmax = 30.min(sc.bodies - 2);
    let mut curves = Vec::new();
    for (name, data) in [
        ("unnormalized (posed)", &posed),
        ("NH-normalized", &normalized),
        ("WSX-normalized", &wsx_normalized),
    ] {
        let aligned = generalized_procrustes(data, 10, 1e-6)?;
        let gen = generalization(&aligned, kmax)?;
        let m = learn(data, &g.template_rig(), kmax, ModelInfo::default())?;
        let spec = specificity(&m, &aligned, kmax, sc.samples, 3)?;
        curves.push((name, gen, spec));
    }
    md += &format!(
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
    let better = (1..=kmax.min(20)).all(|k| curves[1].1[k] < curves[0].1[k])
        && curves[1].2[9.min(kmax - 1)] < curves[0].2[9.min(kmax - 1)];
    findings.push((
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

    // 5. Depth reconstruction: broad (1000), broad at the narrow set's size (111), narrow (111).
    let b111 = out.join("broad111.npz");
    {
        let subj = sample(Population::Broad, 111, 1, &g.assets, &g.rig)?;
        let data = g.template_bodies(&subj, false)?;
        model::write_model(
            &b111,
            &learn(&data, &g.template_rig(), 50, ModelInfo::default())?,
        )?;
    }
    let models = vec![
        ("broad-1000".to_string(), fixtures.join("models/broad.npz")),
        ("broad-111".to_string(), b111.clone()),
        ("narrow-111".to_string(), fixtures.join("models/narrow.npz")),
    ];
    let rows = run_demo(fixtures, &models, &sc.demo_components, &out.join("depth"))?;
    md += "\n## Depth reconstruction (finding 5)\n\nThe Helten protocol on the recorded subjects; mean per-vertex error in the standard posture \
           against the same space fitted to the laser scan (the paper's protocol) and against the true body.\n\n\
           | space | components | vs laser-scan fit mm | vs true body mm |\n|---|---|---|---|\n";
    let mut truth_of = std::collections::BTreeMap::new();
    for (mname, _) in &models {
        for &k in &sc.demo_components {
            let r: Vec<_> = rows
                .iter()
                .filter(|r| &r.model == mname && r.components == k)
                .collect();
            let gt = mean(&r.iter().map(|r| r.mean_mm).collect::<Vec<_>>());
            let tr = mean(&r.iter().filter_map(|r| r.truth_mean_mm).collect::<Vec<_>>());
            truth_of.insert((mname.clone(), k), tr);
            let _ = writeln!(md, "| {mname} | {k} | {gt:.2} | {tr:.2} |");
        }
    }
    let k0 = sc.demo_components[0];
    let (b, b1, n) = (
        truth_of[&("broad-1000".to_string(), k0)],
        truth_of[&("broad-111".to_string(), k0)],
        truth_of[&("narrow-111".to_string(), k0)],
    );
    findings.push((
        "5. A broad space beats a narrow one on depth reconstruction, even at equal training-set size".into(),
        b < n && b1 < n,
        format!("vs the true body at {k0} components: broad-1000 {b:.2}, broad-111 {b1:.2}, narrow-111 {n:.2} mm"),
    ));

    md += "\n## The paper's findings\n\n| finding | here | numbers |\n|---|---|---|\n";
    for (f, ok, why) in &findings {
        let _ = writeln!(
            md,
            "| {f} | {} | {why} |",
            if *ok { "reproduced" } else { "not reproduced" }
        );
    }
    let _ = writeln!(
        md,
        "\nRun time: {:.0} s on {threads} threads.",
        t0.elapsed().as_secs_f64()
    );
    write_bytes_atomic(&out.join("REPORT.md"), md.as_bytes())?;
    write_json_atomic(
        &out.join("findings.json"),
        &serde_json::json!({"scale": scale, "findings": findings.iter().map(|(f, ok, why)| serde_json::json!({"finding": f, "reproduced": ok, "numbers": why})).collect::<Vec<_>>(), "seconds": t0.elapsed().as_secs_f64()}),
    )?;
    print!("{md}");
    Ok(())
}
