//! Virtual sensors: noise statistics, geometry against the true surface, pixel counts
//! against an independent z-buffer, file conventions and bad input.

use bodyfit::geometry::Vec3;
use bodyfit::model::synthetic::synthetic_model;
use bodyfit::sensor::camera::{CameraPose, Intrinsics};
use bodyfit::sensor::depth::DepthFrame;
use bodyfit::sensor::kinect::{render, v1_depth_step, v1_disparity, v1_sigma_z, KinectProfile};
use bodyfit::sensor::scene::{Plane, Scene};
use std::path::Path;

fn camera_at(d_mm: f64) -> CameraPose {
    // Looking along +y at a wall d mm away.
    CameraPose::look_at(
        Vec3::new(0.0, -d_mm, 1000.0),
        Vec3::new(0.0, 0.0, 1000.0),
        Vec3::new(0.0, 0.0, 1.0),
    )
}

fn wall_scene() -> Scene {
    Scene::new(
        &[],
        &[],
        vec![Plane {
            normal: Vec3::new(0.0, -1.0, 0.0),
            offset: 0.0,
        }],
    )
}

fn central(f: &DepthFrame) -> Vec<f64> {
    let mut v = Vec::new();
    for y in f.height / 4..3 * f.height / 4 {
        for x in f.width / 4..3 * f.width / 4 {
            let d = f.at(x, y);
            if d > 0.0 {
                v.push(d as f64);
            }
        }
    }
    v
}

#[test]
fn v1_depths_on_a_flat_wall_take_only_lattice_values() {
    let scene = wall_scene();
    for z in [1.0, 2.0, 2.5, 3.0] {
        let r = render(
            &scene,
            &KinectProfile::v1(),
            &camera_at(z * 1000.0),
            true,
            7,
        );
        let v = central(&r.depth);
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
        // 0.5 units of disparity noise, then rounding to an integer (uniform, variance 1/12).
        let model = v1_sigma_z(z) * (1.0f64 + 4.0 / 12.0).sqrt();
        assert!(
            (sd / model - 1.0).abs() < 0.2,
            "at {z} m: sd {sd} m, model {model} m"
        );
        assert!((mean - z).abs() < 3.0 * model, "at {z} m: mean {mean}");
        // Every depth is 1 / (3 - 2.85e-3 k) for an integer k: the raw disparity is an integer.
        let off = v
            .iter()
            .map(|&d| (v1_disparity(d) - v1_disparity(d).round()).abs())
            .fold(0.0, f64::max);
        assert!(off < 0.01, "v1 depths are off the integer lattice ({off})");
        // So the distinct depths are one lattice step apart: 11 mm at 2 m, 26 mm at 3 m.
        let mut distinct: Vec<f64> = v.clone();
        distinct.sort_by(f64::total_cmp);
        distinct.dedup_by(|a, b| (*a - *b).abs() < 1e-5);
        let min_gap = distinct
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let step = v1_depth_step(z);
        assert!(
            min_gap > 0.9 * step,
            "at {z} m: depths {min_gap} m apart, the lattice step is {step} m"
        );
        assert!(
            distinct.len() >= 3 && distinct.len() <= 12,
            "at {z} m: {} distinct depths",
            distinct.len()
        );
    }
    let r = render(&scene, &KinectProfile::v2(), &camera_at(2000.0), true, 7);
    let v = central(&r.depth);
    let on_lattice = v
        .iter()
        .filter(|&&d| (v1_disparity(d) - v1_disparity(d).round()).abs() < 0.01)
        .count();
    assert!(on_lattice < v.len() / 10, "v2 should not be quantised");
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    let model = bodyfit::sensor::kinect::v2_sigma_mm(2.0, 0.0) / 1000.0;
    assert!(
        (sd / model - 1.0).abs() < 0.2,
        "v2 at 2 m: sd {sd}, model {model}"
    );
}

#[test]
fn an_exact_sensor_reads_true_depths_and_still_misses_what_it_cannot_see() {
    // A wall at 3 m: every depth 3 m, where a v1 reads steps 26 mm apart.
    let exact = KinectProfile::v1().exact();
    let r = render(&wall_scene(), &exact, &camera_at(3000.0), true, 7);
    let v = central(&r.depth);
    assert!(!v.is_empty());
    let worst = v.iter().map(|d| (d - 3.0).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-5, "depths up to {worst} m off the wall");
    // A person: each pixel the exact frame reads holds the noiseless frame's depth there;
    // the pixels beyond the grazing limit and in the projector's shadow stay unread.
    let (_, _, scene) = person_scene();
    let cam = camera_at(2500.0);
    let truth = render(&scene, &KinectProfile::v1(), &cam, false, 1);
    let read = render(&scene, &exact, &cam, true, 1);
    let (mut n_truth, mut n_read) = (0, 0);
    for i in 0..truth.label.len() {
        n_truth += usize::from(truth.label[i] == 1);
        if read.label[i] == 1 {
            n_read += 1;
            assert_eq!(truth.label[i], 1, "pixel {i}: the person where nothing is");
            let d = (read.depth.depth[i] - truth.depth.depth[i]).abs();
            assert!(d < 1e-6, "pixel {i}: {d} m off the true depth");
        }
    }
    assert!(
        n_read < n_truth && n_read as f64 > 0.8 * n_truth as f64,
        "{n_read} of the noiseless frame's {n_truth} person pixels read"
    );
}

fn person_scene() -> (Vec<Vec3>, Vec<[u32; 3]>, Scene) {
    let m = synthetic_model(0, 1);
    let pts = m.posed(&[], &m.zero_pose());
    let scene = Scene::new(&pts, &m.faces, Scene::room(1200.0));
    (pts, m.faces.clone(), scene)
}

#[test]
fn noiseless_frames_back_project_onto_the_true_surface() {
    let (pts, faces, scene) = person_scene();
    let cam = camera_at(2500.0);
    let prof = KinectProfile::v1();
    let r = render(&scene, &prof, &cam, false, 1);
    let dir = tempfile::tempdir().unwrap();
    let exr = dir.path().join("f.exr");
    r.depth.write_exr(&exr).unwrap();
    let back = DepthFrame::read_exr(&exr).unwrap();
    assert_eq!(back, r.depth, "EXR round trip is exact");
    let mask: Vec<bool> = r.label.iter().map(|&l| l == 1).collect();
    let (cloud, _) = back.to_points(&prof.intrinsics, Some(&mask));
    assert!(cloud.len() > 5000);
    let world: Vec<Vec3> = cloud.positions.iter().map(|p| cam.to_world(p)).collect();
    // Exact distance to the surface (brute force over all triangles) for every 10th point.
    use bodyfit::geometry::nearest::closest_point_on_triangle;
    let worst = world
        .iter()
        .step_by(10)
        .map(|q| {
            faces
                .iter()
                .map(|f| {
                    (closest_point_on_triangle(
                        q,
                        &pts[f[0] as usize],
                        &pts[f[1] as usize],
                        &pts[f[2] as usize],
                    ) - q)
                        .norm()
                })
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max);
    assert!(
        worst < 0.5,
        "back-projected points are up to {worst} mm off the surface"
    );
    // Normals point to the camera.
    let n = cloud.normals.unwrap();
    let towards = n
        .iter()
        .zip(&cloud.positions)
        .filter(|(n, p)| n.dot(p) < 0.0)
        .count();
    assert!(towards as f64 > 0.99 * n.len() as f64);
}

/// An independent count: rasterise the person's triangles with a z-buffer against the
/// background planes and count the pixels where the person is in front.
fn zbuffer_person_pixels(
    pts: &[Vec3],
    faces: &[[u32; 3]],
    k: &Intrinsics,
    cam: &CameraPose,
    scene: &Scene,
) -> usize {
    let mut z = vec![f64::INFINITY; k.width * k.height];
    for f in faces {
        let c: Vec<Vec3> = f.iter().map(|&i| cam.to_camera(&pts[i as usize])).collect();
        let p: Vec<(f64, f64)> = c.iter().map(|q| k.project(q).unwrap()).collect();
        let (x0, x1) = (
            p.iter().map(|a| a.0).fold(f64::INFINITY, f64::min),
            p.iter().map(|a| a.0).fold(f64::NEG_INFINITY, f64::max),
        );
        let (y0, y1) = (
            p.iter().map(|a| a.1).fold(f64::INFINITY, f64::min),
            p.iter().map(|a| a.1).fold(f64::NEG_INFINITY, f64::max),
        );
        let area = (p[1].0 - p[0].0) * (p[2].1 - p[0].1) - (p[2].0 - p[0].0) * (p[1].1 - p[0].1);
        if area.abs() < 1e-12 {
            continue;
        }
        for y in (y0.ceil().max(0.0) as usize)..=(y1.floor().min(k.height as f64 - 1.0) as usize) {
            for x in (x0.ceil().max(0.0) as usize)..=(x1.floor().min(k.width as f64 - 1.0) as usize)
            {
                let (px, py) = (x as f64, y as f64);
                let w0 = ((p[1].0 - px) * (p[2].1 - py) - (p[2].0 - px) * (p[1].1 - py)) / area;
                let w1 = ((p[2].0 - px) * (p[0].1 - py) - (p[0].0 - px) * (p[2].1 - py)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < 0.0 || w1 < 0.0 || w2 < 0.0 {
                    continue;
                }
                // Perspective-correct depth: interpolate 1/z.
                let inv = w0 / c[0].z + w1 / c[1].z + w2 / c[2].z;
                let depth = 1.0 / inv;
                let i = y * k.width + x;
                z[i] = z[i].min(depth);
            }
        }
    }
    let mut count = 0;
    for y in 0..k.height {
        for x in 0..k.width {
            let zi = z[y * k.width + x];
            if !zi.is_finite() {
                continue;
            }
            // The background plane depth along this pixel's ray.
            let dir = cam.rotation * k.ray(x as f64, y as f64).normalize();
            let bg = scene
                .planes
                .iter()
                .filter_map(|pl| {
                    let den = pl.normal.dot(&dir);
                    let t = (pl.offset - pl.normal.dot(&cam.position)) / den;
                    (den.abs() > 1e-12 && t > 0.0)
                        .then(|| cam.to_camera(&(cam.position + dir * t)).z)
                })
                .fold(f64::INFINITY, f64::min);
            if zi < bg {
                count += 1;
            }
        }
    }
    count
}

#[test]
fn person_pixel_count_matches_an_independent_zbuffer() {
    let (pts, faces, scene) = person_scene();
    let cam = camera_at(2500.0);
    let prof = KinectProfile::v1();
    let r = render(&scene, &prof, &cam, false, 1);
    let ours = r.label.iter().filter(|&&l| l == 1).count();
    let theirs = zbuffer_person_pixels(&pts, &faces, &prof.intrinsics, &cam, &scene);
    let rel = (ours as f64 - theirs as f64).abs() / theirs as f64;
    assert!(
        rel < 0.01,
        "ray cast {ours} vs z-buffer {theirs} person pixels"
    );
}

#[test]
fn png_frames_hold_millimetres() {
    let (_, _, scene) = person_scene();
    let cam = camera_at(2500.0);
    let r = render(&scene, &KinectProfile::v1(), &cam, true, 3);
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("f.png");
    r.depth.write_png(&png, 1000.0).unwrap();
    // Any PNG decoder: 16-bit grey, values in mm.
    let img = image::open(&png).unwrap();
    assert_eq!(img.color(), image::ColorType::L16);
    let g = img.into_luma16();
    let (u, v) = (320u32, 240u32);
    let mm = g.get_pixel(u, v).0[0] as f64;
    let m = r.depth.at(u as usize, v as usize) as f64;
    assert!(
        m > 0.0 && (mm - m * 1000.0).abs() <= 0.5,
        "{mm} mm vs {m} m"
    );
    let back = DepthFrame::read_png(&png, 1000.0).unwrap();
    assert!((back.at(320, 240) as f64 - m).abs() < 0.0006);
    // TUM-style scale.
    r.depth.write_png(&png, 5000.0).unwrap();
    let back = DepthFrame::read_png(&png, 5000.0).unwrap();
    assert!((back.at(320, 240) as f64 - m).abs() < 0.00011);
}

fn err<T: std::fmt::Debug>(r: bodyfit::Result<T>) -> String {
    r.expect_err("expected an error").to_string()
}

#[test]
fn bad_depth_input_gives_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p8 = dir.path().join("eight.png");
    image::GrayImage::new(4, 4).save(&p8).unwrap();
    let e = err(DepthFrame::read_png(&p8, 1000.0));
    assert!(e.contains("eight.png") && e.contains("16-bit"), "{e}");
    let rgb = dir.path().join("rgb.png");
    image::RgbImage::new(4, 4).save(&rgb).unwrap();
    let e = err(DepthFrame::read_png(&rgb, 1000.0));
    assert!(e.contains("rgb.png") && e.contains("Rgb8"), "{e}");
    let junk = dir.path().join("junk.png");
    std::fs::write(&junk, b"\x89PNG\r\n\x1a\nnope").unwrap();
    assert!(err(DepthFrame::read_png(&junk, 1000.0)).contains("junk.png"));
    // An EXR whose only channels hold integers.
    let exr_path = dir.path().join("int.exr");
    {
        use exr::prelude::*;
        let ch = AnyChannel::new("ID", FlatSamples::U32(vec![1u32; 16]));
        let layer = Layer::new(
            (4, 4),
            LayerAttributes::named("ids"),
            Encoding::UNCOMPRESSED,
            AnyChannels::sort(SmallVec::from_vec(vec![ch])),
        );
        Image::from_layer(layer).write().to_file(&exr_path).unwrap();
    }
    let e = err(DepthFrame::read_exr(&exr_path));
    assert!(e.contains("int.exr") && e.contains("integers"), "{e}");
    // Intrinsics that do not match, a frame with no reading.
    let k = Intrinsics::kinect_v1();
    let small = DepthFrame::new(4, 4);
    let e = err(small.check(Path::new("f.png"), &k));
    assert!(e.contains("4x4") && e.contains("640x480"), "{e}");
    let empty = DepthFrame::new(640, 480);
    let e = err(empty.check(Path::new("empty.png"), &k));
    assert!(
        e.contains("empty.png") && e.contains("no valid depth"),
        "{e}"
    );
    let ij = dir.path().join("k.json");
    std::fs::write(
        &ij,
        br#"{"width": 640, "height": 480, "intrinsic_matrix": [0, 0, 0, 0, 500, 0, 320, 240, 1]}"#,
    )
    .unwrap();
    let e = err(Intrinsics::read(&ij));
    assert!(e.contains("k.json") && e.contains("unusable"), "{e}");
    std::fs::write(&ij, br#"{"width": 640}"#).unwrap();
    assert!(err(Intrinsics::read(&ij)).contains("intrinsic_matrix"));
    let k2 = dir.path().join("k2.json");
    Intrinsics::kinect_v2().write(&k2).unwrap();
    assert_eq!(Intrinsics::read(&k2).unwrap(), Intrinsics::kinect_v2());
}

#[test]
fn lnd_files_round_trip_with_missing_landmarks() {
    use bodyfit::sensor::lnd::{encode_lnd, parse_lnd};
    let lms = vec![
        ("Sellion".to_string(), Some(Vec3::new(1.5, -2.25, 1650.125))),
        ("Rt. Acromion".to_string(), None),
    ];
    let text = encode_lnd("S1", &lms);
    let back = parse_lnd(Path::new("a.lnd"), &text).unwrap();
    assert_eq!(back[0].0, "Sellion");
    assert!((back[0].1.unwrap() - lms[0].1.unwrap()).norm() < 1e-3);
    assert_eq!(back[1], ("Rt. Acromion".to_string(), None));
    // The reference release's example lines.
    let real = "SUBJECT_ID = x\nAUX =\n 1   0   1   45.05   33.25  -25.88  518.00 Sellion\n29   6 11095  342.30   39.66  193.44  340.00 Rt. Acromion\n73   0   0     0.0  92.965  35.635    -262 Crotch\nEND =\n";
    let r = parse_lnd(Path::new("r.lnd"), real).unwrap();
    assert_eq!(r.len(), 3);
    assert_eq!(r[1].0, "Rt. Acromion");
    assert_eq!(r[2].1.unwrap(), Vec3::new(92.965, 35.635, -262.0));
    let e = parse_lnd(Path::new("b.lnd"), "AUX =\n1 0 0 x 1 2 3 Sellion\nEND =\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("b.lnd, line 2"), "{e}");
    assert!(parse_lnd(Path::new("c.lnd"), "AUX =\n")
        .unwrap_err()
        .to_string()
        .contains("END"));
}

#[test]
fn landmark_json_units_are_read_and_checked() {
    use bodyfit::sensor::lnd::parse_landmarks;
    let p = std::path::Path::new("lm.json");
    let mm = parse_landmarks(
        p,
        br#"{"units": "mm", "landmarks": {"Sellion": [10, -20, 2500]}}"#,
        true,
    )
    .unwrap();
    let m = parse_landmarks(
        p,
        br#"{"units": "m", "landmarks": {"Sellion": [0.01, -0.02, 2.5]}}"#,
        true,
    )
    .unwrap();
    let none = parse_landmarks(p, br#"{"landmarks": {"Sellion": [10, -20, 2500]}}"#, true).unwrap();
    let (a, b, c) = (mm[0].1.unwrap(), m[0].1.unwrap(), none[0].1.unwrap());
    assert!(
        (a - b).norm() < 1e-9 && (a - c).norm() < 1e-9,
        "{a} {b} {c}"
    );
    let e = parse_landmarks(p, br#"{"units": "inch", "landmarks": {}}"#, true)
        .unwrap_err()
        .to_string();
    assert!(e.contains("lm.json") && e.contains("units"), "{e}");
}

#[test]
fn open3d_intrinsic_json_depth_scale_and_trunc_are_honoured() {
    let (_, _, scene) = person_scene();
    let r = render(&scene, &KinectProfile::v1(), &camera_at(2500.0), true, 3);
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("depth.png");
    // A RealSense L515-style frame: 4000 units per metre, the scale in Open3D's
    // `intrinsic.json` beside it (the name its recorders write).
    r.depth.write_png(&png, 4000.0).unwrap();
    let k = Intrinsics::kinect_v1();
    let mut j = serde_json::to_value(k.to_json()).unwrap();
    j["depth_scale"] = 4000.0.into();
    std::fs::write(dir.path().join("intrinsic.json"), j.to_string()).unwrap();
    let c = DepthFrame::read_with_camera(&png, None, None).unwrap();
    assert_eq!(c.intrinsics, k);
    assert!(c.notes.is_empty(), "{:?}", c.notes);
    let m = r.depth.at(320, 240) as f64;
    assert!(m > 2.0 && (c.frame.at(320, 240) as f64 - m).abs() < 0.0002);
    // A flag overrides the file's scale.
    let c = DepthFrame::read_with_camera(&png, None, Some(1000.0)).unwrap();
    assert!((c.frame.at(320, 240) as f64 - 4.0 * m).abs() < 0.001);
    // depth_trunc (metres) drops the depths beyond it, and says how many.
    j["depth_trunc"] = 2.6.into();
    std::fs::write(dir.path().join("intrinsic.json"), j.to_string()).unwrap();
    let c = DepthFrame::read_with_camera(&png, None, None).unwrap();
    let beyond = r
        .depth
        .depth
        .iter()
        .filter(|&&d| f64::from(d) > 2.6)
        .count();
    assert!(beyond > 1000);
    assert_eq!(c.frame.valid_count(), r.depth.valid_count() - beyond);
    assert!(
        c.notes.len() == 1 && c.notes[0].contains(&format!("{beyond} depths beyond")),
        "{:?}",
        c.notes
    );
    // `intrinsics.json` wins over `intrinsic.json`.
    Intrinsics::kinect_v2()
        .write(&dir.path().join("intrinsics.json"))
        .unwrap();
    let e = err(DepthFrame::read_with_camera(&png, None, None));
    assert!(e.contains("640x480") && e.contains("512x424"), "{e}");
    // No file at all: the sensor assumed by the frame's size is named.
    let lone = tempfile::tempdir().unwrap();
    let png2 = lone.path().join("f.png");
    r.depth.write_png(&png2, 1000.0).unwrap();
    let c = DepthFrame::read_with_camera(&png2, None, None).unwrap();
    assert_eq!(c.intrinsics, Intrinsics::kinect_v1());
    assert!(
        c.notes.len() == 1
            && c.notes[0].contains("assumed the Kinect v1")
            && c.notes[0].contains("f.png"),
        "{:?}",
        c.notes
    );
    let odd = DepthFrame::new(320, 240);
    odd.write_png(&png2, 1000.0).unwrap();
    let e = err(DepthFrame::read_with_camera(&png2, None, None));
    assert!(
        e.contains("f.png") && e.contains("320x240") && e.contains("--intrinsics"),
        "{e}"
    );
}

#[test]
fn intrinsics_that_are_not_a_pinhole_matrix_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let ij = dir.path().join("k.json");
    let read = |m: &str| {
        std::fs::write(
            &ij,
            format!(r#"{{"width": 640, "height": 480, "intrinsic_matrix": {m}}}"#),
        )
        .unwrap();
        Intrinsics::read(&ij)
    };
    assert_eq!(
        read("[594.21, 0, 0, 0, 591.04, 0, 339.31, 242.74, 1]").unwrap(),
        Intrinsics::kinect_v1()
    );
    let e = err(read("[594.21, 0, 339.31, 0, 591.04, 242.74, 0, 0, 1]"));
    assert!(
        e.contains("k.json") && e.contains("row-major") && e.contains("transpose"),
        "{e}"
    );
    let e = err(read("[594.21, 0, 0, 2.5, 591.04, 0, 339.31, 242.74, 1]"));
    assert!(e.contains("skew"), "{e}");
    let e = err(read("[594.21, 0, 0, 0, 591.04, 0, 339.31, 242.74, 2]"));
    assert!(e.contains("not a pinhole matrix"), "{e}");
    let e = err(read("[594.21, 0, 0, 0, 591.04, 0, 3393.1, 242.74, 1]"));
    assert!(
        e.contains("principal point") && e.contains("outside"),
        "{e}"
    );
    std::fs::write(
        &ij,
        r#"{"width": 640, "height": 480, "intrinsic_matrix": [594.21, 0, 0, 0, 591.04, 0, 339.31, 242.74, 1], "depth_scale": -1}"#,
    )
    .unwrap();
    let e = err(Intrinsics::read(&ij));
    assert!(e.contains("depth_scale") && e.contains("positive"), "{e}");
}

#[test]
fn devices_and_pipes_are_read_only_up_to_the_limit() {
    // `/dev/zero` reports a length of 0 and never ends: the reader stops at the limit.
    let dir = tempfile::tempdir().unwrap();
    let link = dir.path().join("intrinsics.json");
    std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
    let e = err(Intrinsics::read(&link));
    assert!(
        e.contains("intrinsics.json") && e.contains("more than the limit"),
        "{e}"
    );
}

#[test]
fn a_frame_s_noise_counts_the_depth_lattice() {
    use bodyfit::fit::reconstruct::{frame_noise_mm, target};
    use bodyfit::fit::segment::segment_frame;
    let (_, _, scene) = person_scene();
    let noise = |prof: KinectProfile, d_mm: f64| {
        let r = render(&scene, &prof, &camera_at(d_mm), true, 3);
        let s = segment_frame(Path::new("frame.png"), &r.depth, &prof.intrinsics).unwrap();
        let t = target(&s, true, 8).unwrap();
        let n = (frame_noise_mm(&t, &s), t.surface_noise_mm());
        eprintln!(
            "{:?} at {d_mm} mm: noise {:.2}, spread {:.2} mm",
            prof.version, n.0, n.1
        );
        n
    };
    // A Kinect v1 at 3.3 m reads depths 31 mm apart: s.d. 9 mm from the lattice alone, where
    // the smoothed surface's spread about its local planes reads almost nothing (each
    // neighbourhood lies within one step). At 2.5 m the two agree (5.1 mm from the lattice).
    let (far, far_spread) = noise(KinectProfile::v1(), 3300.0);
    let step = 1000.0 * v1_depth_step(3.3) / 12f64.sqrt();
    assert!((far - step).abs() < 0.15 * step, "{far} vs {step}");
    assert!(far_spread < 0.5 * far, "{far_spread} vs {far}");
    let (near, _) = noise(KinectProfile::v1(), 2500.0);
    assert!((3.5..6.5).contains(&near), "{near}");
    // A Kinect v2's depths are not on a lattice: its noise is its spread.
    let (v2, v2_spread) = noise(KinectProfile::v2(), 3300.0);
    assert!(v2 == v2_spread && v2 < 3.5, "{v2} vs {v2_spread}");
}
