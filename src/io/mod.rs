//! File formats at the bottom of the stack: meshes (PLY, OBJ), arrays (NPY/NPZ), MATLAB
//! level-5 files, and atomic output.

pub mod atomic;
pub mod mat5;
pub mod npy;
pub mod obj;
pub mod output;
pub mod ply;
pub mod units;

use crate::error::{Error, Result};
use crate::geometry::Mesh;
use std::path::Path;

/// Read a mesh or point cloud by extension (`.ply` or `.obj`).
pub fn read_mesh(path: &Path) -> Result<Mesh> {
    match ext(path).as_str() {
        "ply" => ply::read_ply(path),
        "obj" => obj::read_obj(path),
        e => Err(Error::parse(
            path,
            0,
            format!("unknown mesh extension {e:?} (expected .ply or .obj)"),
        )),
    }
}

/// A path as it goes into a JSON report: its lossy UTF-8 form (a path that is not UTF-8
/// gets U+FFFD where its bytes do not decode; serde would refuse it).
pub fn path_for_json(p: &Path) -> String {
    p.to_string_lossy().into_owned()
}

/// The length unit a mesh file states in its header, if any: a PLY `comment units: U` (as
/// bodyfit writes it; `comment units U` too) before `end_header`, or an OBJ `# units: U`
/// among its leading comments. Reads at most the first 64 KiB.
pub fn stated_units(path: &Path) -> Option<String> {
    use std::io::Read;
    let mut head = Vec::new();
    std::fs::File::open(path)
        .ok()?
        .take(64 << 10)
        .read_to_end(&mut head)
        .ok()?;
    let text = String::from_utf8_lossy(&head);
    let e = ext(path);
    for line in text.lines() {
        let line = line.trim();
        let rest = match e.as_str() {
            "ply" if line == "end_header" => return None,
            "ply" => line.strip_prefix("comment"),
            "obj" if !line.starts_with('#') && !line.is_empty() => return None,
            "obj" => line.strip_prefix('#'),
            _ => return None,
        };
        if let Some(u) = rest.and_then(ply::units_in_comment) {
            return Some(u.to_string());
        }
    }
    None
}

/// Write a mesh by extension (`.ply`: binary little endian, or `.obj`), atomically, with a
/// units comment.
pub fn write_mesh(path: &Path, mesh: &Mesh, units: &str) -> Result<()> {
    match ext(path).as_str() {
        "ply" => ply::write_ply(
            path,
            mesh,
            &ply::PlyWriteOptions {
                units: units.into(),
                ..Default::default()
            },
        ),
        "obj" => obj::write_obj(path, mesh, units),
        e => Err(Error::parse(
            path,
            0,
            format!("unknown mesh extension {e:?} (expected .ply or .obj)"),
        )),
    }
}

fn ext(path: &Path) -> String {
    path.extension()
        .map(|e| e.to_string_lossy().to_lowercase())
        .unwrap_or_default()
}
