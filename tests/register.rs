//! Scan registration on the committed fixture scans: accuracy against the known truth,
//! robustness to rotation, holes, noise and few landmarks, and clear errors on bad input.

use bodyfit::geometry::mesh::Vec3;
use bodyfit::geometry::Mesh;
use bodyfit::io::read_mesh;
use bodyfit::model::read_model;
use bodyfit::register::{register, RegisterOptions, Scan, Template};
use bodyfit::rng::Rng;
use bodyfit::sensor::lnd::read_landmarks;
use nalgebra::Rotation3;
use std::path::{Path, PathBuf};

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures")
}

fn load_scan(name: &str) -> (Scan, Mesh) {
    let d = fixtures().join("scans").join(name);
    let mesh = read_mesh(&d.join("scan.ply")).unwrap();
    let lms = read_landmarks(&d.join("scan.lnd")).unwrap();
    let truth = read_mesh(&d.join("truth.ply")).unwrap();
    (Scan::new(name, &mesh, lms).unwrap(), truth)
}

fn truth_error(pos: &[Vec3], truth: &Mesh) -> f64 {
    pos.iter()
        .zip(&truth.positions)
        .map(|(a, b)| (a - b).norm())
        .sum::<f64>()
        / pos.len() as f64
}

#[test]
fn sscape_plus_nrd_registers_a_fixture_scan() {
    let model = read_model(&fixtures().join("models/narrow.npz")).unwrap();
    let t = Template::from_model(&model);
    let (scan, truth) = load_scan("S01");
    let r = register(&t, &scan, &RegisterOptions::default()).unwrap();
    let q = &r.report.quality;
    assert!(
        q.fraction_below_mm["10"] >= 0.90,
        "{:.3} below 10 mm",
        q.fraction_below_mm["10"]
    );
    // NRD brings the S-SCAPE fit onto the surface: more vertices within 5 mm of the scan.
    let qi = &r.report.quality_init;
    assert!(
        q.fraction_below_mm["5"] > qi.fraction_below_mm["5"] + 0.05 && q.mean_mm < qi.mean_mm,
        "NRD {:.3} below 5 mm vs {:.3} initial",
        q.fraction_below_mm["5"],
        qi.fraction_below_mm["5"]
    );
    let e = truth_error(&r.positions, &truth);
    assert!(e < 6.0, "true correspondence error {e:.2} mm");
    // The initialisation is the S-SCAPE fit; NRD improves on it.
    let ei = truth_error(&r.initial, &truth);
    assert!(e < ei, "NRD {e:.2} mm vs its initialisation {ei:.2} mm");
    // The schedule ran: one landmark pass, then relaxing data passes with falling energy
    // and falling matched distance.
    let p = &r.report.passes;
    assert_eq!(p.len(), 6);
    assert_eq!(p[0].weights.data, 0.0);
    assert!(p[1..]
        .windows(2)
        .all(|w| w[1].weights.smooth == 0.25 * w[0].weights.smooth));
    assert!(p.last().unwrap().mean_matched_mm < p[1].mean_matched_mm);
    assert!(r.report.seconds_nrd > 0.0 && r.report.seconds_init > 0.0);
}

/// Rotate about the vertical axis, cut holes, add noise, keep a few landmarks.
fn perturb(scan: &Scan, yaw_deg: f64, holes: f64, noise_mm: f64, keep_landmarks: usize) -> Scan {
    let rot = Rotation3::from_axis_angle(&Vec3::z_axis(), yaw_deg.to_radians());
    let mut rng = Rng::new(99);
    let n = scan.points.len();
    let mut keep = vec![true; n];
    let mut removed = 0;
    while (removed as f64) < holes * n as f64 {
        let c = scan.points[rng.below(n)];
        for (i, p) in scan.points.iter().enumerate() {
            if keep[i] && (p - c).norm() < 60.0 {
                keep[i] = false;
                removed += 1;
            }
        }
    }
    let mut points = Vec::new();
    let mut normals = Vec::new();
    for i in (0..n).filter(|&i| keep[i]) {
        let noise = Vec3::new(rng.normal(), rng.normal(), rng.normal()) * noise_mm;
        points.push(rot * (scan.points[i] + noise));
        normals.push(rot * scan.normals[i]);
    }
    // With few landmarks, a spread set as a person would place: head, shoulders, wrists,
    // ankles, crotch.
    const EIGHT: [&str; 8] = [
        "Sellion",
        "Lt. Acromion",
        "Rt. Acromion",
        "Lt. Radial Styloid",
        "Rt. Radial Styloid",
        "Lt. Lateral Malleolus",
        "Rt. Lateral Malleolus",
        "Crotch",
    ];
    let landmarks = scan
        .landmarks
        .iter()
        .filter(|(n, p)| p.is_some() && (keep_landmarks > 8 || EIGHT.contains(&n.as_str())))
        .take(keep_landmarks)
        .map(|(name, p)| (name.clone(), p.map(|p| rot * p)))
        .collect();
    Scan {
        points,
        normals,
        landmarks,
        warnings: vec![],
    }
}

#[test]
fn plane_data_term_keeps_vertices_where_the_point_term_slides_them() {
    // The nearest-point term (the paper's) snaps every vertex onto a scan sample; the
    // tangent-plane term only corrects the distance to the surface. Against the truth the
    // plane term is clearly better; the quality measure (distance to the nearest sample)
    // favours snapping, and both pass 90% below 10 mm on a 12x scan.
    let model = read_model(&fixtures().join("models/narrow.npz")).unwrap();
    let t = Template::from_model(&model);
    let (scan, truth) = load_scan("S05");
    let plane = register(&t, &scan, &RegisterOptions::default()).unwrap();
    let point = register(
        &t,
        &scan,
        &RegisterOptions {
            data_term: bodyfit::register::DataTerm::Point,
            ..Default::default()
        },
    )
    .unwrap();
    let (ep, eq) = (
        truth_error(&plane.positions, &truth),
        truth_error(&point.positions, &truth),
    );
    assert!(ep < 0.8 * eq, "plane {ep:.2} mm vs point {eq:.2} mm");
    for r in [&plane, &point] {
        assert!(r.report.quality.fraction_below_mm["10"] >= 0.90);
    }
}

#[test]
fn registration_is_robust_to_rotation_holes_noise_and_few_landmarks() {
    let model = read_model(&fixtures().join("models/narrow.npz")).unwrap();
    let t = Template::from_model(&model);
    let (scan, truth) = load_scan("S02");
    let o = RegisterOptions::default();
    let clean = register(&t, &scan, &o).unwrap();
    let miss = |r: &bodyfit::register::Registration| 1.0 - r.report.quality.fraction_below_mm["10"];
    let clean_miss = miss(&clean);
    let clean_err = truth_error(&clean.positions, &truth);
    let clean_scan = Mesh {
        positions: scan.points.clone(),
        normals: Some(scan.normals.clone()),
        faces: vec![],
        colors: None,
    };
    for (yaw, holes, noise, lms, what) in [
        (170.0, 0.0, 0.0, 100, "rotated 170 degrees"),
        (-120.0, 0.0, 0.0, 100, "rotated -120 degrees"),
        (0.0, 0.2, 0.0, 100, "20% removed in blobs"),
        (0.0, 0.0, 3.0, 100, "3 mm noise"),
        (0.0, 0.0, 0.0, 8, "8 landmarks"),
    ] {
        let s = perturb(&scan, yaw, holes, noise, lms);
        let r = register(&t, &s, &o).unwrap_or_else(|e| panic!("{what}: {e}"));
        let rot = Rotation3::from_axis_angle(&Vec3::z_axis(), f64::to_radians(yaw));
        let back: Vec<Vec3> = r.positions.iter().map(|p| rot.inverse() * p).collect();
        let err = truth_error(&back, &truth);
        // Quality against the clean scan (holes and noise would otherwise spoil the measure
        // itself): the vertices not below 10 mm, and the true correspondence error, against
        // the clean run.
        let q = bodyfit::register::quality(&Mesh::new(back, t.mesh.faces.clone()), &clean_scan)
            .unwrap();
        let m = 1.0 - q.fraction_below_mm["10"];
        assert!(
            m <= 1.5 * clean_miss + 0.01,
            "{what}: {m:.3} not below 10 mm vs {clean_miss:.3} clean"
        );
        // Eight landmarks leave the correspondences freer to slide along the surface: on the
        // six first fixture scans 1.31-2.07x the error with every landmark (template v1);
        // S02 on template v2 8.89 vs 4.62 mm, 1.92x.
        let allowed = if lms < 10 { 2.2 } else { 1.5 };
        assert!(
            err <= allowed * clean_err,
            "{what}: true error {err:.2} mm vs {clean_err:.2} clean"
        );
    }
}

#[test]
fn bad_registration_input_is_a_clear_error() {
    let model = read_model(&fixtures().join("models/narrow.npz")).unwrap();
    let t = Template::from_model(&model);
    let (scan, _) = load_scan("S03");
    let o = RegisterOptions::default();
    let msg = |s: &Scan, t: &Template| register(t, s, &o).err().expect("an error").to_string();
    // No landmark names in common.
    let renamed = Scan {
        landmarks: scan
            .landmarks
            .iter()
            .map(|(n, p)| (format!("x-{n}"), *p))
            .collect(),
        ..Scan {
            points: scan.points.clone(),
            normals: scan.normals.clone(),
            landmarks: vec![],
            warnings: vec![],
        }
    };
    assert!(msg(&renamed, &t).contains("no landmark names in common"));
    // Fewer than 4.
    let few = Scan {
        landmarks: scan
            .landmarks
            .iter()
            .filter(|l| l.1.is_some())
            .take(3)
            .cloned()
            .collect(),
        points: scan.points.clone(),
        normals: scan.normals.clone(),
        warnings: vec![],
    };
    assert!(msg(&few, &t).contains("at least 4"));
    // A few non-finite points are dropped with a warning; beyond 5% the scan is refused.
    let mut bad = Mesh {
        positions: scan.points.clone(),
        normals: None,
        faces: vec![],
        colors: None,
    };
    bad.positions[17].y = f64::NAN;
    let s1 = Scan::new("bad.ply", &bad, scan.landmarks.clone()).unwrap();
    assert_eq!(s1.points.len(), scan.points.len() - 1);
    // (and, the mesh having no normals, a second warning says they were estimated)
    assert!(
        s1.warnings.len() == 2
            && s1.warnings[0].contains("bad.ply: dropped 1 of")
            && s1.warnings[1].contains("no normals"),
        "{:?}",
        s1.warnings
    );
    let n = bad.positions.len();
    for p in bad.positions.iter_mut().step_by(15) {
        p.x = f64::INFINITY;
    }
    let e = Scan::new("bad.ply", &bad, scan.landmarks.clone())
        .err()
        .unwrap()
        .to_string();
    assert!(
        e.contains("bad.ply")
            && e.contains(&format!("of {n} scan points"))
            && e.contains("non-finite"),
        "{e}"
    );
    // A template that is not a manifold: one triangle repeated.
    let mut mesh = t.mesh.clone();
    mesh.faces.push(mesh.faces[0]);
    let broken = Template::from_mesh(mesh, t.landmarks.clone());
    assert!(msg(&scan, &broken).contains("not a manifold"));
    // Landmarks in another frame than the points (2 m away): a diagnosis, not a mesh.
    let moved = Scan {
        points: scan
            .points
            .iter()
            .map(|p| p + Vec3::new(2000.0, 0.0, 0.0))
            .collect(),
        normals: scan.normals.clone(),
        landmarks: scan.landmarks.clone(),
        warnings: vec![],
    };
    let e = msg(&moved, &t);
    assert!(e.contains("does not overlap the model"), "{e}");
    let plain = RegisterOptions {
        init: bodyfit::register::Init::Static,
        ..RegisterOptions::default()
    };
    let e = register(&t, &moved, &plain)
        .err()
        .expect("an error")
        .to_string();
    assert!(
        e.contains("registration failed") && e.contains("same frame"),
        "{e}"
    );
    // S-SCAPE initialisation needs a model.
    let plain = Template::from_mesh(t.mesh.clone(), t.landmarks.clone());
    assert!(msg(&scan, &plain).contains("needs a model"));
}

#[test]
fn the_landmarks_order_does_not_change_the_registration() {
    // A CAESAR file lists its landmarks by number, a JSON object by name, a Python dict as it
    // was built: the same landmarks in reverse order give the same registration, bit for
    // bit.
    let model = read_model(&fixtures().join("models/narrow.npz")).unwrap();
    let t = Template::from_model(&model);
    let (scan, _) = load_scan("S03");
    let mut reversed = Scan {
        points: scan.points.clone(),
        normals: scan.normals.clone(),
        landmarks: scan.landmarks.clone(),
        warnings: vec![],
    };
    reversed.landmarks.reverse();
    let o = RegisterOptions::default();
    let (a, b) = (
        register(&t, &scan, &o).unwrap(),
        register(&t, &reversed, &o).unwrap(),
    );
    assert_eq!(a.positions, b.positions);
}
