//! ANSUR II in the project: the committed table, measurements by the survey's definitions,
//! the solve of MakeHuman parameters for real people, and the population made from them
//! (needs the anny wheel: `bash scripts/fetch_anny.sh`, which `scripts/test.sh` runs first).

use bodyfit::makehuman::wheel::default_wheel_path;
use bodyfit::measure::{measure, measure_ansur, Topology, BODY_DENSITY_KG_PER_L};
use bodyfit::model::read_model;
use bodyfit::ops::ansur::{compare, Bodies};
use bodyfit::population::ansur::{AnsurTable, Sex};
use bodyfit::population::calibrate::{
    builtin_solved, gzip_deterministic, parse_solved, solved_csv, SolveOptions, Solver,
    TemplateTargets,
};
use bodyfit::population::dataset::Generator;
use bodyfit::population::sampler::{ansur_rows, sample, Population};
use std::path::Path;
use std::sync::OnceLock;

fn gen() -> &'static Generator {
    static G: OnceLock<Generator> = OnceLock::new();
    G.get_or_init(|| {
        Generator::load(&default_wheel_path())
            .unwrap_or_else(|e| panic!("{e}\n(run `bash scripts/fetch_anny.sh` first)"))
    })
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64;
    (m, var.sqrt())
}

#[test]
fn the_committed_table_is_the_survey() {
    let t = AnsurTable::builtin();
    assert_eq!(t.of_sex(Sex::Male).count(), 4082);
    assert_eq!(t.of_sex(Sex::Female).count(), 1986);
    // The figures of ../shared/data/ANSUR.md (computed from the survey's files).
    for (sex, col, mean, sd) in [
        (Sex::Male, "stature", 1756.0, 69.0),
        (Sex::Female, "stature", 1628.0, 64.0),
        (Sex::Male, "mass_kg", 85.5, 14.2),
        (Sex::Female, "mass_kg", 67.8, 11.0),
        (Sex::Male, "chestcircumference", 1059.0, 87.0),
        (Sex::Female, "waistcircumference", 861.0, 100.0),
        (Sex::Male, "crotchheight", 846.0, 46.0),
    ] {
        let (m, s) = mean_sd(&t.values(col, Some(sex)).unwrap());
        assert!(
            (m - mean).abs() < 0.6 && (s - sd).abs() < 0.6,
            "{col} {m} ± {s}"
        );
    }
    assert!(t.column("no such column").is_err());
}

#[test]
fn template_bodies_from_the_targets_are_the_generated_bodies() {
    let g = gen();
    let tt = TemplateTargets::new(&g.assets, &g.template);
    let rows = builtin_solved();
    for r in [&rows[0], &rows[rows.len() - 1]] {
        let (ph, locals) = r.parameters(&g.assets).unwrap();
        let body = bodyfit::makehuman::body::generate(&g.assets, &g.rig, &ph, &locals).unwrap();
        let want = g.template.restrict(&body.positions);
        let got = tt.body(&g.assets, &ph, &locals);
        // The same vertices, less the generator's move onto the floor (z only).
        let dz = want[0].z - got[0].z;
        let worst = want
            .iter()
            .zip(&got)
            .map(|(a, b)| (a - b - bodyfit::geometry::Vec3::new(0.0, 0.0, dz)).norm())
            .fold(0.0, f64::max);
        assert!(worst < 1e-6, "{} mm", worst);
    }
}

#[test]
fn measures_by_the_survey_s_definitions() {
    let model = read_model(Path::new("builtin:broad")).unwrap();
    let top = Topology::of(&model);
    let navel = top.omphalion.expect("the broad model's mean has a navel");
    let mean: Vec<_> = model
        .mean
        .chunks_exact(3)
        .map(|c| bodyfit::geometry::Vec3::new(c[0], c[1], c[2]))
        .collect();
    let base = measure(&top, &mean).unwrap();
    let a = measure_ansur(&top, &mean, &base).unwrap();
    // The navel lies on the front midline, between the 10th ribs and 80 mm below the crest
    // (ANSUR: 5 mm below it in men, 16 in women).
    let p = mean[navel as usize];
    assert!(p.x.abs() < 15.0, "{p:?}");
    assert!(a.waistheightomphalion < a.tenthribheight, "{a:?}");
    assert!(
        a.waistheightomphalion > a.iliocristaleheight - 80.0,
        "{a:?}"
    );
    // The torso at the navel is at least the natural waist (the smallest girth above it).
    assert!(a.waistcircumference >= base.measurements.waist_girth_mm - 1e-9);
    assert!((a.mass_kg - BODY_DENSITY_KG_PER_L * a.volume_l).abs() < 1e-9);
    assert!((a.bmi - a.mass_kg / (a.stature / 1000.0).powi(2)).abs() < 1e-9);
    // The model's mean is an adult: 50-90 L, heights in their order.
    assert!((50.0..90.0).contains(&a.volume_l), "{}", a.volume_l);
    assert!(a.stature > a.cervicaleheight && a.cervicaleheight > a.acromialheight - 40.0);
    assert!(a.iliocristaleheight > a.trochanterionheight);
    assert!(a.trochanterionheight > a.crotchheight && a.crotchheight > a.kneeheightmidpatella);
}

#[test]
fn a_surveyed_person_is_solved_to_their_measurements() {
    let g = gen();
    let model = read_model(Path::new("builtin:broad")).unwrap();
    let solver = Solver::new(&g.assets, &g.template, Topology::of(&model)).unwrap();
    let table = AnsurTable::builtin();
    // The first man and the first woman of the survey.
    for sex in [Sex::Male, Sex::Female] {
        let person = table.of_sex(sex).next().unwrap();
        // 30 iterations, as `ansur solve --iterations 30` made the committed people (at the
        // default 12 the first woman's buttock girth stops 15 mm short).
        let s = solver
            .solve(&table, person, &SolveOptions { iterations: 30 })
            .unwrap();
        let col = |c: &str| {
            let (_, want, got) = s.columns.iter().find(|x| x.0 == c).unwrap();
            (*got - *want, *want)
        };
        let (dm, m) = col("mass_kg");
        assert!(dm.abs() < 0.02 * m, "{sex:?} mass {dm} kg of {m}");
        for (c, bound) in [
            ("stature", 3.0),
            ("chestcircumference", 10.0),
            ("buttockcircumference", 10.0),
            ("thighcircumference", 10.0),
            ("crotchheight", 10.0),
        ] {
            assert!(col(c).0.abs() < bound, "{sex:?} {c}: {:?}", col(c));
        }
    }
}

#[test]
fn the_solved_population_regenerates_byte_for_byte() {
    let rows = builtin_solved();
    let text = solved_csv(&rows);
    assert_eq!(parse_solved(Path::new("x"), &text).unwrap(), rows);
    let committed =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/ansur/solved.csv.gz"))
            .unwrap();
    assert_eq!(gzip_deterministic(&text), committed);
    // Every third surveyed person, every one of them solved, in table order.
    let table = AnsurTable::builtin();
    let ids: Vec<&str> = table
        .people
        .iter()
        .step_by(3)
        .map(|p| p.id.as_str())
        .collect();
    let solved: Vec<&str> = rows.iter().map(|r| r.id.as_str()).collect();
    assert_eq!(solved, ids);
    // The held-out fifth shares nobody with the training people.
    let train = ansur_rows(Population::Ansur);
    let held = ansur_rows(Population::AnsurHeldOut);
    assert_eq!(train.len() + held.len(), rows.len());
    assert!(held.iter().all(|h| train.iter().all(|t| t.id != h.id)));
    let narrow = ansur_rows(Population::AnsurNarrow);
    assert!(narrow.iter().all(|r| (20.0..=30.0).contains(&r.age_years)));
    assert!(narrow.len() > 100, "{}", narrow.len());
}

#[test]
fn the_ansur_population_measures_like_real_adults() {
    let g = gen();
    let model = read_model(Path::new("builtin:broad")).unwrap();
    let bodies = Bodies::Population {
        g,
        kind: Population::Ansur,
        n: 200,
        seed: 3,
    };
    let table = AnsurTable::builtin();
    let r = compare(&model, &bodies, "test", &table, &bodyfit::progress::Quiet).unwrap();
    for grp in &r.groups {
        let col = |c: &str| grp.columns.iter().find(|x| x.column == c).unwrap();
        for c in [
            "mass_kg",
            "chestcircumference",
            "waistcircumference",
            "buttockcircumference",
            "stature",
        ] {
            let x = col(c);
            assert!(x.mean_diff_pct.abs() < 3.0, "{}: {c} {x:?}", grp.group);
            assert!(
                (0.75..1.3).contains(&x.sd_ratio),
                "{}: {c} {x:?}",
                grp.group
            );
        }
        // Chest with waist, men / women / both: 0.86 / 0.83 / 0.86 measured on 1,000 and
        // 0.89 / 0.71 / 0.82 on these 200 (ANSUR 0.89 / 0.84 / 0.87; the broad population's
        // 0.47 / 0.34 / 0.53).
        let cw = &grp.correlations[0];
        let bound = if grp.group.starts_with("both") {
            0.75
        } else {
            0.6
        };
        assert!(cw.r > bound, "{}: {cw:?}", grp.group);
    }
    // The same subjects twice: the population is the committed people, not a draw.
    let a = sample(Population::Ansur, 6, 3, &g.assets, &g.rig).unwrap();
    let b = sample(Population::Ansur, 6, 3, &g.assets, &g.rig).unwrap();
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    assert!(sample(Population::Ansur, 100_000, 3, &g.assets, &g.rig).is_err());
}

#[test]
fn a_smooth_displacement_moves_the_body_along_its_normals_by_millimetres_to_centimetres() {
    let g = gen();
    let s = &sample(Population::AnsurHeldOut, 1, 1, &g.assets, &g.rig).unwrap()[0];
    let body = s.body(&g.assets, &g.rig).unwrap();
    let mut moved = body.clone();
    bodyfit::population::capture::displace_smoothly(&mut moved, &g.assets.body_faces, 10.0, 7);
    let d: Vec<f64> = body
        .positions
        .iter()
        .zip(&moved.positions)
        .map(|(a, b)| (a - b).norm())
        .collect();
    let (mean, _) = mean_sd(&d);
    let max = d.iter().cloned().fold(0.0, f64::max);
    assert!(
        mean > 1.0 && mean < 20.0 && max > 5.0 && max < 80.0,
        "{mean} {max}"
    );
    // Smooth: along any edge the displacement changes by a small part of the edge's length.
    for f in &g.assets.body_faces {
        for (a, b) in [(f[0], f[1]), (f[1], f[2])] {
            let (a, b) = (a as usize, b as usize);
            let edge = (body.positions[a] - body.positions[b]).norm();
            assert!((d[a] - d[b]).abs() <= 0.5 * edge + 0.05, "{a} {b}");
        }
    }
    // The same seed, the same body; the joints stay.
    let mut again = body.clone();
    bodyfit::population::capture::displace_smoothly(&mut again, &g.assets.body_faces, 10.0, 7);
    assert_eq!(again.positions, moved.positions);
    assert_eq!(moved.joints, body.joints);
}
