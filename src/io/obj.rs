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

/// What an OBJ file has given so far.
#[derive(Default)]
struct ObjParts {
    positions: Vec<Vec3>,
    colors: Vec<[u8; 3]>,
    any_color: bool,
    vn: Vec<Vec3>,
    n_vt: usize,
    faces: Vec<[u32; 3]>,
    /// Each vertex's normal (an index into `vn`), from the faces that name one.
    vert_normal: Vec<Option<u32>>,
}

/// The numbers of a statement's arguments.
fn numbers(path: &Path, line_no: usize, it: std::str::SplitWhitespace) -> Result<Vec<f64>> {
    it.map(|t| {
        t.parse::<f64>()
            .map_err(|_| Error::parse(path, line_no, format!("expected a number, found {t:?}")))
    })
    .collect()
}

/// An OBJ index `s` (1-based, or negative: from the end) among `count`, 0-based.
fn resolve_index(
    path: &Path,
    line_no: usize,
    tok: &str,
    s: &str,
    count: usize,
    what: &str,
) -> Result<u32> {
    let k: i64 = s
        .parse()
        .map_err(|_| Error::parse(path, line_no, format!("bad {what} index {s:?} in {tok:?}")))?;
    let idx = if k > 0 { k - 1 } else { count as i64 + k };
    if k == 0 || idx < 0 || idx >= count as i64 {
        return Err(Error::parse(
            path,
            line_no,
            format!("{what} index {k} out of range (1..={count})"),
        ));
    }
    Ok(idx as u32)
}

impl ObjParts {
    /// `v x y z [r g b]`.
    fn vertex(&mut self, path: &Path, line_no: usize, it: std::str::SplitWhitespace) -> Result<()> {
        let v = numbers(path, line_no, it)?;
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
        self.positions.push(p);
        self.vert_normal.push(None);
        if v.len() >= 6 {
            self.any_color = true;
            let c = |x: f64| (x * 255.0).round().clamp(0.0, 255.0) as u8;
            self.colors.push([c(v[3]), c(v[4]), c(v[5])]);
        } else {
            self.colors.push([255, 255, 255]);
        }
        Ok(())
    }

    /// `f v[/t[/n]] ...`: a polygon, fan-triangulated; the normals it names go to its vertices.
    fn face(&mut self, path: &Path, line_no: usize, it: std::str::SplitWhitespace) -> Result<()> {
        let mut corners: Vec<(u32, Option<u32>)> = Vec::new();
        for tok in it {
            let mut parts = tok.split('/');
            let v = resolve_index(
                path,
                line_no,
                tok,
                parts.next().unwrap_or(""),
                self.positions.len(),
                "vertex",
            )?;
            if let Some(t) = parts.next() {
                if !t.is_empty() {
                    resolve_index(path, line_no, tok, t, self.n_vt, "texture")?;
                }
            }
            let n = match parts.next() {
                Some(n) if !n.is_empty() => Some(resolve_index(
                    path,
                    line_no,
                    tok,
                    n,
                    self.vn.len(),
                    "normal",
                )?),
                _ => None,
            };
            corners.push((v, n));
        }
        if corners.len() < 3 {
            return Err(Error::parse(path, line_no, "face has fewer than 3 corners"));
        }
        for &(v, n) in &corners {
            if n.is_some() {
                self.vert_normal[v as usize] = n;
            }
        }
        for k in 1..corners.len() - 1 {
            self.faces
                .push([corners[0].0, corners[k].0, corners[k + 1].0]);
        }
        Ok(())
    }

    /// The mesh: normals when every vertex has one.
    fn into_mesh(self) -> Mesh {
        let normals = if !self.positions.is_empty() && self.vert_normal.iter().all(|n| n.is_some())
        {
            Some(
                self.vert_normal
                    .iter()
                    .map(|n| self.vn[n.unwrap_or(0) as usize])
                    .collect(),
            )
        } else {
            None
        };
        Mesh {
            positions: self.positions,
            normals,
            colors: self.any_color.then_some(self.colors),
            faces: self.faces,
        }
    }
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
    let mut m = ObjParts::default();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.split('#').next().unwrap_or("").trim();
        let mut it = line.split_whitespace();
        let Some(key) = it.next() else { continue };
        match key {
            "v" => m.vertex(path, line_no, it)?,
            "vn" => {
                let v = numbers(path, line_no, it)?;
                if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
                    return Err(Error::parse(path, line_no, "normal needs 3 finite numbers"));
                }
                m.vn.push(Vec3::new(v[0], v[1], v[2]));
            }
            "vt" => m.n_vt += 1,
            "f" => m.face(path, line_no, it)?,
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
    Ok(m.into_mesh())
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
