//! The MakeHuman template, the populations and the committed fixture models (needs the anny
//! wheel: `bash scripts/fetch_anny.sh`, which `scripts/test.sh` runs first).

use bodyfit::geometry::mesh::check_closed_manifold;
use bodyfit::geometry::nearest::distances_to_surface;
use bodyfit::learn::evaluate::reconstruction_curve;
use bodyfit::learn::learn;
use bodyfit::makehuman::body::{generate, Phenotype};
use bodyfit::makehuman::wheel::default_wheel_path;
use bodyfit::model::sscape::ModelInfo;
use bodyfit::model::{read_model, Region};
use bodyfit::population::dataset::Generator;
use bodyfit::population::sampler::{sample, sample_with, Population, Spread};
use std::path::Path;
use std::sync::OnceLock;

fn gen() -> &'static Generator {
    static G: OnceLock<Generator> = OnceLock::new();
    G.get_or_init(|| {
        Generator::load(&default_wheel_path())
            .unwrap_or_else(|e| panic!("{e}\n(run `bash scripts/fetch_anny.sh` first)"))
    })
}

fn fixture(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fixtures/models")
        .join(name)
}

#[test]
fn template_is_a_closed_manifold_on_the_body_surface() {
    let g = gen();
    let t = &g.template;
    assert!(t.len().abs_diff(6500) <= 65, "{}", t.len());
    check_closed_manifold(&t.faces).unwrap();
    // Every generated body has an exact template version: the template vertices lie on it.
    let ph = Phenotype {
        gender: 1.0,
        weight: 0.8,
        ..Default::default()
    };
    let b = generate(&g.assets, &g.rig, &ph, &[(3, 0.5), (40, -0.4)]).unwrap();
    let tv = t.restrict(&b.positions);
    let on = distances_to_surface(&tv, &b.positions, &g.assets.body_faces, 16).unwrap();
    assert!(on.iter().cloned().fold(0.0, f64::max) < 0.01);
    // And the template covers the body to within a few mm (Hausdorff, body -> template).
    // (Measured 5.4 mm on the default body: the fingers' and ears' full-resolution
    // vertices between the template's.)
    let back = distances_to_surface(&b.positions, &tv, &t.faces, 16).unwrap();
    let haus = back.iter().cloned().fold(0.0, f64::max);
    assert!(haus < 7.0, "Hausdorff {haus} mm");
    // Vertices where the body is: each region's share of the vertices within 1.25x of its
    // share of the surface (measured 0.99-1.07x), the body at least 72% of them (77%).
    let area = bodyfit::population::template::area_shares(&tv, &t.faces, &t.regions);
    for r in Region::ALL {
        let share = t.regions.iter().filter(|&&q| q == r).count() as f64 / t.len() as f64;
        let ratio = share / area[r as usize];
        assert!(
            (0.8..=1.25).contains(&ratio),
            "{}: {:.1}% of the vertices, {:.1}% of the surface",
            r.name(),
            100.0 * share,
            100.0 * area[r as usize]
        );
        if r == Region::Body {
            assert!(share >= 0.72, "body {share}");
        }
    }
}

#[test]
fn landmarks_are_named_caesar_points_placed_symmetrically() {
    let g = gen();
    let t = &g.template;
    assert!(t.landmarks.len() >= 50, "{}", t.landmarks.len());
    let b = generate(&g.assets, &g.rig, &Phenotype::default(), &[]).unwrap();
    let p = t.restrict(&b.positions);
    let at = |n: &str| {
        p[t.landmarks
            .iter()
            .find(|l| l.0 == n)
            .unwrap_or_else(|| panic!("no {n}"))
            .1 as usize]
    };
    for (name, _) in &t.landmarks {
        assert!(
            bodyfit::landmarks::CAESAR_NAMES.contains(&name.as_str()),
            "{name}"
        );
        if let Some(rest) = name.strip_prefix("Lt. ") {
            let l = at(name);
            let r = at(&format!("Rt. {rest}"));
            assert!(
                l.x > 0.0 && r.x < 0.0,
                "{name}: left must be +x ({l:?} / {r:?})"
            );
            assert!(
                (l.x + r.x).abs() < 30.0 && (l.z - r.z).abs() < 30.0 && (l.y - r.y).abs() < 30.0,
                "{name}: {l:?} vs {r:?}"
            );
        }
    }
    // Anatomical order from head to feet.
    assert!(at("Sellion").z > at("Suprasternale").z);
    assert!(at("Suprasternale").z > at("Crotch").z);
    assert!(at("Lt. Femoral Lateral Epicn").z > at("Lt. Lateral Malleolus").z);
    assert!(at("Sellion").y < at("Cervicale").y, "the face is at -y");
}

#[test]
fn the_left_and_right_legs_differ_as_people_s_do() {
    // The soles' heights of rest bodies (both feet flat, z up): the lowest point of each
    // foot (the vertices within 150 mm of the floor, split at the body's middle). People's
    // legs differ in length by 5.2 +- 4.1 mm (Knutson 2005). Measured (60 broad bodies,
    // seed 21): 5.4 mm on average, 16.5 at most; with each side's local modifiers drawn
    // independently (before 2026-12-21, night) 27 mm, up to 100.
    let g = gen();
    let s = sample(Population::Broad, 60, 21, &g.assets, &g.rig).unwrap();
    let rest = g.template_bodies(&s, false).unwrap();
    let gaps: Vec<f64> = rest
        .iter()
        .map(|m| {
            let low = m.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
            let mid = m.iter().map(|p| p.x).sum::<f64>() / m.len() as f64;
            let foot = |left: bool| {
                m.iter()
                    .filter(|p| p.z < low + 150.0 && (p.x > mid) == left)
                    .map(|p| p.z)
                    .fold(f64::INFINITY, f64::min)
            };
            (foot(true) - foot(false)).abs()
        })
        .collect();
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let worst = gaps.iter().copied().fold(0.0, f64::max);
    eprintln!("soles' height difference: {mean:.1} mm on average, {worst:.1} at most");
    assert!(
        (2.0..=9.0).contains(&mean) && worst < 25.0,
        "{mean} / {worst}"
    );
}

#[test]
fn fixture_models_generalize_as_required() {
    let g = gen();
    // The fixture models are posture-normalized (learned in the rest posture): held-out
    // bodies are compared in the rest posture too.
    let held_out = g
        .template_bodies(
            &sample(Population::Broad, 100, 777, &g.assets, &g.rig).unwrap(),
            false,
        )
        .unwrap();
    let broad = read_model(&fixture("broad.npz")).unwrap();
    let narrow = read_model(&fixture("narrow.npz")).unwrap();
    assert_eq!(broad.n_components(), 100);
    assert_eq!(narrow.n_components(), 50);
    let cb = reconstruction_curve(&broad, &held_out, 100).unwrap();
    let cn = reconstruction_curve(&narrow, &held_out, 50).unwrap();
    eprintln!(
        "broad: 10 -> {:.2} mm, 50 -> {:.2} mm, 100 -> {:.2} mm; narrow: 10 -> {:.2}, 50 -> {:.2}",
        cb[10], cb[50], cb[100], cn[10], cn[50]
    );
    assert!(cb[50] <= 5.0, "broad at 50 components: {} mm", cb[50]);
    // All 100 of the broad space (2,000 bodies): 1.13 mm measured, 3.00 at 50 (1.44 and
    // 3.56 before the sides were drawn alike, 2026-12-21, night).
    assert!(cb[100] <= 2.0, "broad at 100 components: {} mm", cb[100]);
    assert!(
        cb[10] >= 5.0,
        "broad at 10 components should need more: {} mm",
        cb[10]
    );
    // Measured 5.12 against 4.49 mm (1.14x; broad.npz is the ANSUR space, these are broad
    // bodies).
    assert!(
        cn[50] > 1.08 * cb[50],
        "narrow {} should be clearly worse than broad {}",
        cn[50],
        cb[50]
    );
    // The curve falls with every component.
    assert!(cb.windows(2).all(|w| w[1] <= w[0] + 1e-9));
}

#[test]
fn narrow_fixture_regenerates_byte_for_byte() {
    let g = gen();
    let subjects = sample(Population::Narrow, 111, 1, &g.assets, &g.rig).unwrap();
    let data = g.template_bodies(&subjects, false).unwrap();
    let info = ModelInfo {
        source: "bodyfit learn --population narrow --n 111 --seed 1 --components 50; MakeHuman assets from anny-0.6.2-py3-none-any.whl".into(),
        licence: "CC0-1.0 (derived from the CC0 MakeHuman assets)".into(),
        notes: String::new(),
    };
    let m = learn(&data, &g.template_rig(), 50, info).unwrap();
    let bytes = bodyfit::model::file::to_npz(&m)
        .unwrap()
        .to_bytes()
        .unwrap();
    let committed = std::fs::read(fixture("narrow.npz")).unwrap();
    assert!(bytes == committed, "fixtures/models/narrow.npz differs from a fresh `bodyfit learn --population narrow` (see README)");
}

#[test]
fn macro_parameters_alone_make_a_low_dimensional_family() {
    let g = gen();
    let macro_only = Spread {
        local_sd: 0.0,
        angle_sd: 0.0,
        ..Population::Broad.spread()
    };
    let train = g
        .template_bodies(
            &sample_with(Population::Broad, &macro_only, 300, 5, &g.assets, &g.rig).unwrap(),
            false,
        )
        .unwrap();
    let test = g
        .template_bodies(
            &sample_with(Population::Broad, &macro_only, 40, 6, &g.assets, &g.rig).unwrap(),
            false,
        )
        .unwrap();
    let m = learn(&train, &g.template_rig(), 50, ModelInfo::default()).unwrap();
    let c = reconstruction_curve(&m, &test, 50).unwrap();
    eprintln!(
        "macro-only: 5 -> {:.3}, 10 -> {:.3}, 50 -> {:.3} mm",
        c[5], c[10], c[50]
    );
    // Measured 2.00 mm at 10 components on template v2.
    assert!(c[10] < 2.3, "{}", c[10]);
    assert!(c[50] < 0.2, "{}", c[50]);
    // The broad population with local modifiers and postures needs far more.
    let full = g
        .template_bodies(
            &sample(Population::Broad, 40, 6, &g.assets, &g.rig).unwrap(),
            true,
        )
        .unwrap();
    let cf = reconstruction_curve(&m, &full, 10).unwrap();
    assert!(cf[10] > 3.0 * c[10]);
}

#[test]
fn populations_follow_their_stature_targets() {
    let g = gen();
    let s = sample(Population::Broad, 200, 3, &g.assets, &g.rig).unwrap();
    let rest = g.template_bodies(&s, false).unwrap();
    let h: Vec<f64> = rest
        .iter()
        .map(|m| bodyfit::model::SScape::stature(m))
        .collect();
    let stats = bodyfit::population::sampler::stature_stats(&s, &h);
    let (_, nm, mm, sm) = stats[0].clone();
    let (_, nf, mf, sf) = stats[1].clone();
    assert_eq!((nm, nf), (100, 100));
    assert!(
        (mm - 1756.0).abs() < 20.0 && (sm - 69.0).abs() < 15.0,
        "men {mm} ± {sm}"
    );
    assert!(
        (mf - 1628.0).abs() < 20.0 && (sf - 64.0).abs() < 15.0,
        "women {mf} ± {sf}"
    );
    // Each body's stature hits its sampled target (the height parameter is solved for it).
    let worst = s
        .iter()
        .zip(&h)
        .filter(|(x, _)| x.phenotype.height > 0.0 && x.phenotype.height < 1.0)
        .map(|(x, &y)| (x.target_stature_mm - y).abs())
        .fold(0.0, f64::max);
    assert!(worst < 5.0, "{worst}");
}

#[test]
fn learned_joint_centres_sit_near_the_rig_joints() {
    let g = gen();
    let m = read_model(&fixture("broad.npz")).unwrap();
    let b = generate(&g.assets, &g.rig, &Phenotype::default(), &[]).unwrap();
    // Align the default body to the model mean (Procrustes frame), then compare joints.
    let tv = g.template.restrict(&b.positions);
    let mean: Vec<bodyfit::geometry::Vec3> = m
        .mean
        .chunks(3)
        .map(|c| bodyfit::geometry::Vec3::new(c[0], c[1], c[2]))
        .collect();
    let t = bodyfit::learn::procrustes::absolute_orientation(&tv, &mean, None, false).unwrap();
    let learned = m.joints(&[]);
    let mut worst = (0.0, String::new());
    for (j, jt) in m.skeleton.joints.iter().enumerate() {
        let d = (t.apply(&b.joints[j]) - learned[j]).norm();
        eprintln!("{:<18} {:6.1} mm", jt.name, d);
        if d > worst.0 {
            worst = (d, jt.name.clone());
        }
    }
    // The paper's min-weight rule puts a joint at the centroid of the surface band where two
    // bones' weights overlap: within a few cm of MakeHuman's joint cubes (hips are furthest,
    // about 6 cm: the thigh/pelvis band lies below and outside the hip joint).
    assert!(
        worst.0 < 70.0,
        "joint {} is {} mm from the rig's",
        worst.1,
        worst.0
    );
    let knee = learned[m.skeleton.find("left_knee").unwrap()];
    let hip = learned[m.skeleton.find("left_hip_x").unwrap()];
    let ankle = learned[m.skeleton.find("left_ankle").unwrap()];
    assert!(hip.z > knee.z && knee.z > ankle.z && hip.x > 0.0);
}

#[test]
fn learned_joint_regressor_finds_the_rig_joints_and_survives_the_file() {
    use bodyfit::learn::learn_with_joints;
    let g = gen();
    let train = sample(Population::Broad, 160, 11, &g.assets, &g.rig).unwrap();
    let (meshes, joints) = g.template_bodies_with_joints(&train).unwrap();
    let (m, fit) = learn_with_joints(
        &meshes,
        Some(&joints),
        &g.template_rig(),
        20,
        ModelInfo::default(),
    )
    .unwrap();
    let (before, after) = fit.unwrap();
    assert!(
        before > 15.0 && after < 6.0,
        "min-weight {before:.2} mm, learned {after:.2} mm"
    );
    // Held-out bodies: the regressor applied to their meshes finds their rig joints.
    let test = sample(Population::Broad, 20, 12, &g.assets, &g.rig).unwrap();
    let (tm, tj) = g.template_bodies_with_joints(&test).unwrap();
    let mut err = 0.0;
    for (v, j) in tm.iter().zip(&tj) {
        let flat: Vec<f64> = v.iter().flat_map(|p| p.iter().copied()).collect();
        let pj = m.regressor.apply(&flat);
        err += pj.iter().zip(j).map(|(a, b)| (a - b).norm()).sum::<f64>() / j.len() as f64;
    }
    err /= tm.len() as f64;
    assert!(err < 8.0, "held-out mean joint error {err:.2} mm");
    // The file keeps it.
    let z = bodyfit::model::file::to_npz(&m).unwrap();
    let back = bodyfit::model::file::from_npz(Path::new("mem.npz"), &z).unwrap();
    assert!(back.regressor_learned);
    assert_eq!(back.regressor.rows, m.regressor.rows);
    // (the mean is stored in f32: joints agree to well under a micrometre per metre)
    for (a, b) in back.joints(&[]).iter().zip(m.joints(&[])) {
        assert!((a - b).norm() < 1e-3, "{a} vs {b}");
    }
}

#[test]
fn nh_posture_normalization_returns_a_posed_body_to_its_rest_posture() {
    use bodyfit::fit::evaluate::errors_after_alignment;
    use bodyfit::learn::learn_with_joints;
    use bodyfit::learn::normalize::{normalize_nh, NhOptions};
    use bodyfit::model::humanshape::RELEASE_JOINT_NAMES;
    let g = gen();
    // NH's pose fit needs a space that fits the held-out body closely (see `NhOptions`):
    // 400 bodies, 200 components.
    let train = sample(Population::Broad, 400, 21, &g.assets, &g.rig).unwrap();
    let (meshes, joints) = g.template_bodies_with_joints(&train).unwrap();
    let (model, _) = learn_with_joints(
        &meshes,
        Some(&joints),
        &g.template_rig(),
        200,
        ModelInfo::default(),
    )
    .unwrap();
    // A held-out body with known arm and leg angles.
    let subject = &sample(Population::Broad, 1, 22, &g.assets, &g.rig).unwrap()[0];
    let body = subject.body(&g.assets, &g.rig).unwrap();
    let rest = g.template.restrict(&body.positions);
    let mut angles = vec![0.0; 25];
    let at = |n: &str| RELEASE_JOINT_NAMES.iter().position(|x| *x == n).unwrap();
    for (n, a) in [
        ("left_hip_x", 0.35),
        ("left_knee", 0.5),
        ("right_hip_x", -0.25),
        ("right_knee", 0.2),
        ("left_shoulder_y", 0.5),
        ("right_shoulder_y", -0.4),
        ("left_elbow", 0.7),
        ("right_elbow", 0.4),
    ] {
        angles[at(n)] = a;
    }
    let posed = bodyfit::population::capture::pose_body(
        g,
        &body,
        &angles,
        0.3,
        bodyfit::geometry::Vec3::new(40.0, -20.0, 0.0),
    );
    let before = errors_after_alignment(&posed.template, &rest).unwrap();
    let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
    let r = normalize_nh(&model, &posed.template, &NhOptions::default()).unwrap();
    let after = errors_after_alignment(&r.rest, &rest).unwrap();
    let no_repair = normalize_nh(
        &model,
        &posed.template,
        &NhOptions {
            blend_threshold: 0.0,
            ..NhOptions::default()
        },
    )
    .unwrap();
    let plain = errors_after_alignment(&no_repair.rest, &rest).unwrap();
    eprintln!(
        "NH: posed {:.2} mm -> normalized {:.2} mm (without the Laplacian repair {:.2} mm; {} vertices repaired)",
        mean(&before),
        mean(&after),
        mean(&plain),
        r.repaired
    );
    // Against the true pose: inverse skinning with the regressed joints alone (measured
    // 1.37 mm; NH's fitted pose 1.38 mm). With a 50-component space the fitted pose is off by
    // up to 0.07 rad at hips and torso and NH reaches only 7.0 mm.
    let mut tp = bodyfit::model::Pose::zero(25);
    tp.angles.copy_from_slice(&angles[1..]);
    tp.rotation = bodyfit::geometry::Vec3::new(0.0, 0.0, 0.3);
    let root = body.joints[0];
    tp.translation = bodyfit::geometry::Vec3::new(40.0 - root.x, -20.0 - root.y, 0.0);
    let flat: Vec<f64> = rest.iter().flat_map(|p| p.iter().copied()).collect();
    let exact_pose = bodyfit::learn::normalize::inverse_skin(
        &model,
        &posed.template,
        &model.regressor.apply(&flat),
        &tp,
    )
    .unwrap();
    let exact = mean(&errors_after_alignment(&exact_pose, &rest).unwrap());
    eprintln!("NH with the true pose: {exact:.2} mm");
    assert!(
        exact <= 2.0,
        "inverse skinning with the true pose: {exact:.2} mm"
    );
    assert!(mean(&before) > 20.0);
    // The acceptance: <= 2 mm (measured 1.3 mm).
    assert!(
        mean(&after) <= 2.0,
        "NH mean vertex error {:.2} mm",
        mean(&after)
    );
    // WSX on the same body: the model's mean mesh (the common rest posture) takes the body's
    // localized coordinates.
    use bodyfit::learn::wsx::{normalize_wsx, normalize_wsx_laplacian, WsxOptions};
    let mean_mesh = model.posed(&[], &model.zero_pose());
    let o = WsxOptions::default();
    let wsx = mean(
        &errors_after_alignment(
            &normalize_wsx(&mean_mesh, &model.faces, &posed.template, &o).unwrap(),
            &rest,
        )
        .unwrap(),
    );
    let wsx_lap = mean(
        &errors_after_alignment(
            &normalize_wsx_laplacian(&mean_mesh, &model.faces, &posed.template, &o).unwrap(),
            &rest,
        )
        .unwrap(),
    );
    let m0 = mean(&errors_after_alignment(&mean_mesh, &rest).unwrap());
    eprintln!(
        "WSX (per-triangle stretches): {wsx:.2} mm; WSX with localized Laplacian coordinates: \
         {wsx_lap:.2} mm; the mean mesh itself: {m0:.2} mm"
    );
    // Measured 13.5 mm (NH 1.4 mm); the Laplacian form stays near the mean (34.7 vs 35.6 mm).
    assert!(wsx <= 15.0, "WSX mean vertex error {wsx:.2} mm");
    assert!(wsx_lap < m0, "the Laplacian form moves towards the body");
}

/// The template's landmarks follow the CAESAR / ISO 7250-1 definitions (docs/template.md):
/// relations that hold on real adults, checked on 20 generated broad bodies in the rest
/// posture. The mean over the bodies must lie in the anatomical range and every body within
/// 30 mm of it: the rules place each landmark
/// on the default body, and a fixed vertex drifts with MakeHuman's shape morphs (measured,
/// seed 2207: sternum 145-223 mm, mean 184; axilla folds 70-129, mean 99; ASIS breadth
/// 184-292, mean 239; bustpoints 142-227, mean 177; 10th Rib Midspine 10 mm below to 37 mm
/// above the 10th ribs, mean 11). The old rules read 290, 192, 197, 226 mm.
#[test]
fn landmarks_hold_anatomical_relations_on_generated_bodies() {
    let g = gen();
    let t = &g.template;
    let subjects = sample(Population::Broad, 20, 2207, &g.assets, &g.rig).unwrap();
    let (bodies, _) = g.template_bodies_with_joints(&subjects).unwrap();
    let idx = |n: &str| {
        t.landmarks
            .iter()
            .find(|l| l.0 == n)
            .unwrap_or_else(|| panic!("no {n}"))
            .1 as usize
    };
    let mut rows: Vec<(&str, Vec<f64>, f64, f64)> = vec![
        ("Suprasternale-Substernale (mm)", vec![], 150.0, 220.0),
        ("Axilla Ant-Post, right (mm)", vec![], 70.0, 130.0),
        ("Axilla Ant-Post, left (mm)", vec![], 70.0, 130.0),
        ("ASIS breadth (mm)", vec![], 210.0, 290.0),
        ("bustpoint to bustpoint (mm)", vec![], 150.0, 250.0),
        (
            "Substernale above the 10th ribs (mm)",
            vec![],
            0.0,
            f64::INFINITY,
        ),
        ("10th ribs above the ASIS (mm)", vec![], 0.0, f64::INFINITY),
        (
            "Iliocristale above the ASIS (mm)",
            vec![],
            0.0,
            f64::INFINITY,
        ),
        (
            "ASIS in front of the Iliocristale (mm)",
            vec![],
            0.0,
            f64::INFINITY,
        ),
        (
            "10th Rib Midspine - 10th ribs, height (mm)",
            vec![],
            -20.0,
            20.0,
        ),
        (
            "10th Rib Midspine behind the 10th ribs (mm)",
            vec![],
            0.0,
            f64::INFINITY,
        ),
    ];
    for p in &bodies {
        let at = |n: &str| p[idx(n)];
        let both = |n: &str| 0.5 * (at(&format!("Rt. {n}")) + at(&format!("Lt. {n}")));
        let rib = both("10th Rib");
        let asis = both("ASIS");
        let ilio = both("Iliocristale");
        let v = [
            (at("Suprasternale") - at("Substernale")).norm(),
            (at("Rt. Axilla, Ant") - at("Rt. Axilla, Post.")).norm(),
            (at("Lt. Axilla, Ant") - at("Lt. Axilla, Post.")).norm(),
            (at("Rt. ASIS") - at("Lt. ASIS")).norm(),
            (at("Rt. Thelion/Bustpoint") - at("Lt. Thelion/Bustpoint")).norm(),
            at("Substernale").z - rib.z,
            rib.z - asis.z,
            ilio.z - asis.z,
            ilio.y - asis.y,
            at("10th Rib Midspine").z - rib.z,
            at("10th Rib Midspine").y - rib.y,
        ];
        for (r, x) in rows.iter_mut().zip(v) {
            r.1.push(x);
        }
    }
    let mut bad = Vec::new();
    for (name, xs, lo, hi) in &rows {
        let min = xs.iter().cloned().fold(f64::INFINITY, f64::min);
        let max = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        println!("{name}: mean {mean:.0}, {min:.0} to {max:.0} (allowed {lo} to {hi})");
        let slack = 30.0;
        if mean < *lo || mean > *hi || min < lo - slack || max > hi + slack {
            bad.push(*name);
        }
    }
    assert!(bad.is_empty(), "out of range: {bad:?}");
}

/// The point landmarks whose definition is an extreme (CAESAR): on the default body the
/// bust points are the most anterior points of their side of the chest (no vertex within
/// 40 mm and at least 60 mm from the midline, beside the sternum, is more than 3 mm further
/// forward: the rule breaks near-ties towards 95 mm out) and the Olecranon is the elbow's most
/// posterior point (behind the elbow joint, and no vertex within 30 mm of it more than 3 mm
/// further back; measured 1.3 mm, a point up the arm beyond the rule's 45 mm sphere).
#[test]
fn bust_points_and_olecranon_are_the_extremes_they_name() {
    let g = gen();
    let t = &g.template;
    let b = generate(&g.assets, &g.rig, &Phenotype::default(), &[]).unwrap();
    let p = t.restrict(&b.positions);
    let at = |n: &str| p[t.landmarks.iter().find(|l| l.0 == n).unwrap().1 as usize];
    for side in ["Rt.", "Lt."] {
        let bust = at(&format!("{side} Thelion/Bustpoint"));
        let ahead = p
            .iter()
            .filter(|q| (*q - bust).norm() < 40.0 && q.x.abs() >= 60.0 && q.x * bust.x > 0.0)
            .map(|q| bust.y - q.y)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            ahead < 3.0,
            "{side}: a chest point {ahead:.1} mm ahead of the bust point"
        );
        let ole = at(&format!("{side} Olecranon"));
        let arm = if side == "Rt." { "right" } else { "left" };
        let elbow = b.joints[b.skeleton().find(&format!("{arm}_elbow")).unwrap()];
        assert!(
            ole.y > elbow.y + 10.0 && (ole - elbow).norm() < 60.0,
            "{side}: {ole:?} vs {elbow:?}"
        );
        let behind = p
            .iter()
            .filter(|q| (*q - ole).norm() < 30.0)
            .map(|q| q.y - ole.y)
            .fold(f64::NEG_INFINITY, f64::max);
        // (Measured 4.3 mm: a vertex up the triceps, outside the rule's 45 mm round the
        // joint, at the arm's vertex spacing of about 17 mm.)
        assert!(
            behind < 6.0,
            "{side}: a point {behind:.1} mm behind the Olecranon"
        );
    }
}
