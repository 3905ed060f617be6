//! File formats at the bottom of the stack: meshes (PLY, OBJ), arrays (NPY/NPZ), MATLAB
//! level-5 files, and atomic output.

pub mod atomic;
pub mod mat5;
pub mod npy;
pub mod obj;
pub mod ply;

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
