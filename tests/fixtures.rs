//! The committed recordings: they regenerate byte for byte, and they are what they say.

use bodyfit::io::read_mesh;
use bodyfit::sensor::camera::Intrinsics;
use bodyfit::sensor::depth::DepthFrame;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures")
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}

#[test]
fn record_regenerates_the_committed_fixtures_byte_for_byte() {
    let out = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_bodyfit");
    let o = std::process::Command::new(bin)
        .args(["record", "--out"])
        .arg(out.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for sub in ["kinect", "scans"] {
        let ours = files(&out.path().join(sub));
        let committed = files(&root().join(sub));
        assert_eq!(ours.len(), committed.len(), "{sub}: file count");
        for (a, b) in ours.iter().zip(&committed) {
            assert_eq!(
                a.strip_prefix(out.path()).unwrap(),
                b.strip_prefix(root()).unwrap()
            );
            assert!(
                std::fs::read(a).unwrap() == std::fs::read(b).unwrap(),
                "{} differs from a fresh `bodyfit record`",
                b.display()
            );
        }
    }
}

#[test]
fn truth_meshes_overlay_their_frames() {
    for id in ["F1", "M2"] {
        let dir = root().join("kinect").join(id);
        let k = Intrinsics::read(&dir.join("intrinsics.json")).unwrap();
        for frame in ["front", "back"] {
            let f = DepthFrame::read_png(&dir.join(format!("{frame}.png")), 1000.0).unwrap();
            f.check(&dir.join(format!("{frame}.png")), &k).unwrap();
            let mut truth = read_mesh(&dir.join(format!("truth_{frame}.ply"))).unwrap();
            truth.compute_normals();
            let normals = truth.normals.clone().unwrap();
            // Project the true vertices: where the frame reads the person, depth and vertex
            // agree to sensor noise for the vertices nearest the camera.
            let mut close = 0;
            let mut total = 0;
            for (p, n) in truth.positions.iter().zip(&normals) {
                // Vertices facing the camera squarely (the far side is hidden).
                if n.dot(&p.normalize()) > -0.5 {
                    continue;
                }
                let Some((u, v)) = k.project(p) else { continue };
                let (u, v) = (u.round() as usize, v.round() as usize);
                if u >= k.width || v >= k.height {
                    continue;
                }
                let d = f.at(u, v) as f64 * 1000.0;
                if d > 0.0 && (d - p.z).abs() < 300.0 {
                    total += 1;
                    if (d - p.z).abs() < 30.0 {
                        close += 1;
                    }
                }
            }
            assert!(
                total > 1000 && close as f64 > 0.85 * total as f64,
                "{id} {frame}: {close} of {total}"
            );
        }
    }
}

#[test]
fn recorded_people_stand_on_the_floor() {
    // Each frame's true body, taken to the world frame by the recording's own camera pose
    // (subject.json): its lowest point on the floor (z = 0), as a person stands. (Both feet
    // are not always on it: the population's bodies are not symmetric, and on some one leg
    // is longer than the other: one of F2's feet is 94 mm above the other in her standard
    // posture.)
    for id in ["F1", "F2", "F3", "M1", "M2", "M3"] {
        let dir = root().join("kinect").join(id);
        let s: serde_json::Value =
            serde_json::from_slice(&std::fs::read(dir.join("subject.json")).unwrap()).unwrap();
        let m = &s["sensor"]["camera_to_world_mm"];
        let z_row: [f64; 4] = std::array::from_fn(|c| m[2][c].as_f64().unwrap());
        for frame in ["front", "back"] {
            let truth = read_mesh(&dir.join(format!("truth_{frame}.ply"))).unwrap();
            let low = truth
                .positions
                .iter()
                .map(|p| z_row[0] * p.x + z_row[1] * p.y + z_row[2] * p.z + z_row[3])
                .fold(f64::INFINITY, f64::min);
            // The template's vertices are a subset of the rendered mesh's: the lowest of
            // them is on the floor or a little above it.
            assert!(
                (-0.5..3.0).contains(&low),
                "{id} {frame}: the lowest point {low:.1} mm above the floor"
            );
        }
    }
}
