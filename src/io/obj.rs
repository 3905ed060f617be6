//! Wavefront OBJ meshes.
//!
//! Reading understands `v x y z [w] [r g b]` (colours as floats in 0..1, a common
//! extension), `vn`, `vt` (ignored), and `f` with `a`, `a/t`, `a/t/n` and `a//n` corners,
//! negative (relative) indices and polygons (fan-triangulated). Groups, objects, materials
//! and smoothing lines are ignored. A vertex gets a normal when a face corner names one.

use crate::error::{Error, Result};
use crate::geometry::{Mesh, Vec3};
use crate::io::atomic::{read_limited, write_atomic};
use std::io::Write;
use std::path::Path;

/// Largest OBJ file read (bytes).
pub const MAX_OBJ_BYTES: u64 = 4 << 30;

/// Read an OBJ file.
pub fn read_obj(path: &Path) -> Result<Mesh> {
    let data = read_limited(path, MAX_OBJ_BYTES)?;
    parse_obj(path, &data)
}

/// Parse OBJ bytes; `path` is used in error messages only.
pub fn parse_obj(path: &Path, data: &[u8]) -> Result<Mesh> {
    let text = std::str::from_utf8(data).map_err(|e| {
        let line = data[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count()
            + 1;
        Error::parse(path, line, "not UTF-8 text")
    })?;
    let mut positions: Vec<Vec3> = Vec::new();
    let mut colors: Vec<[u8; 3]> = Vec::new();
    let mut any_color = false;
    let mut vn: Vec<Vec3> = Vec::new();
    let mut n_vt = 0usize;
    let mut faces: Vec<[u32; 3]> = Vec::new();
    let mut vert_normal: Vec<Option<u32>> = Vec::new();
    let mut corners: Vec<(u32, Option<u32>)> = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut it = line.split_whitespace();
        let Some(key) = it.next() else { continue };
        let nums = |it: std::str::SplitWhitespace| -> Result<Vec<f64>> {
            it.map(|t| {
                t.parse::<f64>().map_err(|_| {
                    Error::parse(path, line_no, format!("expected a number, found {t:?}"))
                })
            })
            .collect()
        };
        match key {
            "v" => {
                let v = nums(it)?;
                if v.len() < 3 {
                    return Err(Error::parse(
                        path,
                        line_no,
                        "vertex has fewer than 3 coordinates",
                    ));
                }
                let p = Vec3::new(v[0], v[1], v[2]);
                if !crate::geometry::mesh::all_finite(&p) {
                    return Err(Error::parse(
                        path,
                        line_no,
                        "vertex has a non-finite coordinate",
                    ));
                }
                positions.push(p);
                vert_normal.push(None);
                if v.len() >= 6 {
                    any_color = true;
                    let c = |x: f64| (x * 255.0).round().clamp(0.0, 255.0) as u8;
                    colors.push([c(v[3]), c(v[4]), c(v[5])]);
                } else {
                    colors.push([255, 255, 255]);
                }
            }
            "vn" => {
                let v = nums(it)?;
                if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                    return Err(Error::parse(path, line_no, "normal needs 3 finite numbers"));
                }
                vn.push(Vec3::new(v[0], v[1], v[2]));
            }
            "vt" => n_vt += 1,
            "f" => {
                corners.clear();
                for tok in it {
                    let mut parts = tok.split('/');
                    let resolve = |s: &str, count: usize, what: &str| -> Result<u32> {
                        let k: i64 = s.parse().map_err(|_| {
                            Error::parse(
                                path,
                                line_no,
                                format!("bad {what} index {s:?} in {tok:?}"),
                            )
                        })?;
                        let idx = if k > 0 { k - 1 } else { count as i64 + k };
                        if k == 0 || idx < 0 || idx >= count as i64 {
                            return Err(Error::parse(
                                path,
                                line_no,
                                format!("{what} index {k} out of range (1..={count})"),
                            ));
                        }
                        Ok(idx as u32)
                    };
                    let v = resolve(parts.next().unwrap_or(""), positions.len(), "vertex")?;
                    if let Some(t) = parts.next() {
                        if !t.is_empty() {
                            resolve(t, n_vt, "texture")?;
                        }
                    }
                    let n = match parts.next() {
                        Some(n) if !n.is_empty() => Some(resolve(n, vn.len(), "normal")?),
                        _ => None,
                    };
                    corners.push((v, n));
                }
                if corners.len() < 3 {
                    return Err(Error::parse(path, line_no, "face has fewer than 3 corners"));
                }
                for &(v, n) in &corners {
                    if n.is_some() {
                        vert_normal[v as usize] = n;
                    }
                }
                for k in 1..corners.len() - 1 {
                    faces.push([corners[0].0, corners[k].0, corners[k + 1].0]);
                }
            }
            "vp" | "l" | "p" | "o" | "g" | "s" | "usemtl" | "mtllib" | "cstype" | "deg"
            | "curv" | "surf" | "parm" | "end" | "mg" | "lod" => {}
            other => {
                return Err(Error::parse(
                    path,
                    line_no,
                    format!("unknown OBJ statement {other:?}"),
                ))
            }
        }
    }
    let normals = if !positions.is_empty() && vert_normal.iter().all(|n| n.is_some()) {
        Some(
            vert_normal
                .iter()
                .map(|n| vn[n.unwrap_or(0) as usize])
                .collect(),
        )
    } else {
        None
    };
    Ok(Mesh {
        positions,
        normals,
        colors: any_color.then_some(colors),
        faces,
    })
}

/// Write `mesh` as OBJ to `path` atomically, with a `# units: UNITS` comment.
pub fn write_obj(path: &Path, mesh: &Mesh, units: &str) -> Result<()> {
    mesh.validate(&path.display().to_string())?;
    let mut out: Vec<u8> = Vec::new();
    writeln!(out, "# bodyfit\n# units: {units}").ok();
    for (i, p) in mesh.positions.iter().enumerate() {
        match &mesh.colors {
            Some(c) => {
                let c = c[i];
                writeln!(
                    out,
                    "v {} {} {} {} {} {}",
                    p.x,
                    p.y,
                    p.z,
                    c[0] as f64 / 255.0,
                    c[1] as f64 / 255.0,
                    c[2] as f64 / 255.0
                )
                .ok()
            }
            None => writeln!(out, "v {} {} {}", p.x, p.y, p.z).ok(),
        };
    }
    if let Some(ns) = &mesh.normals {
        for n in ns {
            writeln!(out, "vn {} {} {}", n.x, n.y, n.z).ok();
        }
    }
    for t in &mesh.faces {
        let [a, b, c] = t.map(|v| v + 1);
        if mesh.normals.is_some() {
            writeln!(out, "f {a}//{a} {b}//{b} {c}//{c}").ok();
        } else {
            writeln!(out, "f {a} {b} {c}").ok();
        }
    }
    write_atomic(path, |w| w.write_all(&out).map_err(|e| Error::io(path, e)))
}
