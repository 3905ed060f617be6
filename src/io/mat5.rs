//! MATLAB level-5 MAT files (what `save -v7` and `save -v6` write): numeric matrices,
//! compressed (`miCOMPRESSED`) or not.
//!
//! Only real numeric arrays are returned; cells, structs, sparse and character arrays are
//! skipped. A v7.3 file (HDF5 inside) and a level-4 file get an error saying how to re-save.

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// Largest MAT file read (bytes).
pub const MAX_MAT_BYTES: u64 = 2 << 30;
/// Largest decompressed element (bytes).
const MAX_ELEMENT_BYTES: u64 = 2 << 30;

/// A real numeric MATLAB array: `dims` as MATLAB reports them, `data` in column-major
/// (MATLAB) order, converted to f64.
#[derive(Clone, Debug, PartialEq)]
pub struct MatArray {
    pub name: String,
    pub dims: Vec<usize>,
    pub data: Vec<f64>,
}

impl MatArray {
    /// Element `(r, c)` of a 2-D array (column-major).
    pub fn at(&self, r: usize, c: usize) -> f64 {
        self.data[c * self.dims[0] + r]
    }
}

const MI_INT8: u32 = 1;
const MI_UINT8: u32 = 2;
const MI_INT16: u32 = 3;
const MI_UINT16: u32 = 4;
const MI_INT32: u32 = 5;
const MI_UINT32: u32 = 6;
const MI_SINGLE: u32 = 7;
const MI_DOUBLE: u32 = 9;
const MI_INT64: u32 = 12;
const MI_UINT64: u32 = 13;
const MI_MATRIX: u32 = 14;
const MI_COMPRESSED: u32 = 15;

/// Read every real numeric array of a MAT file.
pub fn read_mat(path: &Path) -> Result<Vec<MatArray>> {
    let data = crate::io::atomic::read_limited(path, MAX_MAT_BYTES)?;
    parse_mat(path, &data)
}

/// Read the variable `name` of a MAT file, or an error naming the file and the variable.
pub fn read_mat_var(path: &Path, name: &str) -> Result<MatArray> {
    read_mat(path)?
        .into_iter()
        .find(|a| a.name == name)
        .ok_or_else(|| {
            Error::parse(
                path,
                0,
                format!("no numeric variable '{name}' in this MAT file"),
            )
        })
}

/// Parse MAT file bytes; `path` is used in errors.
pub fn parse_mat(path: &Path, data: &[u8]) -> Result<Vec<MatArray>> {
    if data.len() >= 8 && &data[..8] == b"\x89HDF\r\n\x1a\n" {
        return Err(v73(path));
    }
    if data.len() < 128 {
        return Err(Error::parse(
            path,
            0,
            "too short for a MATLAB level-5 MAT file (128-byte header)",
        ));
    }
    let text = String::from_utf8_lossy(&data[..116]);
    if !text.starts_with("MATLAB") {
        return Err(Error::parse(
            path,
            0,
            "not a MATLAB level-5 MAT file (no 'MATLAB' header; a level-4 file? re-save in MATLAB with save(..., '-v7'))",
        ));
    }
    if text.contains("7.3 MAT-file")
        || (data.len() > 520 && &data[512..520] == b"\x89HDF\r\n\x1a\n")
    {
        return Err(v73(path));
    }
    let big = match &data[126..128] {
        b"IM" => false,
        b"MI" => true,
        _ => return Err(Error::parse(path, 0, "bad endian indicator in MAT header")),
    };
    let mut out = Vec::new();
    parse_elements(path, &data[128..], big, &mut out, 0)?;
    Ok(out)
}

fn v73(path: &Path) -> Error {
    Error::parse(
        path,
        0,
        "this is a MATLAB v7.3 (HDF5) MAT file, which is not supported; re-save it in MATLAB with save(FILE, VAR, '-v7')",
    )
}

struct Cursor<'a> {
    d: &'a [u8],
    pos: usize,
    big: bool,
}

impl Cursor<'_> {
    fn u32(&mut self) -> Option<u32> {
        let b: [u8; 4] = self.d.get(self.pos..self.pos + 4)?.try_into().ok()?;
        self.pos += 4;
        Some(if self.big {
            u32::from_be_bytes(b)
        } else {
            u32::from_le_bytes(b)
        })
    }
    /// A tag: (type, nbytes, data slice); advances past the padded data.
    fn element(&mut self) -> Option<std::result::Result<(u32, &[u8]), ()>> {
        if self.pos >= self.d.len() {
            return None;
        }
        let first = match self.u32() {
            Some(v) => v,
            None => return Some(Err(())),
        };
        if first >> 16 != 0 {
            // Small data element: type in the low half, size in the high half, 4 data bytes.
            let ty = first & 0xffff;
            let n = (first >> 16) as usize;
            if n > 4 {
                return Some(Err(()));
            }
            let s = match self.d.get(self.pos..self.pos + 4) {
                Some(s) => &s[..n],
                None => return Some(Err(())),
            };
            self.pos += 4;
            return Some(Ok((ty, s)));
        }
        let n = match self.u32() {
            Some(v) => v as usize,
            None => return Some(Err(())),
        };
        let end = match self.pos.checked_add(n) {
            Some(e) if e <= self.d.len() => e,
            _ => return Some(Err(())),
        };
        let s = &self.d[self.pos..end];
        let ty = first;
        self.pos = if ty == MI_COMPRESSED {
            end
        } else {
            (end + 7) & !7
        };
        Some(Ok((ty, s)))
    }
}

fn parse_elements(
    path: &Path,
    d: &[u8],
    big: bool,
    out: &mut Vec<MatArray>,
    depth: u32,
) -> Result<()> {
    let mut c = Cursor { d, pos: 0, big };
    let trunc = || {
        Error::parse(
            path,
            0,
            "MAT file is truncated or corrupt (bad data element)",
        )
    };
    while let Some(el) = c.element() {
        let (ty, body) = el.map_err(|_| trunc())?;
        match ty {
            MI_COMPRESSED => {
                if depth > 0 {
                    return Err(Error::parse(path, 0, "nested compressed elements"));
                }
                let mut buf = Vec::new();
                flate2::read::ZlibDecoder::new(body)
                    .take(MAX_ELEMENT_BYTES + 1)
                    .read_to_end(&mut buf)
                    .map_err(|e| {
                        Error::parse(path, 0, format!("corrupt compressed element: {e}"))
                    })?;
                if buf.len() as u64 > MAX_ELEMENT_BYTES {
                    return Err(Error::parse(path, 0, "compressed element is too large"));
                }
                parse_elements(path, &buf, big, out, depth + 1)?;
            }
            MI_MATRIX => {
                if let Some(a) = parse_matrix(path, body, big)? {
                    out.push(a);
                }
            }
            _ => {}
        }
    }
    Ok(())
}

fn numbers(path: &Path, ty: u32, s: &[u8], big: bool) -> Result<Vec<f64>> {
    macro_rules! conv {
        ($t:ty, $n:expr) => {
            s.chunks_exact($n)
                .map(|c| {
                    let b = c.try_into().unwrap();
                    (if big {
                        <$t>::from_be_bytes(b)
                    } else {
                        <$t>::from_le_bytes(b)
                    }) as f64
                })
                .collect()
        };
    }
    Ok(match ty {
        MI_INT8 => s.iter().map(|&b| b as i8 as f64).collect(),
        MI_UINT8 => s.iter().map(|&b| b as f64).collect(),
        MI_INT16 => conv!(i16, 2),
        MI_UINT16 => conv!(u16, 2),
        MI_INT32 => conv!(i32, 4),
        MI_UINT32 => conv!(u32, 4),
        MI_SINGLE => conv!(f32, 4),
        MI_DOUBLE => conv!(f64, 8),
        MI_INT64 => conv!(i64, 8),
        MI_UINT64 => conv!(u64, 8),
        t => {
            return Err(Error::parse(
                path,
                0,
                format!("unsupported MAT data type {t}"),
            ))
        }
    })
}

fn parse_matrix(path: &Path, d: &[u8], big: bool) -> Result<Option<MatArray>> {
    let bad = |m: &str| Error::parse(path, 0, format!("corrupt matrix element: {m}"));
    let mut c = Cursor { d, pos: 0, big };
    let mut next = |what: &str| -> Result<(u32, Vec<u8>)> {
        match c.element() {
            Some(Ok((t, s))) => Ok((t, s.to_vec())),
            _ => Err(bad(what)),
        }
    };
    if d.is_empty() {
        return Ok(None); // an empty matrix element (allowed by the format)
    }
    let (_, flags) = next("array flags")?;
    if flags.len() < 8 {
        return Err(bad("array flags too short"));
    }
    let f0 = if big {
        u32::from_be_bytes(flags[..4].try_into().unwrap())
    } else {
        u32::from_le_bytes(flags[..4].try_into().unwrap())
    };
    let class = f0 & 0xff;
    let complex = f0 & 0x800 != 0;
    let (dt, dims_b) = next("dimensions")?;
    let dims: Vec<usize> = numbers(path, dt, &dims_b, big)?
        .into_iter()
        .map(|x| if x >= 0.0 { x as usize } else { usize::MAX })
        .collect();
    if dims.contains(&usize::MAX) || dims.len() < 2 {
        return Err(bad("bad dimensions"));
    }
    let (_, name_b) = next("array name")?;
    let name = String::from_utf8_lossy(&name_b).into_owned();
    // Numeric classes: 6 double, 7 single, 8..=15 integer types.
    if !(6..=15).contains(&class) {
        return Ok(None);
    }
    if complex {
        return Err(Error::parse(
            path,
            0,
            format!("variable '{name}' is complex; only real arrays are supported"),
        ));
    }
    let n = dims
        .iter()
        .try_fold(1usize, |a, &b| a.checked_mul(b))
        .ok_or_else(|| bad("dimensions overflow"))?;
    let (rt, real) = next("real part")?;
    let data = numbers(path, rt, &real, big)?;
    if data.len() != n {
        return Err(Error::parse(
            path,
            0,
            format!(
                "variable '{name}': {} values for dimensions {:?}",
                data.len(),
                dims
            ),
        ));
    }
    Ok(Some(MatArray { name, dims, data }))
}

/// Encode real double matrices as a level-5 MAT file (as `save -v6`, or zlib-compressed as
/// `save -v7` when `compress`). `data` is column-major, `rows x cols`.
pub fn encode_mat(vars: &[(&str, usize, usize, &[f64])], compress: bool) -> Vec<u8> {
    let mut out = Vec::new();
    let mut header = "MATLAB 5.0 MAT-file, Platform: bodyfit, Created by bodyfit"
        .to_string()
        .into_bytes();
    header.resize(116, b' ');
    out.extend_from_slice(&header);
    out.extend_from_slice(&[0u8; 8]);
    out.extend_from_slice(&0x0100u16.to_le_bytes());
    out.extend_from_slice(b"IM");
    for &(name, rows, cols, data) in vars {
        let mut m = Vec::new();
        let tag = |m: &mut Vec<u8>, ty: u32, bytes: &[u8]| {
            m.extend_from_slice(&ty.to_le_bytes());
            m.extend_from_slice(&(bytes.len() as u32).to_le_bytes());
            m.extend_from_slice(bytes);
            while !m.len().is_multiple_of(8) {
                m.push(0);
            }
        };
        let mut flags = Vec::new();
        flags.extend_from_slice(&6u32.to_le_bytes());
        flags.extend_from_slice(&0u32.to_le_bytes());
        tag(&mut m, MI_UINT32, &flags);
        let mut dims = Vec::new();
        dims.extend_from_slice(&(rows as i32).to_le_bytes());
        dims.extend_from_slice(&(cols as i32).to_le_bytes());
        tag(&mut m, MI_INT32, &dims);
        tag(&mut m, MI_INT8, name.as_bytes());
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        tag(&mut m, MI_DOUBLE, &bytes);
        let mut el = Vec::new();
        el.extend_from_slice(&MI_MATRIX.to_le_bytes());
        el.extend_from_slice(&(m.len() as u32).to_le_bytes());
        el.extend_from_slice(&m);
        if compress {
            let mut z = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
            std::io::Write::write_all(&mut z, &el).expect("in-memory write");
            let zb = z.finish().expect("in-memory write");
            out.extend_from_slice(&MI_COMPRESSED.to_le_bytes());
            out.extend_from_slice(&(zb.len() as u32).to_le_bytes());
            out.extend_from_slice(&zb);
        } else {
            out.extend_from_slice(&el);
        }
    }
    out
}
