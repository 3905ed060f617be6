//! PLY meshes and point clouds: ASCII, binary little endian and binary big endian.
//!
//! Reading understands any element layout: the `vertex` element's `x y z` (required),
//! `nx ny nz` and `red green blue` (uchar, or float in 0..1) properties, and the `face`
//! element's `vertex_indices` (or `vertex_index`) list, with polygons fan-triangulated.
//! Other properties and elements are skipped. Writing emits `x y z [nx ny nz] [red green
//! blue]` and triangles, with a `comment units: ...` line saying the unit of the positions.

use crate::error::{Error, Result};
use crate::geometry::{Mesh, Vec3};
use crate::io::atomic::{read_limited, write_atomic};
use std::io::Write;
use std::path::Path;

/// Largest PLY file read (bytes).
pub const MAX_PLY_BYTES: u64 = 4 << 30;
/// Largest element count accepted in a header.
pub const MAX_ELEMENTS: u64 = 200_000_000;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }
    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }
    fn is_int(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
enum PropKind {
    Scalar(Scalar),
    List(Scalar, Scalar),
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: PropKind,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Ascii,
    BinaryLe,
    BinaryBe,
}

/// How [`write_ply`] encodes a file.
#[derive(Clone, Debug)]
pub struct PlyWriteOptions {
    /// ASCII text instead of binary little endian.
    pub ascii: bool,
    /// Store coordinates as `double` (exact f64 round trip) instead of `float`.
    pub double: bool,
    /// The unit of the positions, written as `comment units: ...`.
    pub units: String,
    /// Further comment lines.
    pub comments: Vec<String>,
}

impl Default for PlyWriteOptions {
    fn default() -> Self {
        PlyWriteOptions {
            ascii: false,
            double: false,
            units: "mm".into(),
            comments: Vec::new(),
        }
    }
}

/// A parsed PLY file: the mesh plus every comment line of the header.
#[derive(Clone, Debug, Default)]
pub struct PlyFile {
    pub mesh: Mesh,
    pub comments: Vec<String>,
}

impl PlyFile {
    /// The unit named by a `comment units: X` line, if any (see [`units_in_comment`]).
    pub fn units(&self) -> Option<&str> {
        self.comments.iter().find_map(|c| units_in_comment(c))
    }
}

/// The unit a header comment's text names: `units: X` (as bodyfit writes it), `units X` or
/// `units = X`; None for any other comment.
pub fn units_in_comment(text: &str) -> Option<&str> {
    let u = text.trim().strip_prefix("units")?;
    let u = u.trim_start_matches([':', ' ', '=']).trim();
    (!u.is_empty()).then_some(u)
}

/// Read a PLY file (see the module docs for what is understood).
pub fn read_ply(path: &Path) -> Result<Mesh> {
    Ok(read_ply_file(path)?.mesh)
}

/// Read a PLY file with its header comments.
pub fn read_ply_file(path: &Path) -> Result<PlyFile> {
    let data = read_limited(path, MAX_PLY_BYTES)?;
    parse_ply(path, &data)
}

/// Parse PLY bytes; `path` is used in error messages only.
pub fn parse_ply(path: &Path, data: &[u8]) -> Result<PlyFile> {
    let (format, elements, comments, body_start, header_lines) = parse_header(path, data)?;
    let body = &data[body_start..];
    // Refuse counts that cannot fit in the file before allocating anything.
    let mut min_bytes: u64 = 0;
    for e in &elements {
        let row_min: u64 = e
            .props
            .iter()
            .map(|p| match (&p.kind, format) {
                (PropKind::Scalar(_), Format::Ascii) => 1,
                (PropKind::List(..), Format::Ascii) => 1,
                (PropKind::Scalar(s), _) => s.size() as u64,
                (PropKind::List(c, _), _) => c.size() as u64,
            })
            .sum::<u64>()
            .max(1);
        min_bytes = min_bytes.saturating_add(row_min.saturating_mul(e.count as u64));
    }
    if min_bytes > body.len() as u64 {
        return Err(Error::parse(
            path,
            0,
            format!(
                "header declares {} but the file has only {} bytes of data (truncated, or wrong counts)",
                elements
                    .iter()
                    .map(|e| format!("{} {}", e.count, e.name))
                    .collect::<Vec<_>>()
                    .join(", "),
                body.len()
            ),
        ));
    }
    let mut reader = match format {
        Format::Ascii => Reader::Ascii(AsciiReader::new(path, body, header_lines)),
        Format::BinaryLe => Reader::Bin(BinReader::new(path, body, false)),
        Format::BinaryBe => Reader::Bin(BinReader::new(path, body, true)),
    };
    let mut mesh = Mesh::default();
    let mut have_vertex = false;
    // A point cloud (no faces) may hold non-finite points, as scanner output does: they are
    // read, and the consumer drops them (`register::Scan::new`, `fit::segment::from_cloud`);
    // in a mesh they are an error here.
    let cloud = !elements.iter().any(|e| e.name == "face" && e.count > 0);
    for e in &elements {
        match e.name.as_str() {
            "vertex" => {
                read_vertices(path, e, &mut reader, &mut mesh, cloud)?;
                have_vertex = true;
            }
            "face" => read_faces(path, e, &mut reader, &mut mesh)?,
            _ => {
                for _ in 0..e.count {
                    reader.start_row()?;
                    for p in &e.props {
                        reader.skip_prop(&p.kind)?;
                    }
                    reader.end_row()?;
                }
            }
        }
    }
    if !have_vertex {
        return Err(Error::parse(path, 0, "no 'vertex' element in the header"));
    }
    let n = mesh.positions.len();
    for (f, t) in mesh.faces.iter().enumerate() {
        if let Some(&v) = t.iter().find(|&&v| v as usize >= n) {
            return Err(Error::parse(
                path,
                0,
                format!("face {f} refers to vertex {v}, but there are only {n} vertices"),
            ));
        }
    }
    Ok(PlyFile { mesh, comments })
}

type Header = (Format, Vec<Element>, Vec<String>, usize, usize);

fn parse_header(path: &Path, data: &[u8]) -> Result<Header> {
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    let mut comments = Vec::new();
    loop {
        if pos >= data.len() {
            return Err(Error::parse(
                path,
                line_no,
                "header ends without 'end_header'",
            ));
        }
        let end = data[pos..]
            .iter()
            .position(|&b| b == b'\n')
            .map(|i| pos + i)
            .unwrap_or(data.len());
        line_no += 1;
        if line_no > 10_000 {
            return Err(Error::parse(
                path,
                line_no,
                "header longer than 10000 lines",
            ));
        }
        let raw = &data[pos..end];
        pos = (end + 1).min(data.len());
        let line = std::str::from_utf8(raw)
            .map_err(|_| Error::parse(path, line_no, "header line is not text"))?
            .trim_end_matches('\r');
        let words: Vec<&str> = line.split_whitespace().collect();
        if line_no == 1 {
            if line.trim() != "ply" {
                return Err(Error::parse(
                    path,
                    1,
                    "not a PLY file (first line is not 'ply')",
                ));
            }
            continue;
        }
        match words.first().copied() {
            None => continue,
            Some("format") => format = Some(parse_format(path, line_no, &words)?),
            Some("comment") | Some("obj_info") => comments.push(
                line.split_once(' ')
                    .map(|x| x.1)
                    .unwrap_or("")
                    .trim()
                    .into(),
            ),
            Some("element") => elements.push(parse_element(path, line_no, &words)?),
            Some("property") => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| Error::parse(path, line_no, "property before any element"))?;
                el.props.push(parse_property(path, line_no, &words)?);
            }
            Some("end_header") => break,
            Some(w) => {
                return Err(Error::parse(
                    path,
                    line_no,
                    format!("unknown header keyword {w:?}"),
                ))
            }
        }
    }
    let format = format.ok_or_else(|| Error::parse(path, line_no, "no 'format' line in header"))?;
    Ok((format, elements, comments, pos, line_no))
}

/// `format ascii|binary_little_endian|binary_big_endian 1.0`.
fn parse_format(path: &Path, line_no: usize, words: &[&str]) -> Result<Format> {
    match words.get(1).copied() {
        Some("ascii") => Ok(Format::Ascii),
        Some("binary_little_endian") => Ok(Format::BinaryLe),
        Some("binary_big_endian") => Ok(Format::BinaryBe),
        other => Err(Error::parse(
            path,
            line_no,
            format!("unknown format {:?}", other.unwrap_or("")),
        )),
    }
}

/// `element NAME COUNT` (at most [`MAX_ELEMENTS`]).
fn parse_element(path: &Path, line_no: usize, words: &[&str]) -> Result<Element> {
    if words.len() != 3 {
        return Err(Error::parse(path, line_no, "expected 'element NAME COUNT'"));
    }
    let count: u64 = words[2]
        .parse()
        .map_err(|_| Error::parse(path, line_no, format!("bad element count {:?}", words[2])))?;
    if count > MAX_ELEMENTS {
        return Err(Error::parse(
            path,
            line_no,
            format!("element count {count} exceeds the limit of {MAX_ELEMENTS}"),
        ));
    }
    Ok(Element {
        name: words[1].into(),
        count: count as usize,
        props: Vec::new(),
    })
}

/// `property TYPE NAME` or `property list COUNT_TYPE ITEM_TYPE NAME`.
fn parse_property(path: &Path, line_no: usize, words: &[&str]) -> Result<Property> {
    let bad = |t: &str| Error::parse(path, line_no, format!("unknown type {t:?}"));
    if words.get(1) == Some(&"list") {
        if words.len() != 5 {
            return Err(Error::parse(
                path,
                line_no,
                "expected 'property list COUNT_TYPE ITEM_TYPE NAME'",
            ));
        }
        let c = Scalar::parse(words[2]).ok_or_else(|| bad(words[2]))?;
        let i = Scalar::parse(words[3]).ok_or_else(|| bad(words[3]))?;
        if !c.is_int() {
            return Err(Error::parse(
                path,
                line_no,
                "list count type must be an integer",
            ));
        }
        Ok(Property {
            name: words[4].into(),
            kind: PropKind::List(c, i),
        })
    } else {
        if words.len() != 3 {
            return Err(Error::parse(path, line_no, "expected 'property TYPE NAME'"));
        }
        let s = Scalar::parse(words[1]).ok_or_else(|| bad(words[1]))?;
        Ok(Property {
            name: words[2].into(),
            kind: PropKind::Scalar(s),
        })
    }
}

enum Reader<'a> {
    Ascii(AsciiReader<'a>),
    Bin(BinReader<'a>),
}

struct AsciiReader<'a> {
    path: &'a Path,
    lines: std::iter::Enumerate<std::str::Split<'a, char>>,
    tokens: Vec<&'a str>,
    next: usize,
    line_no: usize,
    base_line: usize,
    bad_utf8: bool,
}

impl<'a> AsciiReader<'a> {
    fn new(path: &'a Path, body: &'a [u8], header_lines: usize) -> Self {
        let (text, bad_utf8) = match std::str::from_utf8(body) {
            Ok(t) => (t, false),
            Err(e) => (
                std::str::from_utf8(&body[..e.valid_up_to()]).unwrap_or(""),
                true,
            ),
        };
        AsciiReader {
            path,
            lines: text.split('\n').enumerate(),
            tokens: Vec::new(),
            next: 0,
            line_no: header_lines,
            base_line: header_lines,
            bad_utf8,
        }
    }
    fn start_row(&mut self) -> Result<()> {
        loop {
            match self.lines.next() {
                Some((i, l)) => {
                    let l = l.trim();
                    if l.is_empty() {
                        continue;
                    }
                    self.line_no = self.base_line + i + 1;
                    self.tokens = l.split_whitespace().collect();
                    self.next = 0;
                    return Ok(());
                }
                None => {
                    let why = if self.bad_utf8 {
                        "data is not text (binary bytes in an ASCII PLY)"
                    } else {
                        "file ends early (truncated, or the header's counts are wrong)"
                    };
                    return Err(Error::parse(self.path, self.line_no + 1, why));
                }
            }
        }
    }
    fn token(&mut self) -> Result<&'a str> {
        let t = self.tokens.get(self.next).copied().ok_or_else(|| {
            Error::parse(
                self.path,
                self.line_no,
                "line has fewer values than the header declares",
            )
        })?;
        self.next += 1;
        Ok(t)
    }
    fn value(&mut self, s: Scalar) -> Result<f64> {
        let t = self.token()?;
        let v: f64 = if s.is_int() {
            t.parse::<i64>().map(|v| v as f64).map_err(|_| {
                Error::parse(
                    self.path,
                    self.line_no,
                    format!("expected an integer, found {t:?}"),
                )
            })?
        } else {
            // A `float` property holds an f32: parse it as one, so text round-trips exactly.
            let parsed = if s == Scalar::F32 {
                t.parse::<f32>().map(f64::from)
            } else {
                t.parse::<f64>()
            };
            parsed.map_err(|_| {
                Error::parse(
                    self.path,
                    self.line_no,
                    format!("expected a number, found {t:?}"),
                )
            })?
        };
        Ok(v)
    }
    fn end_row(&mut self) -> Result<()> {
        if self.next != self.tokens.len() {
            return Err(Error::parse(
                self.path,
                self.line_no,
                format!(
                    "line has {} values, the header declares {}",
                    self.tokens.len(),
                    self.next
                ),
            ));
        }
        Ok(())
    }
}

struct BinReader<'a> {
    path: &'a Path,
    data: &'a [u8],
    pos: usize,
    big: bool,
}

impl<'a> BinReader<'a> {
    fn new(path: &'a Path, data: &'a [u8], big: bool) -> Self {
        BinReader {
            path,
            data,
            pos: 0,
            big,
        }
    }
    fn bytes<const N: usize>(&mut self) -> Result<[u8; N]> {
        let s = self.data.get(self.pos..self.pos + N).ok_or_else(|| {
            Error::parse(
                self.path,
                0,
                format!(
                    "binary data ends early at byte {} of {} (truncated, or wrong counts)",
                    self.pos,
                    self.data.len()
                ),
            )
        })?;
        self.pos += N;
        let mut b: [u8; N] = s.try_into().expect("slice length");
        if self.big {
            b.reverse();
        }
        Ok(b)
    }
    fn value(&mut self, s: Scalar) -> Result<f64> {
        Ok(match s {
            Scalar::I8 => i8::from_le_bytes(self.bytes()?) as f64,
            Scalar::U8 => u8::from_le_bytes(self.bytes()?) as f64,
            Scalar::I16 => i16::from_le_bytes(self.bytes()?) as f64,
            Scalar::U16 => u16::from_le_bytes(self.bytes()?) as f64,
            Scalar::I32 => i32::from_le_bytes(self.bytes()?) as f64,
            Scalar::U32 => u32::from_le_bytes(self.bytes()?) as f64,
            Scalar::F32 => f32::from_le_bytes(self.bytes()?) as f64,
            Scalar::F64 => f64::from_le_bytes(self.bytes()?),
        })
    }
}

impl Reader<'_> {
    fn start_row(&mut self) -> Result<()> {
        match self {
            Reader::Ascii(r) => r.start_row(),
            Reader::Bin(_) => Ok(()),
        }
    }
    fn end_row(&mut self) -> Result<()> {
        match self {
            Reader::Ascii(r) => r.end_row(),
            Reader::Bin(_) => Ok(()),
        }
    }
    fn value(&mut self, s: Scalar) -> Result<f64> {
        match self {
            Reader::Ascii(r) => r.value(s),
            Reader::Bin(r) => r.value(s),
        }
    }
    fn line(&self) -> usize {
        match self {
            Reader::Ascii(r) => r.line_no,
            Reader::Bin(_) => 0,
        }
    }
    fn list_len(&mut self, c: Scalar) -> Result<usize> {
        let n = self.value(c)?;
        if !(0.0..=1_000_000.0).contains(&n) {
            let path = match self {
                Reader::Ascii(r) => r.path,
                Reader::Bin(r) => r.path,
            };
            return Err(Error::parse(
                path,
                self.line(),
                format!("bad list length {n}"),
            ));
        }
        Ok(n as usize)
    }
    fn skip_prop(&mut self, k: &PropKind) -> Result<()> {
        match *k {
            PropKind::Scalar(s) => {
                self.value(s)?;
            }
            PropKind::List(c, i) => {
                let n = self.list_len(c)?;
                for _ in 0..n {
                    self.value(i)?;
                }
            }
        }
        Ok(())
    }
}

fn read_vertices(
    path: &Path,
    e: &Element,
    r: &mut Reader,
    mesh: &mut Mesh,
    cloud: bool,
) -> Result<()> {
    let find = |n: &str| e.props.iter().position(|p| p.name == n);
    let (Some(ix), Some(iy), Some(iz)) = (find("x"), find("y"), find("z")) else {
        return Err(Error::parse(path, 0, "vertex element lacks x, y or z"));
    };
    let normal_idx = match (find("nx"), find("ny"), find("nz")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let color_idx = match (find("red"), find("green"), find("blue")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let color_float = color_idx
        .map(|c| matches!(e.props[c[0]].kind, PropKind::Scalar(s) if !s.is_int()))
        .unwrap_or(false);
    let mut positions = Vec::with_capacity(e.count);
    let mut normals = normal_idx.map(|_| Vec::with_capacity(e.count));
    let mut colors = color_idx.map(|_| Vec::with_capacity(e.count));
    let mut vals = vec![0.0f64; e.props.len()];
    for v in 0..e.count {
        r.start_row()?;
        for (k, p) in e.props.iter().enumerate() {
            match p.kind {
                PropKind::Scalar(s) => vals[k] = r.value(s)?,
                _ => r.skip_prop(&p.kind)?,
            }
        }
        r.end_row()?;
        let p = Vec3::new(vals[ix], vals[iy], vals[iz]);
        if !cloud && !crate::geometry::mesh::all_finite(&p) {
            return Err(Error::parse(
                path,
                r.line(),
                format!(
                    "vertex {v} has a non-finite coordinate ({}, {}, {})",
                    p.x, p.y, p.z
                ),
            ));
        }
        positions.push(p);
        if let (Some(ni), Some(ns)) = (normal_idx, normals.as_mut()) {
            // A non-finite normal is kept as read: scanners write NaN where they could not
            // estimate one; consumers repair them (`geometry::normals::repair_normals`).
            ns.push(Vec3::new(vals[ni[0]], vals[ni[1]], vals[ni[2]]));
        }
        if let (Some(ci), Some(cs)) = (color_idx, colors.as_mut()) {
            let f = |x: f64| {
                let x = if color_float { x * 255.0 } else { x };
                x.round().clamp(0.0, 255.0) as u8
            };
            cs.push([f(vals[ci[0]]), f(vals[ci[1]]), f(vals[ci[2]])]);
        }
    }
    mesh.positions = positions;
    mesh.normals = normals;
    mesh.colors = colors;
    Ok(())
}

fn read_faces(path: &Path, e: &Element, r: &mut Reader, mesh: &mut Mesh) -> Result<()> {
    let idx = e
        .props
        .iter()
        .position(|p| p.name == "vertex_indices" || p.name == "vertex_index");
    let Some(idx) = idx else {
        return Err(Error::parse(
            path,
            0,
            "face element lacks a vertex_indices list",
        ));
    };
    let PropKind::List(cnt_t, item_t) = e.props[idx].kind else {
        return Err(Error::parse(path, 0, "face vertex_indices is not a list"));
    };
    let mut faces = Vec::with_capacity(e.count);
    let mut poly: Vec<u32> = Vec::new();
    for f in 0..e.count {
        r.start_row()?;
        for (k, p) in e.props.iter().enumerate() {
            if k != idx {
                r.skip_prop(&p.kind)?;
                continue;
            }
            let n = r.list_len(cnt_t)?;
            poly.clear();
            for _ in 0..n {
                let v = r.value(item_t)?;
                if v < 0.0 || v > u32::MAX as f64 || v.fract() != 0.0 {
                    return Err(Error::parse(
                        path,
                        r.line(),
                        format!("face {f}: bad vertex index {v}"),
                    ));
                }
                poly.push(v as u32);
            }
            if n < 3 {
                return Err(Error::parse(
                    path,
                    r.line(),
                    format!("face {f} has {n} vertices (< 3)"),
                ));
            }
            for k in 1..poly.len() - 1 {
                faces.push([poly[0], poly[k], poly[k + 1]]);
            }
        }
        r.end_row()?;
    }
    mesh.faces = faces;
    Ok(())
}

/// Write `mesh` as PLY to `path`, atomically.
pub fn write_ply(path: &Path, mesh: &Mesh, opts: &PlyWriteOptions) -> Result<()> {
    mesh.validate(&path.display().to_string())?;
    let mut buf: Vec<u8> = Vec::new();
    encode_ply(&mut buf, mesh, opts);
    write_atomic(path, |w| w.write_all(&buf).map_err(|e| Error::io(path, e)))
}

/// Encode `mesh` as PLY bytes into `out`.
pub fn encode_ply(out: &mut Vec<u8>, mesh: &Mesh, opts: &PlyWriteOptions) {
    let ty = if opts.double { "double" } else { "float" };
    let mut h = String::from("ply\n");
    h += if opts.ascii {
        "format ascii 1.0\n"
    } else {
        "format binary_little_endian 1.0\n"
    };
    h += &format!("comment units: {}\n", opts.units);
    for c in &opts.comments {
        h += &format!("comment {}\n", c.replace('\n', " "));
    }
    h += &format!("element vertex {}\n", mesh.positions.len());
    for n in ["x", "y", "z"] {
        h += &format!("property {ty} {n}\n");
    }
    if mesh.normals.is_some() {
        for n in ["nx", "ny", "nz"] {
            h += &format!("property {ty} {n}\n");
        }
    }
    if mesh.colors.is_some() {
        h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    }
    if !mesh.faces.is_empty() {
        h += &format!(
            "element face {}\nproperty list uchar int vertex_indices\n",
            mesh.faces.len()
        );
    }
    h += "end_header\n";
    out.extend_from_slice(h.as_bytes());
    let put = |out: &mut Vec<u8>, x: f64| {
        if opts.ascii {
            if opts.double {
                write!(out, "{x}").ok();
            } else {
                write!(out, "{}", x as f32).ok();
            }
        } else if opts.double {
            out.extend_from_slice(&x.to_le_bytes());
        } else {
            out.extend_from_slice(&(x as f32).to_le_bytes());
        }
    };
    for i in 0..mesh.positions.len() {
        let mut vals: Vec<f64> = mesh.positions[i].iter().copied().collect();
        if let Some(n) = &mesh.normals {
            vals.extend(n[i].iter().copied());
        }
        for (k, &x) in vals.iter().enumerate() {
            if opts.ascii && k > 0 {
                out.push(b' ');
            }
            put(out, x);
        }
        if let Some(c) = &mesh.colors {
            if opts.ascii {
                write!(out, " {} {} {}", c[i][0], c[i][1], c[i][2]).ok();
            } else {
                out.extend_from_slice(&c[i]);
            }
        }
        if opts.ascii {
            out.push(b'\n');
        }
    }
    for t in &mesh.faces {
        if opts.ascii {
            writeln!(out, "3 {} {} {}", t[0], t[1], t[2]).ok();
        } else {
            out.push(3);
            for &v in t {
                out.extend_from_slice(&(v as i32).to_le_bytes());
            }
        }
    }
}
