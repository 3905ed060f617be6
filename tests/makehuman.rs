//! The MakeHuman body generator against the reference formula, read from the pinned anny
//! wheel (fetched by `scripts/fetch_anny.sh`, which `scripts/test.sh` runs first).

use bodyfit::makehuman::assets::{Assets, N_BODY};
use bodyfit::makehuman::body::{age_parameter, generate, Phenotype, ReducedRig};
use bodyfit::makehuman::wheel::{default_wheel_path, Wheel};
use std::sync::OnceLock;

fn assets() -> &'static (Assets, ReducedRig) {
    static A: OnceLock<(Assets, ReducedRig)> = OnceLock::new();
    A.get_or_init(|| {
        let path = default_wheel_path();
        let mut w = Wheel::open(&path)
            .unwrap_or_else(|e| panic!("{e}\n(run `bash scripts/fetch_anny.sh` first)"));
        let a = Assets::load(&mut w).unwrap();
        let rig = ReducedRig::new(&a).unwrap();
        (a, rig)
    })
}

fn stature_m(ph: &Phenotype) -> f64 {
    let (a, rig) = assets();
    generate(a, rig, ph, &[]).unwrap().stature() / 1000.0
}

#[test]
fn statures_match_the_reference_formula() {
    assert!((stature_m(&Phenotype::default()) - 1.626).abs() < 0.002);
    let young = |gender: f64, height: f64| Phenotype {
        gender,
        age: 2.0 / 3.0,
        height,
        ..Default::default()
    };
    for (h, m, f) in [
        (0.0, 1.364, 1.224),
        (0.5, 1.909, 1.769),
        (1.0, 2.453, 2.313),
    ] {
        let sm = stature_m(&young(0.0, h));
        let sf = stature_m(&young(1.0, h));
        assert!(
            (sm - m).abs() < 0.002,
            "male at height {h}: {sm} m, expected {m}"
        );
        assert!(
            (sf - f).abs() < 0.002,
            "female at height {h}: {sf} m, expected {f}"
        );
    }
    // Weight and muscle do not change stature.
    let heavy = Phenotype {
        weight: 1.0,
        muscle: 0.0,
        ..Default::default()
    };
    assert!((stature_m(&heavy) - 1.626).abs() < 0.01);
}

#[test]
fn assets_are_complete_and_the_rig_reduces_to_fifteen_bones() {
    let (a, rig) = assets();
    assert_eq!(a.base.len(), 19158);
    assert_eq!(a.body_faces.len(), 26756);
    bodyfit::geometry::mesh::check_closed_manifold(&a.body_faces).unwrap();
    assert_eq!(a.macros.len(), 348);
    assert!(a.locals.len() > 100, "{}", a.locals.len());
    assert_eq!(rig.weights.len(), N_BODY);
    let weighted = rig
        .weights
        .weighted_joints(25)
        .iter()
        .filter(|&&b| b)
        .count();
    assert_eq!(weighted, 15);
    // Joints are where a body has them: knees between hips and ankles, head above shoulders.
    let b = generate(a, rig, &Phenotype::default(), &[]).unwrap();
    let skel = b.skeleton();
    let j = |n: &str| b.joints[skel.find(n).unwrap()];
    assert!(j("left_hip_x").z > j("left_knee").z && j("left_knee").z > j("left_ankle").z);
    assert!(
        j("left_hip_x").x > 0.0 && j("right_hip_x").x < 0.0,
        "left is +x"
    );
    assert!(j("neck").z > j("left_shoulder_x").z - 100.0 && j("neck").z > j("torso_x").z);
    assert!(
        b.positions
            .iter()
            .map(|p| p.z)
            .fold(f64::INFINITY, f64::min)
            .abs()
            < 1e-9,
        "feet on z = 0"
    );
    // The body faces -y: the toes reach far in front of the ankle, the heel only a little
    // behind it.
    let ankle = j("left_ankle");
    let foot: Vec<_> = b
        .positions
        .iter()
        .filter(|p| p.z < 80.0 && p.x > 0.0)
        .collect();
    let toes = foot.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    let heel = foot.iter().map(|p| p.y).fold(f64::NEG_INFINITY, f64::max);
    assert!(
        toes < ankle.y - 120.0 && heel < ankle.y + 90.0,
        "toes {toes} heel {heel} ankle {}",
        ankle.y
    );
}

#[test]
fn age_mapping_is_the_documented_one() {
    assert!((age_parameter(25.0) - 2.0 / 3.0).abs() < 1e-12);
    assert!((age_parameter(18.0) - 0.5).abs() < 1e-12);
    assert!((age_parameter(90.0) - 1.0).abs() < 1e-12);
}

#[test]
fn wrong_or_corrupt_wheels_are_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("anny-0.6.2-py3-none-any.whl");
    std::fs::write(&p, b"PK\x03\x04garbage").unwrap();
    let e = Wheel::open(&p).err().unwrap().to_string();
    assert!(
        e.contains("anny-0.6.2-py3-none-any.whl") && e.contains("not a valid wheel"),
        "{e}"
    );
    // A zip of another version.
    let other = dir.path().join("anny-0.5.0-py3-none-any.whl");
    {
        let f = std::fs::File::create(&other).unwrap();
        let mut z = zip::ZipWriter::new(f);
        z.start_file(
            "anny-0.5.0.dist-info/METADATA",
            zip::write::SimpleFileOptions::default(),
        )
        .unwrap();
        std::io::Write::write_all(&mut z, b"Name: anny\nVersion: 0.5.0\n").unwrap();
        z.finish().unwrap();
    }
    let e = Wheel::open(&other).err().unwrap().to_string();
    assert!(e.contains("needs anny 0.6.2") && e.contains("0.5.0"), "{e}");
    let e = Wheel::open(&dir.path().join("missing.whl"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("fetch_anny.sh"), "{e}");
    // A corrupt target.
    let e = bodyfit::makehuman::assets::parse_target(
        std::path::Path::new("x.target"),
        "x",
        "1 0.5 zz 1\n",
    )
    .err()
    .unwrap()
    .to_string();
    assert!(e.contains("x.target, line 1") && e.contains("zz"), "{e}");
}
