//! The Helten et al. (2013) capture, virtually: per subject a front and a back Kinect frame
//! (the person turns around between them and stands a little differently) and a laser scan in
//! the standard posture, with the true meshes, so results can be checked against truth.

use crate::error::{Error, Result};
use crate::geometry::{Mesh, Vec3};
use crate::io::atomic::{write_bytes_atomic, write_json_atomic};
use crate::io::ply::{write_ply, PlyWriteOptions};
use crate::makehuman::body::Body;
use crate::model::skeleton::skin;
use crate::model::Pose;
use crate::population::dataset::Generator;
use crate::population::sampler::{sample, Population, Subject};
use crate::rng::Rng;
use crate::sensor::camera::CameraPose;
use crate::sensor::kinect::{render, KinectProfile, KinectVersion};
use crate::sensor::lnd::{encode_json, encode_lnd, Landmarks};
use crate::sensor::scanner::LaserScanner;
use crate::sensor::scene::Scene;
use std::path::Path;

/// Capture settings.
#[derive(Clone, Debug, serde::Serialize)]
pub struct CaptureSettings {
    pub kinect: KinectVersion,
    /// Distance from the sensor to the person (mm, horizontal).
    pub distance_mm: f64,
    /// Sensor height above the floor (mm).
    pub sensor_height_mm: f64,
    /// The point the sensor looks at, height above the floor (mm).
    pub look_at_height_mm: f64,
    /// The wall behind the person (mm behind the person's position).
    pub wall_behind_mm: f64,
    /// S.d. of the per-frame change of arm and leg angles (radians).
    pub pose_change_rad: f64,
    /// How far the person turns between the front and the back frame (degrees; about 180,
    /// with 0.05 rad of noise on top).
    pub back_turn_deg: f64,
    /// The sensor made exact ([`KinectProfile::exact`]): the frames without the device's
    /// noise, its unseen parts kept.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub exact_sensor: bool,
    /// A body beyond the MakeHuman sampler: the true surface displaced along its normals by
    /// a smooth random field of this scale (mm; 0: none), [`displace_smoothly`].
    #[serde(skip_serializing_if = "is_zero")]
    pub displacement_mm: f64,
    /// Refuse a frame in which part of the person falls outside the image or the sensor's
    /// range ([`check_in_view`]); `bodyfit record` sets it (at 5 m a v1 frame is empty).
    #[serde(skip)]
    pub require_in_view: bool,
}

fn is_zero(x: &f64) -> bool {
    *x == 0.0
}

/// Displace a body along its vertex normals by a smooth random field: the sum of 16
/// Gaussian bumps centred on random body vertices, each of width (s.d.) 60-160 mm and
/// height `scale_mm` x N(0, 1); the joints stay. Every MakeHuman body is a linear
/// combination of the same few hundred targets, so a space learned from them holds any
/// other; a field like this one is not in their span (a few mm to a few cm at 10 mm).
pub fn displace_smoothly(body: &mut Body, faces: &[[u32; 3]], scale_mm: f64, seed: u64) {
    let mut rng = Rng::new(seed ^ 0xd15);
    let n = body.positions.len();
    let bumps: Vec<(Vec3, f64, f64)> = (0..16)
        .map(|_| {
            let c = body.positions[rng.below(n)];
            let sd = rng.range(60.0, 160.0);
            (c, sd, scale_mm * rng.normal())
        })
        .collect();
    let normals = crate::geometry::mesh::vertex_normals(&body.positions, faces);
    for (p, nrm) in body.positions.iter_mut().zip(&normals) {
        let d: f64 = bumps
            .iter()
            .map(|(c, sd, h)| h * (-(*p - c).norm_squared() / (2.0 * sd * sd)).exp())
            .sum();
        *p += nrm * d;
    }
}

impl Default for CaptureSettings {
    fn default() -> Self {
        CaptureSettings {
            kinect: KinectVersion::V1,
            distance_mm: 2500.0,
            sensor_height_mm: 1000.0,
            look_at_height_mm: 700.0,
            wall_behind_mm: 1200.0,
            pose_change_rad: 0.06,
            back_turn_deg: 180.0,
            exact_sensor: false,
            displacement_mm: 0.0,
            require_in_view: false,
        }
    }
}

impl CaptureSettings {
    /// The sensor's pose (camera-to-world); the person stands at the origin.
    pub fn camera(&self) -> CameraPose {
        CameraPose::look_at(
            Vec3::new(0.0, -self.distance_mm, self.sensor_height_mm),
            Vec3::new(0.0, 0.0, self.look_at_height_mm),
            Vec3::new(0.0, 0.0, 1.0),
        )
    }
}

/// Joints whose angles change between frames: shoulders, elbows and the legs' rotation
/// about their own axis. The legs' flexion and spread stay as they are: either alone tips
/// the foot (3 degrees lift a toe or a heel by about 13 mm), and a person standing keeps
/// the feet flat on the floor.
const MOVING: [usize; 10] = [12, 13, 14, 15, 17, 18, 19, 20, 22, 23];

/// A posed body: full resolution (for rendering) and template topology (truth), world mm.
pub struct Posed {
    pub full: Vec<Vec3>,
    pub template: Vec<Vec3>,
}

/// Pose a generated body with joint `angles` (25, radians), turned by `yaw` about the
/// vertical axis through its root and moved by `offset` (mm).
pub fn pose_body(g: &Generator, body: &Body, angles: &[f64], yaw: f64, offset: Vec3) -> Posed {
    let skel = body.skeleton();
    let mut pose = Pose::zero(25);
    pose.angles.copy_from_slice(&angles[1..]);
    pose.rotation = Vec3::new(0.0, 0.0, yaw);
    // The root rotates about its own centre; keep it above the origin.
    let root = body.joints[skel.root];
    pose.translation = offset - Vec3::new(root.x, root.y, 0.0);
    let flat = |p: &[Vec3]| -> Vec<f64> { p.iter().flat_map(|q| q.iter().copied()).collect() };
    let full = skin(
        &skel,
        &g.rig.weights,
        &flat(&body.positions),
        &body.joints,
        &pose,
    );
    // The posed body's own template vertices (a template vertex that is the midpoint of a
    // body edge stays on the posed surface; skinning it with mean weights would not).
    let template = g.template.restrict(&full);
    Posed { full, template }
}

/// Move a posed body up or down so that its lowest point touches the floor (z = 0), as a
/// person stands: a frame's change of leg angles would otherwise leave the feet floating
/// above the floor or sunk into it by up to 20 mm, which no depth fit (held on the floor
/// it sees) should be judged against.
pub fn stand_on_floor(posed: &mut Posed) {
    let low = posed.full.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    if low.is_finite() {
        for p in posed.full.iter_mut().chain(posed.template.iter_mut()) {
            p.z -= low;
        }
    }
}

fn write_mesh_mm(
    path: &Path,
    positions: Vec<Vec3>,
    faces: &[[u32; 3]],
    comment: &str,
) -> Result<()> {
    let mesh = Mesh::new(positions, faces.to_vec());
    write_ply(
        path,
        &mesh,
        &PlyWriteOptions {
            comments: vec![comment.into()],
            ..Default::default()
        },
    )
}

/// Points of a raw laser scan per template vertex (78,000 for the 6,500-vertex template).
/// A laser scan is denser than the 3x subsample registration works on: the paper's quality
/// measure takes each registered vertex's nearest scan point, and on a scan of only 3x the
/// template (a sample every ~10 mm) the true surface itself scores 84% of vertices below
/// 10 mm, at 12x 92% (`bodyfit quality` of `truth.ply` against `scan.ply`).
pub const RAW_SCAN_POINTS_PER_VERTEX: usize = 12;

/// Landmarks of a posed template body, with `noise_mm` and a fraction `missing` left out.
pub fn landmarks_of(
    g: &Generator,
    template: &[Vec3],
    rng: &mut Rng,
    noise_mm: f64,
    missing: f64,
) -> Landmarks {
    g.template
        .landmarks
        .iter()
        .map(|(n, v)| {
            let p = template[*v as usize]
                + Vec3::new(rng.normal(), rng.normal(), rng.normal()) * noise_mm;
            (
                n.clone(),
                if rng.uniform() < missing {
                    None
                } else {
                    Some(p)
                },
            )
        })
        .collect()
}

/// Scan a subject in its standard posture with the virtual laser scanner and write
/// `scan.ply` (points + normals, mm), `scan.lnd`, `landmarks.json` and `truth.ply` (the true
/// surface in template topology: the exact registration) into `dir`.
pub fn record_scan(g: &Generator, s: &Subject, dir: &Path, seed: u64, points: usize) -> Result<()> {
    record_scan_of(g, s, &s.body(&g.assets, &g.rig)?, dir, seed, points)
}

/// [`record_scan`] for a body already generated from `s`.
fn record_scan_of(
    g: &Generator,
    s: &Subject,
    body: &Body,
    dir: &Path,
    seed: u64,
    points: usize,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let posed = pose_body(g, body, &s.angles, 0.0, Vec3::zeros());
    let scene = Scene::new(&posed.full, &g.assets.body_faces, Vec::new());
    let scan = LaserScanner::default().scan(&scene, seed, points);
    write_ply(
        &dir.join("scan.ply"),
        &scan,
        &PlyWriteOptions {
            comments: vec![format!("bodyfit virtual laser scan of {}", s.id)],
            ..Default::default()
        },
    )?;
    let mut rng = Rng::new(seed ^ 0x1a9d);
    let lms = landmarks_of(g, &posed.template, &mut rng, 2.0, 0.1);
    write_bytes_atomic(&dir.join("scan.lnd"), encode_lnd(&s.id, &lms).as_bytes())?;
    write_bytes_atomic(&dir.join("landmarks.json"), encode_json(&lms).as_bytes())?;
    write_mesh_mm(
        &dir.join("truth.ply"),
        posed.template,
        &g.template.faces,
        "true surface in template topology (exact registration), world frame",
    )?;
    Ok(())
}

/// The 14 landmarks "placed by hand" on each recorded depth frame (the paper placed 14 on
/// each depth and laser scan): joints a person can click on a front or a back view.
pub const DEPTH_LANDMARKS: [&str; 14] = [
    "Lt. Acromion",
    "Rt. Acromion",
    "Lt. Olecranon",
    "Rt. Olecranon",
    "Lt. Ulnar Styloid",
    "Rt. Ulnar Styloid",
    "Lt. Trochanterion",
    "Rt. Trochanterion",
    "Lt. Femoral Lateral Epicn",
    "Rt. Femoral Lateral Epicn",
    "Lt. Lateral Malleolus",
    "Rt. Lateral Malleolus",
    "Lt. Tragion",
    "Rt. Tragion",
];

/// S.d. (mm, per axis) of a hand-placed depth landmark about the true vertex.
pub const DEPTH_LANDMARK_NOISE_MM: f64 = 10.0;

/// Record one Helten-style subject into `dir`: `front`/`back` `.png`/`.exr`, their
/// `*_landmarks.json` (see [`DEPTH_LANDMARKS`]), `truth_*.ply`, `intrinsics.json`,
/// `subject.json`, `truth_rest.ply` and the laser scan in `laser/`. Returns what the frames
/// cut off, with [`CaptureSettings::require_in_view`] (see [`check_in_view`]).
pub fn record_subject(
    g: &Generator,
    s: &Subject,
    id: &str,
    set: &CaptureSettings,
    dir: &Path,
    seed: u64,
) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut body = s.body(&g.assets, &g.rig)?;
    if set.displacement_mm > 0.0 {
        displace_smoothly(&mut body, &g.assets.body_faces, set.displacement_mm, seed);
    }
    let mut rng = Rng::new(seed);
    let mut prof = KinectProfile::of(set.kinect);
    if set.exact_sensor {
        prof = prof.exact();
    }
    let cam = set.camera();
    let frame_angles = |rng: &mut Rng| {
        let mut a = s.angles.clone();
        for &j in &MOVING {
            a[j] += set.pose_change_rad * rng.normal();
        }
        a
    };
    let planes = Scene::room(set.wall_behind_mm);
    let mut frames = serde_json::Map::new();
    let mut notes = Vec::new();
    for (name, base_yaw) in [("front", 0.0), ("back", set.back_turn_deg.to_radians())] {
        let angles = frame_angles(&mut rng);
        let yaw = base_yaw + 0.05 * rng.normal();
        let offset = Vec3::new(60.0 * rng.normal(), 60.0 * rng.normal(), 0.0);
        let mut posed = pose_body(g, &body, &angles, yaw, offset);
        stand_on_floor(&mut posed);
        if set.require_in_view {
            let cut = check_in_view(&posed.template, &cam, &prof, set)
                .map_err(|e| Error::invalid(format!("{id}, {name} frame: {e}")))?;
            notes.extend(cut.map(|c| format!("{id}, {name} frame: {c}")));
        }
        let scene = Scene::new(&posed.full, &g.assets.body_faces, planes.clone());
        let r = render(&scene, &prof, &cam, true, rng.next_u64());
        r.depth
            .write_png(&dir.join(format!("{name}.png")), 1000.0)?;
        r.depth.write_exr(&dir.join(format!("{name}.exr")))?;
        // The person mask a sensor SDK gives beside its depth (a body-index frame): the
        // pixels whose reading is the person's surface.
        crate::sensor::depth::Mask {
            width: r.depth.width,
            height: r.depth.height,
            person: r.label.iter().map(|&l| l == 1).collect(),
        }
        .write_png(&dir.join(format!("{name}_mask.png")))?;
        let in_cam: Vec<Vec3> = posed.template.iter().map(|p| cam.to_camera(p)).collect();
        let mut lrng = Rng::new(seed ^ 0x14 ^ (base_yaw > 0.0) as u64);
        let lms: Landmarks = DEPTH_LANDMARKS
            .iter()
            .filter_map(|n| {
                let v = g.template.landmarks.iter().find(|(m, _)| m == n)?.1;
                let noise = Vec3::new(lrng.normal(), lrng.normal(), lrng.normal());
                Some((
                    n.to_string(),
                    Some(in_cam[v as usize] + noise * DEPTH_LANDMARK_NOISE_MM),
                ))
            })
            .collect();
        write_mesh_mm(
            &dir.join(format!("truth_{name}.ply")),
            in_cam,
            &g.template.faces,
            &format!(
                "true body as seen by the {name} frame, camera frame (x right, y down, z forward)"
            ),
        )?;
        write_bytes_atomic(
            &dir.join(format!("{name}_landmarks.json")),
            encode_json(&lms).as_bytes(),
        )?;
        frames.insert(
            name.into(),
            serde_json::json!({"yaw_rad": yaw, "offset_mm": [offset.x, offset.y, offset.z], "angles_rad": angles,
                "person_pixels": r.label.iter().filter(|&&l| l == 1).count()}),
        );
    }
    let k = prof.intrinsics;
    k.write(&dir.join("intrinsics.json"))?;
    let rest = g.template.restrict(&body.positions);
    write_mesh_mm(
        &dir.join("truth_rest.ply"),
        rest,
        &g.template.faces,
        "true body in the rest A-pose, world frame (z up, feet on z = 0)",
    )?;
    record_scan_of(
        g,
        s,
        &body,
        &dir.join("laser"),
        seed ^ 0x77,
        3 * g.template.len(),
    )?;
    let meta = serde_json::json!({
        "id": id, "source_subject": s.id, "sex": s.sex, "age_years": s.age_years,
        "stature_mm": s.target_stature_mm, "phenotype": s.phenotype, "local_modifiers": s.locals.len(),
        "standard_posture_angles_rad": s.angles,
        "units": {"frames_png": "mm (depth scale 1000 per metre, 0 = none)", "frames_exr": "m (0 = none)", "meshes": "mm"},
        "sensor": {"profile": prof, "settings": set, "camera_to_world_mm": cam.matrix(), "intrinsics": k.to_json()},
        "frames": frames,
        "seed": seed,
    });
    write_json_atomic(&dir.join("subject.json"), &meta)?;
    Ok(notes)
}

/// Whether the whole person (`body`: world mm) lies inside `prof`'s image and range as seen
/// from `cam`: an error naming what falls outside (the head or the feet beyond the top or
/// the bottom edge, a side, the range limit) and the setting to change when the person is
/// beyond the range or more than a tenth of the body is outside the image; a note saying
/// what is cut when less is.
pub fn check_in_view(
    body: &[Vec3],
    cam: &CameraPose,
    prof: &KinectProfile,
    set: &CaptureSettings,
) -> Result<Option<String>> {
    let k = prof.intrinsics;
    let pts: Vec<Vec3> = body.iter().map(|p| cam.to_camera(p)).collect();
    let (near, far) = pts.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.z), b.max(p.z))
    });
    let range = format!(
        "the {:?} sensor's range is {:.1}-{:.1} m",
        prof.version, prof.min_range_m, prof.max_range_m
    );
    if far > 1000.0 * prof.max_range_m {
        return Err(Error::invalid(format!(
            "at --distance-mm {:.0} the person reaches {:.2} m from the sensor, and {range}: no reading; record nearer",
            set.distance_mm,
            far / 1000.0
        )));
    }
    if near < 1000.0 * prof.min_range_m {
        return Err(Error::invalid(format!(
            "at --distance-mm {:.0} the person comes to {:.2} m from the sensor, and {range}; record farther",
            set.distance_mm,
            near / 1000.0
        )));
    }
    let (w, h) = (k.width as f64, k.height as f64);
    let mut out = [0usize; 4];
    for p in &pts {
        let Some((u, v)) = k.project(p) else {
            out[0] += 1;
            continue;
        };
        // v grows downwards: above the top edge is the head's side of a standing person.
        if v < 0.0 {
            out[0] += 1;
        } else if v >= h {
            out[1] += 1;
        } else if u < 0.0 {
            out[2] += 1;
        } else if u >= w {
            out[3] += 1;
        }
    }
    let edges: Vec<String> = [
        "top edge (the head)",
        "bottom edge (the feet)",
        "left edge",
        "right edge",
    ]
    .iter()
    .zip(out)
    .filter(|(_, n)| *n > 0)
    .map(|(e, n)| format!("{n} beyond the {e}"))
    .collect();
    if edges.is_empty() {
        return Ok(None);
    }
    let outside: usize = out.iter().sum();
    let what = format!(
        "at --distance-mm {:.0} ({}x{} image) {outside} of the body's {} vertices fall outside the frame: {}",
        set.distance_mm,
        k.width,
        k.height,
        pts.len(),
        edges.join(", ")
    );
    // A crown or a toe cut by the edge is how real frames come; a tenth of the body is not
    // a recording of the person.
    if outside * 10 > pts.len() {
        return Err(Error::invalid(format!(
            "{what}; record farther (a v1 sees a whole adult from about 2.4 m, a v2 from 2 m)"
        )));
    }
    Ok(Some(what))
}

/// The six recorded subjects of `kinect/` for a seed: `(id, subject, sensor seed)`, ids
/// F1.. and M1.. in sampling order by sex, as [`record_all`] names and seeds them (a test
/// recording them again with other sensor settings uses the same).
pub fn fixture_subjects(g: &Generator, seed: u64) -> Result<Vec<(String, Subject, u64)>> {
    let subjects = sample(Population::Broad, 6, seed, &g.assets, &g.rig)?;
    let (mut nf, mut nm) = (0, 0);
    Ok(subjects
        .into_iter()
        .enumerate()
        .map(|(k, s)| {
            let id = if s.sex == "female" {
                nf += 1;
                format!("F{nf}")
            } else {
                nm += 1;
                format!("M{nm}")
            };
            (id, s, seed.wrapping_add(k as u64 * 101))
        })
        .collect())
}

/// Record every fixture: `kinect/{F1,F2,F3,M1,M2,M3}` (broad-population subjects of a seed
/// no model was learned from) and `scans/S01..` (`n_scans` raw scans for registration, of
/// `scan_points` points each; 0: [`RAW_SCAN_POINTS_PER_VERTEX`] per template vertex).
/// Returns what the frames cut off (see [`record_subject`]).
pub fn record_all(
    g: &Generator,
    out: &Path,
    set: &CaptureSettings,
    seed: u64,
    n_scans: usize,
    scan_points: usize,
) -> Result<Vec<String>> {
    let mut notes = Vec::new();
    for (id, s, sensor_seed) in fixture_subjects(g, seed)? {
        notes.extend(record_subject(
            g,
            &s,
            &id,
            set,
            &out.join("kinect").join(&id),
            sensor_seed,
        )?);
    }
    let scans = sample(Population::Broad, n_scans, seed ^ 0x5ca5, &g.assets, &g.rig)?;
    let mut manifest = String::new();
    for (k, s) in scans.iter().enumerate() {
        let id = format!("S{:02}", k + 1);
        record_scan(
            g,
            s,
            &out.join("scans").join(&id),
            seed.wrapping_add(1000 + k as u64),
            if scan_points > 0 {
                scan_points
            } else {
                RAW_SCAN_POINTS_PER_VERTEX * g.template.len()
            },
        )?;
        manifest += &format!("{id}/scan.ply {id}/scan.lnd {id}/truth.ply\n");
    }
    write_bytes_atomic(&out.join("scans").join("manifest.txt"), manifest.as_bytes())?;
    Ok(notes)
}
