//! Tape-measure girths, volumes and surface distances on shapes with known answers, and the
//! body measurements on real template bodies (arms kept out of torso girths).

use bodyfit::fit::truth::{compare, oracle_projection, Body, Truth};
use bodyfit::geometry::nearest::{distances_to_surface, signed_distances_to_surface};
use bodyfit::geometry::section::{
    convex_hull_2d, enclosed_volume, plane_section, polygon_perimeter, SectionPlane,
};
use bodyfit::geometry::Vec3;
use bodyfit::measure::{measure, Topology};
use bodyfit::population::posture::{apply, Posture};
use bodyfit::rng::Rng;
use std::f64::consts::PI;
use std::path::Path;

/// A closed prism along z from 0 to `h` over the polygon `ring` (counter-clockwise), with
/// capped ends, outward-facing triangles.
fn prism(ring: &[[f64; 2]], h: f64, layers: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let n = ring.len();
    let mut p = Vec::new();
    for l in 0..=layers {
        let z = h * l as f64 / layers as f64;
        p.extend(ring.iter().map(|q| Vec3::new(q[0], q[1], z)));
    }
    let mut f = Vec::new();
    for l in 0..layers {
        for i in 0..n {
            let (a, b) = ((l * n + i) as u32, (l * n + (i + 1) % n) as u32);
            let (c, d) = (a + n as u32, b + n as u32);
            f.push([a, b, d]);
            f.push([a, d, c]);
        }
    }
    let (bottom, top) = (p.len() as u32, p.len() as u32 + 1);
    p.push(Vec3::new(0.0, 0.0, 0.0));
    p.push(Vec3::new(0.0, 0.0, h));
    let last = (layers * n) as u32;
    for i in 0..n as u32 {
        let j = (i + 1) % n as u32;
        f.push([bottom, j, i]);
        f.push([top, last + i, last + j]);
    }
    (p, f)
}

fn ellipse(a: f64, b: f64, n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| {
            let t = 2.0 * PI * i as f64 / n as f64;
            [a * t.cos(), b * t.sin()]
        })
        .collect()
}

fn uv_sphere(r: f64, n: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut p = vec![Vec3::new(0.0, 0.0, r)];
    for i in 1..n {
        let th = PI * i as f64 / n as f64;
        for j in 0..2 * n {
            let ph = PI * j as f64 / n as f64;
            p.push(Vec3::new(
                r * th.sin() * ph.cos(),
                r * th.sin() * ph.sin(),
                r * th.cos(),
            ));
        }
    }
    p.push(Vec3::new(0.0, 0.0, -r));
    let m = 2 * n as u32;
    let ring = |i: u32, j: u32| 1 + (i - 1) * m + (j % m);
    let mut f = Vec::new();
    for j in 0..m {
        f.push([0, ring(1, j), ring(1, j + 1)]);
    }
    for i in 1..n as u32 - 1 {
        for j in 0..m {
            f.push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
            f.push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
        }
    }
    let last = p.len() as u32 - 1;
    for j in 0..m {
        f.push([last, ring(n as u32 - 1, j + 1), ring(n as u32 - 1, j)]);
    }
    (p, f)
}

#[test]
fn a_sphere_inside_a_sphere_has_known_distances_and_volumes() {
    let (outer, fo) = uv_sphere(100.0, 64);
    let (inner, fi) = uv_sphere(95.0, 64);
    let (vo, vi) = (enclosed_volume(&outer, &fo), enclosed_volume(&inner, &fi));
    let exact = |r: f64| 4.0 / 3.0 * PI * r * r * r;
    assert!((vo / exact(100.0) - 1.0).abs() < 0.002, "outer volume {vo}");
    assert!(
        (vi / vo - (0.95f64).powi(3)).abs() < 1e-3,
        "volume ratio {}",
        vi / vo
    );
    for (a, b, fb) in [(&inner, &outer, &fo), (&outer, &inner, &fi)] {
        let d = distances_to_surface(a, b, fb, 16).unwrap();
        let mean = d.iter().sum::<f64>() / d.len() as f64;
        assert!(
            (mean - 5.0).abs() < 0.1,
            "mean distance {mean} mm, 5 expected"
        );
        assert!(d.iter().all(|&x| (x - 5.0).abs() < 0.2));
    }
    // Signed: the inner sphere's vertices lie 5 mm inside the outer one, the outer's 5 mm
    // outside the inner one.
    for (a, b, fb, want) in [(&inner, &outer, &fo, -5.0), (&outer, &inner, &fi, 5.0)] {
        let d = signed_distances_to_surface(a, b, fb, 16).unwrap();
        assert!(
            d.iter().all(|&x| (x - want).abs() < 0.2),
            "signed distances {:?}..",
            &d[..4]
        );
    }
}

#[test]
fn offsets_by_region_and_view_show_a_thicker_and_a_farther_body() {
    // F1's true body as the front frame sees it, against itself inflated by 5 mm along its
    // normals (every region and view +5 mm), and moved 20 mm away from the camera (the
    // surfaces facing the camera lie inside the true body, those facing away outside).
    let m = broad();
    let top = Topology::of(&m);
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/kinect/F1");
    let read = |n: &str| bodyfit::io::read_mesh(&dir.join(n)).unwrap().positions;
    let (rest, posed) = (read("truth_rest.ply"), read("truth_front.ply"));
    let truth = Truth::new(
        &top,
        Body {
            rest: &rest,
            posed: vec![&posed],
        },
    )
    .unwrap();
    let normals = bodyfit::geometry::mesh::vertex_normals(&posed, &m.faces);
    let inflated: Vec<Vec3> = posed
        .iter()
        .zip(&normals)
        .map(|(p, n)| p + n * 5.0)
        .collect();
    let farther: Vec<Vec3> = posed
        .iter()
        .map(|p| p + Vec3::new(0.0, 0.0, 20.0))
        .collect();
    let offsets = |c: &[Vec3]| {
        compare(
            &top,
            &Body {
                rest: &rest,
                posed: vec![c],
            },
            &truth,
        )
        .unwrap()
        .offsets
    };
    let o = offsets(&inflated);
    assert_eq!(o.len(), 18);
    for r in &o {
        assert!(r.vertices > 0, "{r:?}");
        // Measured: 4.67-5.00 mm, the feet 4.28-4.72 (where a foot's concave parts, the
        // arch and between the toes, moved out by 5 mm come nearer to another part of the
        // true surface).
        let tol = if r.region == "feet" { 1.0 } else { 0.5 };
        assert!((r.signed_mm - 5.0).abs() < tol, "{r:?}");
    }
    let o = offsets(&farther);
    let trunk = |view: &str| {
        o.iter()
            .find(|r| r.region == "trunk" && r.view == view)
            .unwrap()
            .signed_mm
    };
    assert!(trunk("facing") < -10.0, "{o:?}");
    assert!(trunk("away") > 10.0, "{o:?}");
}

/// The tape-measure girth of a section curve: its hull's perimeter in the plane.
fn girth(l: &bodyfit::geometry::section::SectionLoop, plane: &SectionPlane) -> f64 {
    let pts: Vec<[f64; 2]> = l.points.iter().map(|q| plane.project(q)).collect();
    polygon_perimeter(&convex_hull_2d(&pts))
}

/// Ramanujan's perimeter of an ellipse with semi-axes `a`, `b`.
fn ramanujan(a: f64, b: f64) -> f64 {
    let h = ((a - b) / (a + b)).powi(2);
    PI * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()))
}

#[test]
fn girths_of_a_cylinder_and_an_elliptic_prism() {
    // A cylinder of radius 100: its section is a 256-gon, perimeter 2 pi r to 1e-4.
    let (p, f) = prism(&ellipse(100.0, 100.0, 256), 400.0, 8);
    let plane = SectionPlane::horizontal(123.0);
    let loops = plane_section(&p, &f, &plane);
    assert_eq!(loops.len(), 1);
    assert!(loops[0].closed);
    assert!((girth(&loops[0], &plane) / (2.0 * PI * 100.0) - 1.0).abs() < 1e-4);
    // An elliptic prism (150 x 100 mm semi-axes): Ramanujan's perimeter.
    let (p, f) = prism(&ellipse(150.0, 100.0, 512), 400.0, 8);
    let plane = SectionPlane::horizontal(250.0);
    let loops = plane_section(&p, &f, &plane);
    assert!((girth(&loops[0], &plane) / ramanujan(150.0, 100.0) - 1.0).abs() < 1e-4);
    // A tilted plane through the cylinder: an ellipse with semi-axes r and r / cos(t).
    let (p, f) = prism(&ellipse(100.0, 100.0, 512), 1000.0, 20);
    let t = 30f64.to_radians();
    let plane = SectionPlane::through(
        &Vec3::new(0.0, 0.0, 500.0),
        &Vec3::new(t.sin(), 0.0, t.cos()),
    );
    let loops = plane_section(&p, &f, &plane);
    assert!((girth(&loops[0], &plane) / ramanujan(100.0 / t.cos(), 100.0) - 1.0).abs() < 1e-3);
}

#[test]
fn a_concave_section_reads_its_convex_hull_and_separate_bodies_separate_curves() {
    // A 200 x 200 mm square with a 100 x 100 mm notch: the tape spans the notch.
    let ring = [
        [0.0, 0.0],
        [200.0, 0.0],
        [200.0, 200.0],
        [150.0, 200.0],
        [150.0, 100.0],
        [50.0, 100.0],
        [50.0, 200.0],
        [0.0, 200.0],
    ];
    let shifted: Vec<[f64; 2]> = ring.iter().map(|q| [q[0] - 100.0, q[1] - 100.0]).collect();
    let (p, f) = prism(&shifted, 300.0, 3);
    let loops = plane_section(&p, &f, &SectionPlane::horizontal(150.0));
    assert_eq!(loops.len(), 1);
    let pts: Vec<[f64; 2]> = loops[0].points.iter().map(|q| [q.x, q.y]).collect();
    assert!((polygon_perimeter(&convex_hull_2d(&pts)) - 800.0).abs() < 1e-6);
    assert!(
        (loops[0].length() - 1000.0).abs() < 1e-6,
        "the curve itself follows the notch"
    );
    // Two cylinders side by side (a leg each): two curves.
    let (mut p, mut f) = prism(&ellipse(60.0, 60.0, 64), 300.0, 3);
    let (q, g) = prism(&ellipse(60.0, 60.0, 64), 300.0, 3);
    let off = p.len() as u32;
    p.extend(q.iter().map(|v| v + Vec3::new(200.0, 0.0, 0.0)));
    f.extend(g.iter().map(|t| t.map(|i| i + off)));
    assert_eq!(
        plane_section(&p, &f, &SectionPlane::horizontal(100.0)).len(),
        2
    );
}

fn broad() -> bodyfit::model::SScape {
    bodyfit::model::read_model(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/models/broad.npz"),
    )
    .unwrap()
}

#[test]
fn measurements_of_true_bodies_are_an_adults_and_the_floor_is_small() {
    let model = broad();
    let top = Topology::of(&model);
    for id in ["F1", "M2"] {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fixtures/kinect")
            .join(id);
        let t = bodyfit::io::read_mesh(&dir.join("truth_rest.ply")).unwrap();
        let m = measure(&top, &t.positions).unwrap().measurements;
        let subject: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("subject.json")).unwrap()).unwrap();
        let stature = subject["stature_mm"].as_f64().unwrap();
        // The template keeps the generated body's top of the head and soles to a few mm.
        assert!(
            (m.stature_mm - stature).abs() < 15.0,
            "{id}: stature {} vs {stature}",
            m.stature_mm
        );
        for (name, v, lo, hi) in [
            // Measured: F1 (a slim 1.56 m woman) chest 635, waist 651, hip 820, thigh 487,
            // neck 265, upper arm 244, crotch 628, arm 439, shoulders 347 mm.
            ("chest", m.chest_girth_mm, 600.0, 1400.0),
            ("waist", m.waist_girth_mm, 550.0, 1300.0),
            ("hip", m.hip_girth_mm, 750.0, 1400.0),
            ("thigh", m.thigh_girth_left_mm, 380.0, 800.0),
            ("neck", m.neck_girth_mm, 240.0, 480.0),
            ("upper arm", m.upper_arm_girth_left_mm, 200.0, 450.0),
            ("crotch height", m.crotch_height_mm, 580.0, 950.0),
            ("arm length", m.arm_length_left_mm, 380.0, 700.0),
            ("shoulder breadth", m.shoulder_breadth_mm, 300.0, 480.0),
        ] {
            assert!(
                (lo..hi).contains(&v),
                "{id}: {name} {v} mm outside {lo}-{hi}"
            );
        }
        assert!(
            m.waist_girth_mm < m.hip_girth_mm,
            "{id}: waist {} hip {}",
            m.waist_girth_mm,
            m.hip_girth_mm
        );
        assert!((m.thigh_girth_left_mm / m.thigh_girth_right_mm - 1.0).abs() < 0.1);
        assert!((m.arm_length_left_mm / m.arm_length_right_mm - 1.0).abs() < 0.1);
        // The floor: the truth projected onto the model's 50 components (measured on the six
        // fixtures: volume within 0.9%, chest / waist / hip within 24 mm).
        let proj = oracle_projection(&model, &t.positions, model.n_components()).unwrap();
        let truth = Truth::new(
            &top,
            Body {
                rest: &t.positions,
                posed: Vec::new(),
            },
        )
        .unwrap();
        let e = compare(
            &top,
            &Body {
                rest: &proj,
                posed: Vec::new(),
            },
            &truth,
        )
        .unwrap();
        assert!(
            e.volume_error_percent.abs() < 1.5,
            "{id}: floor volume {}",
            e.volume_error_percent
        );
        assert!(
            e.chest.girth_mm.abs() < 30.0
                && e.waist.girth_mm.abs() < 30.0
                && e.hip.girth_mm.abs() < 30.0
        );
        // And the truth against itself is exact.
        let z = compare(
            &top,
            &Body {
                rest: &t.positions,
                posed: Vec::new(),
            },
            &truth,
        )
        .unwrap();
        assert_eq!(z.volume_error_percent, 0.0);
        assert_eq!(z.waist.girth_mm, 0.0);
    }
}

#[test]
fn arms_are_kept_out_of_torso_girths_in_every_posture() {
    let model = broad();
    let top = Topology::of(&model);
    let rest = measure(&top, &model.posed(&[], &model.zero_pose())).unwrap();
    for posture in Posture::ALL {
        let mut pose = model.zero_pose();
        let a = apply(posture, &[0.0; 25], &mut Rng::new(3));
        pose.angles.copy_from_slice(&a[1..]);
        let p = model.posed(&[], &pose);
        let m = measure(&top, &p).unwrap();
        // A hand on the hip would add 100-300 mm to the hip or waist girth; what changes is
        // the torso's own skinning near the shoulders and hips (measured with the learned
        // joints: chest -6.9 / +7.9 / -1.8 mm with the arms down, on the hips, forward;
        // with the feet apart the legs turned about the hip joints move the hip section
        // itself, +44.9 mm, where no arm is near it).
        for (name, a, b) in [
            (
                "chest",
                m.sections.chest.girth_mm,
                rest.sections.chest.girth_mm,
            ),
            (
                "waist",
                m.sections.waist.girth_mm,
                rest.sections.waist.girth_mm,
            ),
            ("hip", m.sections.hip.girth_mm, rest.sections.hip.girth_mm),
        ] {
            let bound = if posture == Posture::FeetApart && name == "hip" {
                60.0
            } else {
                40.0
            };
            assert!(
                (a - b).abs() < bound,
                "{}: {name} girth {a:.1} vs {b:.1} mm in the A-pose",
                posture.name()
            );
        }
    }
}

#[test]
fn postures_put_the_limbs_where_they_say() {
    let model = broad();
    let lm = |p: &[Vec3], n: &str| p[model.landmark(n).unwrap() as usize];
    let wrist = |p: &[Vec3], side: &str| {
        0.5 * (lm(p, &format!("{side} Radial Styloid")) + lm(p, &format!("{side} Ulnar Styloid")))
    };
    let posed = |posture: Posture| {
        let mut pose = model.zero_pose();
        let a = apply(posture, &[0.0; 25], &mut Rng::new(1));
        pose.angles.copy_from_slice(&a[1..]);
        model.posed(&[], &pose)
    };
    let a = posed(Posture::APose);
    let down = posed(Posture::ArmsDown);
    let fwd = posed(Posture::ArmsForward);
    let hips = posed(Posture::HandsOnHips);
    let feet = posed(Posture::FeetApart);
    for side in ["Lt.", "Rt."] {
        // Arms down: the wrists come 150+ mm closer to the body's midline.
        assert!(
            wrist(&down, side).x.abs() < wrist(&a, side).x.abs() - 150.0,
            "{side} arms down"
        );
        // Arms forward: the wrists move forward (-y) and up.
        assert!(
            wrist(&fwd, side).y < wrist(&a, side).y - 80.0,
            "{side} arms forward"
        );
        // Hands on hips: wrists within 110 mm of the iliac crest (measured 96: the styloids
        // at the wrist joint, the hand on the hip below), elbows out to the side.
        let crest = lm(&hips, &format!("{side} Iliocristale"));
        let d = (wrist(&hips, side) - crest).norm();
        assert!(
            d < 110.0,
            "{side} hands on hips: wrist {d:.0} mm from the iliac crest"
        );
        assert!(lm(&hips, &format!("{side} Olecranon")).x.abs() > crest.x.abs() + 100.0);
        // Feet apart: the ankles go out by 60+ mm.
        let ankle = |p: &[Vec3]| lm(p, &format!("{side} Lateral Malleolus")).x.abs();
        assert!(ankle(&feet) > ankle(&a) + 60.0, "{side} feet apart");
    }
}

#[test]
fn the_template_measures_a_body_as_its_full_resolution_mesh_does() {
    // Generated bodies (the fixtures' F1 and M1, needs the wheel) measured on the template
    // (6,500 vertices on the MakeHuman body's surface) and on the full-resolution body
    // itself, with the same definitions: the full mesh takes the template's landmarks and
    // each vertex the part of the nearest template vertex.
    use bodyfit::geometry::nearest::PointIndex;
    let g = bodyfit::population::dataset::Generator::load(
        &bodyfit::makehuman::wheel::default_wheel_path(),
    )
    .unwrap();
    let model = broad();
    let top = Topology::of(&model);
    assert_eq!(model.n_vertices(), g.template.len());
    let subjects = bodyfit::population::capture::fixture_subjects(&g, 4242).unwrap();
    for (id, s, _) in subjects
        .iter()
        .filter(|(id, _, _)| id == "F1" || id == "M1")
    {
        let body = s.body(&g.assets, &g.rig).unwrap();
        let coarse = g.template.restrict(&body.positions);
        let index = PointIndex::new(&coarse).unwrap();
        // The full-resolution surface with the template's vertices among its own (the body
        // refined at its edges' midpoints), so that it takes the same landmark points.
        let (fine, fine_faces, at) = g
            .template
            .refined_body(&body.positions, &g.assets.body_faces);
        let full_top = Topology {
            faces: &fine_faces,
            landmarks: &g
                .template
                .landmarks
                .iter()
                .map(|(n, t)| (n.clone(), at[*t as usize]))
                .collect::<Vec<_>>(),
            parts: fine.iter().map(|p| top.parts[index.nearest(p).0]).collect(),
            regions: Vec::new(),
            omphalion: top.omphalion.map(|v| at[v as usize]),
        };
        let a = measure(&top, &coarse).unwrap().measurements;
        let b = measure(&full_top, &fine).unwrap().measurements;
        let (av, bv) = (
            serde_json::to_value(&a).unwrap(),
            serde_json::to_value(&b).unwrap(),
        );
        // Measured on template v2: every measurement within 1.3 mm (the stature 1.3 mm short,
        // the crown lying between the template's head vertices; the chest 0.6 mm short).
        for (name, x) in av.as_object().unwrap() {
            let (x, y) = (x.as_f64().unwrap(), bv[name].as_f64().unwrap());
            assert!(
                (x - y).abs() < 2.0,
                "{id} {name}: template {x:.1}, full resolution {y:.1} mm"
            );
        }
        assert!(body.positions.len() > 2 * coarse.len() - 500);
    }
}
