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
